#pragma once
/// The discrete-element system (SPEC §1, §2, §4): disks, their contacts with each other, the
/// rigid walls and floor, and the beam; Gear 5th-order predictor–corrector or velocity Verlet
/// for translation and rotation. The contact-model combination is resolved once at
/// construction into one force-loop instantiation (no per-contact branches on model choice).
#include <Eigen/Dense>
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "common/scene.hpp"
#include "dem_node/beam_surface.hpp"
#include "dem_node/contact.hpp"
#include "dem_node/contact_models.hpp"
#include "dem_node/neighbor.hpp"

namespace gleb::dem {

struct ContactEvent {
  double time;
  int kind;  ///< 1 lift-off, 2 touch-down
  int disk;
};

/// Forces the rigid boundaries and the beam took (N, on the boundary).
struct Reactions {
  double left_x = 0, left_y = 0, right_x = 0, right_y = 0, floor_x = 0, floor_y = 0;
  double beam_y = 0;
  void Add(const Reactions& o, double w) {
    left_x += w * o.left_x, left_y += w * o.left_y, right_x += w * o.right_x;
    right_y += w * o.right_y, floor_x += w * o.floor_x, floor_y += w * o.floor_y;
    beam_y += w * o.beam_y;
  }
};

/// One open contact, for force-chain snapshots.
struct ContactRecord {
  int a, b;       ///< disk a; disk b >= 0, or -1 left wall, -2 right wall, -3 floor, -4 beam
  double x, y;    ///< contact point (m)
  double fn, ft;  ///< normal and tangential force on a (N), ft along t = (-n_y, n_x)
};

/// Result of one coupling window.
struct WindowResult {
  Reactions reactions;   ///< averaged over the window's DEM steps
  Eigen::VectorXd load;  ///< window-averaged nodal load on the beam, full DOFs
  int beam_contacts = 0;
  double max_overlap = 0;  ///< largest disk–beam overlap in the window (m)
};

/// Beam as seen during a window: explicit schemes use the start state carried on with its
/// velocity; the compliant scheme uses the FEM's free prediction at the window's end plus the
/// compliance (docs/coupling.md).
struct BeamWindow {
  BeamKinematics start;
  bool compliant = false;
  BeamKinematics free_end;
};

class DemSystem {
 public:
  /// `beam` may have no nodes: a DEM-only system (walls and floor only).
  DemSystem(const Scene& scene, BeamGeometry beam);
  ~DemSystem();

  /// Places disks with rest_on_beam on the initial beam surface with the overlap that carries
  /// their weight; sets initial accelerations. Call once before stepping.
  void PlaceInitial(const BeamKinematics& beam0);
  /// Contact load on the beam at the current state (no time integration): the load at t = 0.
  Eigen::VectorXd CurrentLoad(const BeamKinematics& beam);
  /// Advances one window of n = scene.substeps DEM steps from t_start. Throws
  /// std::runtime_error on blow-up, naming the particle or contact and the time.
  WindowResult Window(double t_start, const BeamWindow& beam);
  /// DEM-only stepping (no beam): n steps from t_start.
  void Advance(double t_start, int n);

  int num_disks() const { return n_; }
  const std::vector<double>& x() const { return q_[0][0]; }
  const std::vector<double>& y() const { return q_[1][0]; }
  const std::vector<double>& phi() const { return q_[2][0]; }
  /// Velocity of DOF d (0 x, 1 y, 2 rotation) of disk i.
  double velocity(int d, int i) const { return gear_ ? q_[d][1][i] / h_ : q_[d][1][i]; }
  double mass(int i) const { return m_[i]; }
  double radius(int i) const { return r_[i]; }
  double KineticEnergy() const;
  /// Sum of the vertical forces on all disks in the last step, gravity included (N).
  double NetForceY() const {
    double s = 0;
    for (int i = 0; i < n_; ++i) s += f_[1][i];
    return s;
  }
  /// Reactions of the last DEM step (Window() also returns their window average).
  const Reactions& reactions() const { return react_; }
  /// Time integral of the reactions since t = 0 (N s).
  const Reactions& impulses() const { return impulse_; }
  /// The computed stable DEM step (s): contact period / 20 at 1 % overlap, smallest pair.
  double StableStep() const { return dt_stable_; }
  const NeighborList& neighbors() const { return nl_; }

  std::vector<ContactEvent> TakeEvents();
  /// Every open contact with the forces of the last DEM step, in a fixed order.
  std::vector<ContactRecord> Contacts() const;
  void SetCompliance(Eigen::MatrixXd G, double velocity_factor) {
    beam_.compliance = std::move(G);
    beam_.velocity_factor = velocity_factor;
  }
  bool has_compliance() const { return beam_.compliance.size() > 0; }

  /// The force loop of one model combination (defined in dem.cpp).
  struct Kernel;

 private:
  void ComputeForces(double t, const BeamKinematics* beam, bool compliant, Eigen::VectorXd* load,
                     int* contacts, double* max_overlap);
  void Step(double t, const BeamKinematics* beam, bool compliant, Eigen::VectorXd* load,
            int* contacts, double* max_overlap);
  // The phases of a step over disks [b, e) or pairs [kb, ke): one thread runs them in order,
  // or each thread of one parallel region runs its block, with barriers between (Step).
  void Predict(int b, int e);
  /// Zeroes the outputs and prepares the beam surface of this step (one thread).
  void BeginForces(const BeamKinematics* beam, Eigen::VectorXd* load, int* contacts,
                   double* max_overlap);
  int PairRange(int kb, int ke);  ///< nonzero: some pair overlaps beyond its limit
  void Gather(int b, int e);
  void BeamCandidates(int b, int e);  ///< needs surf_ prepared and cand_ sized
  void Boundaries(double t, bool beam, bool compliant, Eigen::VectorXd* load, int* contacts,
                  double* max_overlap);  ///< walls and disk–beam forces, one thread
  void BeamForces(double t, bool compliant, Eigen::VectorXd* load, int* contacts,
                  double* max_overlap);
  void Finish(int b, int e);  ///< gravity, rolling resistance
  int Correct(int b, int e);  ///< nonzero iff some position or velocity is not finite
  [[noreturn]] void ReportPairBlowUp(double t) const;
  /// Rebuilds the neighbour list if needed: known = 1 rebuild, 0 do not, -1 check here.
  void MaybeRebuild(int known = -1);
  void CheckState(double t, int chk);
  double StableStepEstimate() const;

  const Scene& scene_;
  BeamGeometry beam_;
  int n_ = 0;
  double h_;
  bool gear_;
  double g_;
  ModelConst mc_;
  double skin_;
  // Per disk.
  std::vector<double> r_, m_, im_, iI_, thick_, a_ /* (1-nu^2)/E */, b_ /* (2-nu)/G */;
  // q_[d][k][i]: DOF d (x, y, phi), derivative k: Verlet k = 0 value, 1 rate, 2 acceleration;
  // Gear: scaled derivatives r_k = h^k / k! d^k q / dt^k.
  std::array<std::array<std::vector<double>, 6>, 3> q_;
  std::array<std::vector<double>, 3> f_;  ///< force x, y, torque
  std::vector<double> fn_sum_;            ///< sum of |Fn| per disk (rolling resistance)
  // Pair forces of the neighbour list (on i): x, y, tangential along t, |Fn|.
  std::vector<double> pfx_, pfy_, pft_, pfn_;
  NeighborList nl_;
  std::unique_ptr<Kernel> kernel_;
  // Walls (left, right, floor): tangential history per disk.
  std::array<std::vector<double>, 3> wall_hist_;
  std::vector<double> wall_force_;
  std::array<std::vector<int>, 3> wall_cand_;  ///< disks near each wall at the last build
  std::vector<double> beam_hist_;
  std::vector<char> in_contact_, beam_touch_;
  std::vector<SurfacePoint> cand_;
  BeamSurface surf_;                 ///< the beam of the current DEM step
  std::vector<double> moved_;        ///< per thread: largest displacement since the list build
  std::vector<int> bc_idx_, bc_fb_;  ///< closest-point batch scratch (per thread block)
  struct BeamCandidate {
    int disk;
    const SurfacePoint* sp;  ///< into cand_
    double xi, xi_dot, vt;
    const PairConst* pc;  ///< into beam_pc_
  };
  std::vector<BeamCandidate> beam_cs_;  // per-step scratch of BeamForces
  std::vector<double> beam_dxi_;
  std::vector<NormalOut> beam_no_;
  std::vector<PairConst> beam_pc_;                ///< disk–beam law constants per disk
  std::vector<double> beam_max_overlap_;          ///< where the law ends, per disk
  std::array<std::vector<double>, 10> beam_law_;  ///< the explicit laws' batch (LawArgs)
  std::vector<std::array<double, 6>> beam_cf_;    ///< per disk: fx, fy on the disk, point, normal
  std::vector<ContactEvent> events_;
  Reactions react_, impulse_;
  double dt_stable_ = 0;
  double ke_check_ = -1;
  int64_t steps_ = 0;
};

}  // namespace gleb::dem
