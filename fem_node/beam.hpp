#pragma once
/// Beam discretised with two-node elements (SPEC §3): Euler–Bernoulli cubic Hermite elements
/// or Timoshenko elements with interdependent interpolation (Friedman & Kosmatka 1993).
/// Full nodal DOF order: [w_0, theta_0, w_1, theta_1, ...], w up (+y). theta = dw/dx for
/// Euler–Bernoulli; the cross-section rotation psi for Timoshenko (dw/dx = psi + shear strain).
#include <Eigen/Dense>
#include <string>
#include <utility>
#include <vector>

namespace gleb::fem {

struct BeamParams {
  double length = 0.1;            ///< m
  double thickness = 2.5e-4;      ///< m (in the plane of bending, y)
  double depth = 2.5e-4;          ///< m (out of plane)
  double density = 8575.0;        ///< kg/m^3
  double youngs_modulus = 103e9;  ///< Pa
  double poisson_ratio = 0.34;
  int elements = 50;
  /// "clamped-clamped" (w = theta = 0 at both ends), "pinned-pinned" (w = 0 at both ends),
  /// "cantilever" (w = theta = 0 at x = 0, free at x = L), "springs" (all DOFs free, springs to
  /// ground at the end nodes, k_* below).
  std::string boundary = "clamped-clamped";
  double k_trans_left = 0.0;   ///< N/m, on w_0 ("springs" only)
  double k_rot_left = 0.0;     ///< N m/rad, on theta_0 ("springs" only)
  double k_trans_right = 0.0;  ///< N/m, on w_N ("springs" only)
  double k_rot_right = 0.0;    ///< N m/rad, on theta_N ("springs" only)
  /// "euler-bernoulli" (SPEC §3) or "timoshenko" (shear deformation and rotary inertia).
  std::string theory = "euler-bernoulli";
  double shear_coefficient = 5.0 / 6.0;  ///< kappa (Timoshenko only); 5/6 for a rectangle
  double rayleigh_alpha = 0.0;           ///< 1/s: C = alpha M + beta K
  double rayleigh_beta = 0.0;            ///< s
};

/// A load on the beam as a function of time: value(t) = offset + envelope(t) * s(t),
/// s(t) = sin(2 pi frequency t + phase) if frequency > 0, else 1.
/// envelope is piecewise linear through (time, value) points, constant outside them;
/// an empty envelope means 0.
struct Load {
  enum class Kind { kPoint, kUniform };
  Kind kind = Kind::kPoint;
  double x = 0.0;       ///< m, point loads only
  double offset = 0.0;  ///< N (point) or N/m (uniform)
  std::vector<std::pair<double, double>> envelope;
  double frequency = 0.0;  ///< Hz
  double phase = 0.0;      ///< rad
  /// A stepped-sine sweep instead (LoadSpec): s(t) = sin(2 pi f_i (t - start_i) + phase) in
  /// dwell i, the last frequency held after the last dwell.
  std::vector<double> sweep_frequencies, sweep_start;
  double Value(double t) const;
};

class BeamModel {
 public:
  /// Throws std::invalid_argument on an unknown boundary or theory (the message lists the
  /// allowed values) and on non-physical parameters.
  explicit BeamModel(const BeamParams& p);
  const BeamParams& params() const { return p_; }
  int num_nodes() const { return p_.elements + 1; }
  int num_full_dof() const { return 2 * num_nodes(); }
  int num_free_dof() const { return static_cast<int>(free_.size()); }
  double element_length() const { return p_.length / p_.elements; }
  double node_x(int i) const { return i * element_length(); }
  double EI() const;
  double mass_per_length() const;  ///< rho A, kg/m
  double mass() const { return mass_per_length() * p_.length; }
  double rotary_inertia_per_length() const;  ///< rho I, kg m
  double shear_stiffness() const;            ///< kappa G A, N; G = E / (2 (1 + nu))
  /// Element shear parameter phi = 12 EI / (kappa G A l^2); 0 for Euler–Bernoulli.
  double shear_parameter() const;
  bool timoshenko() const { return timoshenko_; }

  /// Assembled consistent mass, stiffness (springs included) and Rayleigh damping
  /// C = alpha M + beta K on the free DOFs (constrained DOFs removed).
  const Eigen::MatrixXd& M() const { return M_; }
  const Eigen::MatrixXd& K() const { return K_; }
  const Eigen::MatrixXd& C() const { return C_; }

  /// Free <-> full DOF maps (constrained DOFs are zero in full vectors).
  Eigen::VectorXd ToFull(const Eigen::VectorXd& free) const;
  Eigen::VectorXd ToFree(const Eigen::VectorXd& full) const;
  const std::vector<int>& free_dofs() const { return free_; }

  /// Consistent nodal load (full DOFs) of a point force P (N, +y) at x (the element's
  /// transverse shape functions: Hermite for Euler–Bernoulli, TimoshenkoShape otherwise).
  Eigen::VectorXd PointLoad(double x, double P) const;
  /// Consistent nodal load (full DOFs) of a uniform line load q (N/m, +y) on the whole beam
  /// (the same for both theories: the integrals of the w shape functions do not depend on phi).
  Eigen::VectorXd UniformLoad(double q) const;
  /// Sum of the loads at time t, full DOFs.
  Eigen::VectorXd LoadVector(const std::vector<Load>& loads, double t) const;

  /// Lowest n natural frequencies, Hz, from the generalised eigenproblem K phi = w^2 M phi.
  std::vector<double> Frequencies(int n) const;
  /// Static solution K u = f on the free DOFs, returned as full DOFs. Throws std::runtime_error
  /// if K is singular (e.g. "springs" with zero springs).
  Eigen::VectorXd StaticSolve(const Eigen::VectorXd& f_full) const;

 private:
  BeamParams p_;
  bool timoshenko_ = false;
  std::vector<int> free_;
  Eigen::MatrixXd M_, K_, C_;
};

/// Hermite cubic shape functions of an element of length l at local coordinate s in [0, l]:
/// w(s) = N[0] w_a + N[1] theta_a + N[2] w_b + N[3] theta_b; dN = dN/ds.
void HermiteShape(double s, double l, double N[4], double dN[4]);

/// Transverse (w) shape functions of the interdependent-interpolation Timoshenko element
/// (Friedman & Kosmatka 1993, eq. 12), DOFs (w_a, psi_a, w_b, psi_b); phi = 0 gives HermiteShape.
void TimoshenkoShape(double s, double l, double phi, double N[4], double dN[4]);

/// Element matrices, DOFs (w_a, theta_a, w_b, theta_b).
/// Euler–Bernoulli (SPEC §3).
Eigen::Matrix4d EulerBernoulliElementStiffness(double EI, double l);
Eigen::Matrix4d EulerBernoulliElementMass(double rhoA, double l);
/// Timoshenko, interdependent interpolation (Przemieniecki 1968 §5.6; Friedman & Kosmatka 1993
/// eqs. 16, 19): stiffness with phi = 12 EI / (kGA l^2), consistent mass = translational
/// (rho A) + rotary (rho I) parts.
Eigen::Matrix4d TimoshenkoElementStiffness(double EI, double kGA, double l);
Eigen::Matrix4d TimoshenkoElementMass(double rhoA, double rhoI, double phi, double l);

}  // namespace gleb::fem
