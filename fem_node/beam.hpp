#pragma once
/// Euler–Bernoulli beam discretised with cubic Hermite elements (SPEC §3).
/// Full nodal DOF order: [w_0, theta_0, w_1, theta_1, ...], w up (+y), theta = dw/dx.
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
  std::string boundary = "clamped-clamped";  ///< only value supported for now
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
  double Value(double t) const;
};

class BeamModel {
 public:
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

  /// Assembled consistent mass and stiffness on the free DOFs (boundary DOFs removed).
  const Eigen::MatrixXd& M() const { return M_; }
  const Eigen::MatrixXd& K() const { return K_; }

  /// Free <-> full DOF maps (constrained DOFs are zero in full vectors).
  Eigen::VectorXd ToFull(const Eigen::VectorXd& free) const;
  Eigen::VectorXd ToFree(const Eigen::VectorXd& full) const;
  const std::vector<int>& free_dofs() const { return free_; }

  /// Consistent nodal load (full DOFs) of a point force P (N, +y) at x.
  Eigen::VectorXd PointLoad(double x, double P) const;
  /// Consistent nodal load (full DOFs) of a uniform line load q (N/m, +y) on the whole beam.
  Eigen::VectorXd UniformLoad(double q) const;
  /// Sum of the loads at time t, full DOFs.
  Eigen::VectorXd LoadVector(const std::vector<Load>& loads, double t) const;

  /// Lowest n natural frequencies, Hz, from the generalised eigenproblem K phi = w^2 M phi.
  std::vector<double> Frequencies(int n) const;
  /// Static solution K u = f on the free DOFs, returned as full DOFs.
  Eigen::VectorXd StaticSolve(const Eigen::VectorXd& f_full) const;

 private:
  BeamParams p_;
  std::vector<int> free_;
  Eigen::MatrixXd M_, K_;
};

/// Hermite cubic shape functions of an element of length l at local coordinate s in [0, l]:
/// w(s) = N[0] w_a + N[1] theta_a + N[2] w_b + N[3] theta_b; dN = dN/ds.
void HermiteShape(double s, double l, double N[4], double dN[4]);

}  // namespace gleb::fem
