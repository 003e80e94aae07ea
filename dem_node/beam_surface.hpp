#pragma once
/// The beam as the DEM sees it: its top fibre, from nodal kinematics and Hermite shape
/// functions (SPEC §2: "the deformed centreline offset by half the beam thickness along its
/// normal"). The DEM knows no beam internals beyond beam_model_t.
#include <Eigen/Dense>
#include <vector>

#include "dem_node/beam_lane.hpp"

namespace gleb::dem {

struct BeamGeometry {
  std::vector<double> x;  ///< node positions, m
  double half_thickness = 0;
  Eigen::MatrixXd compliance;  ///< full DOFs, empty for explicit FEM implementations
  double velocity_factor = 0;
  int num_nodes() const { return static_cast<int>(x.size()); }
};

/// Nodal kinematics, full DOF order [w0, th0, w1, th1, ...].
struct BeamKinematics {
  Eigen::VectorXd u;  ///< displacements and rotations
  Eigen::VectorXd v;  ///< their rates
};

/// The point of the centreline closest to a disk centre, and what follows from it.
struct SurfacePoint {
  int element = -1;
  double s = 0;                ///< local coordinate in the element, m
  double N[4] = {0, 0, 0, 0};  ///< Hermite shape functions at s
  double cx = 0, cy = 0;       ///< centreline point
  double nx = 0, ny = 1;       ///< unit normal towards the disk centre
  double dist = 0;             ///< |centre - centreline point|
  double w_dot = 0;            ///< transverse velocity of the centreline at s
};

/// The Hermite shape functions on [0, l] at s, given il = 1 / l.
inline void HermiteN(double s, double l, double il, double N[4]) {
  const double x = s * il, x2 = x * x, x3 = x2 * x;
  N[0] = 1 - 3 * x2 + 2 * x3;
  N[1] = l * (x - 2 * x2 + x3);
  N[2] = 3 * x2 - 2 * x3;
  N[3] = l * (-x2 + x3);
}
inline void HermiteN(double s, double l, double N[4]) {
  const double x = s / l, x2 = x * x, x3 = x2 * x;
  N[0] = 1 - 3 * x2 + 2 * x3;
  N[1] = l * (x - 2 * x2 + x3);
  N[2] = 3 * x2 - 2 * x3;
  N[3] = l * (-x2 + x3);
}
/// Hermite cubics on [0, l] and their first and second derivatives.
void Hermite(double s, double l, double N[4], double dN[4], double ddN[4]);

/// The centreline point at abscissa x (x within the beam), with the normal of the deformed
/// centreline there.
void PointAt(const BeamGeometry& g, const BeamKinematics& k, double x, SurfacePoint* out);

/// Closest points in raw form, one slot per candidate: element (-1: none in reach), local
/// coordinate s, the offset (dx, dy) of the centre from the centreline point, its square
/// d2 = dx^2 + dy^2 and the centreline height w there. Fill turns a slot into a SurfacePoint.
struct RawPoints {
  int* e;
  double *s, *d2, *dx, *dy, *w;
};

/// The centreline of one beam state as cubics per element, w(s) = c0 + c1 s + c2 s^2 + c3 s^3
/// and its rate likewise: built once per DEM step (Prepare) or per coupling window
/// (PrepareWindow), then every disk's closest-point search is a few multiply-adds per Newton
/// iteration.
class BeamSurface {
 public:
  void Prepare(const BeamGeometry& g, const BeamKinematics& k);
  /// For a window in which the beam moves on with constant rates, u(tau) = u0 + tau v for
  /// tau in [tau_a, tau_b]: the cubics of u0 and of v once (w(tau) is linear in tau), the
  /// height bounds for the whole window; then SetTime(tau) gives the state at each step.
  void PrepareWindow(const BeamGeometry& g, const Eigen::VectorXd& u0, const Eigen::VectorXd& v,
                     double tau_a, double tau_b);
  void SetTime(double tau);
  /// As ClosestPoint below, for the prepared state.
  bool Closest(double px, double py, double reach, SurfacePoint* out) const;
  /// The same search, into slot k of `out` (element -1 and false if no element is in reach).
  bool ClosestRaw(double px, double py, double reach, const RawPoints& out, int k) const;
  /// Closest points of the disks idx[0..m) (centres px, py, reach r + r_add) into slots
  /// [0, m) of `out`, in one branch-free vectorized batch; lists in fallback the slots k
  /// (returned count) that need ClosestRaw instead (BatchLane's cases: a centre on a node or
  /// beyond the ends, a neighbour element that may hold a closer point, Newton not converged
  /// in two steps, a reach longer than an element; all of them on a non-uniform mesh). Fixed
  /// work per disk; const, so calls on disjoint slots may run in parallel.
  int ClosestBatch(const int* idx, int m, const double* px, const double* py, const double* r,
                   double r_add, const RawPoints& out, int* fallback) const;
  /// The SurfacePoint of slot k (element >= 0).
  void Fill(const RawPoints& p, int k, SurfacePoint* out) const;

  /// An upper bound of the centreline (m): no disk centre above it + reach can touch the beam.
  double top() const { return top_; }
  /// The prepared state for BatchLane; ne = 0 unless the mesh is uniform (callers then use
  /// the full search for every point).
  LaneGeometry lane_geometry() const;

 private:
  const BeamGeometry* g_ = nullptr;
  void SetGeometry(const BeamGeometry& g);
  /// Per element: 4 coefficients of w at tau = 0, 4 of w_dot (w at tau_: the sum).
  std::vector<double> c_;
  std::vector<double> il_;   ///< per element: 1 / its length
  Eigen::VectorXd ua_, ub_;  ///< PrepareWindow's scratch: the DOFs at the window's ends
  std::vector<double> wn_;   ///< per element: the higher bound of its neighbours
  double tau_ = 0;
  std::vector<double> wmax_;  ///< per element: an upper bound of w over it
  double top_ = 0;
  double uniform_l_ = 0;    ///< element length of a uniform mesh, else 0
  double x0_ = 0, xn_ = 0;  ///< the ends of the geometry uniform_l_ was found for
};

/// Finds the closest centreline point to (px, py) over the elements within reach of
/// [px - reach, px + reach]. The surface is C1, so the point (and the load it gives) moves
/// continuously when a disk rolls across a node: a contact is counted once, in the element
/// holding the closest point (ties go to the lower element; both give the same nodal load).
/// Returns false if no element is in reach.
bool ClosestPoint(const BeamGeometry& g, const BeamKinematics& k, double px, double py,
                  double reach, SurfacePoint* out);

}  // namespace gleb::dem
