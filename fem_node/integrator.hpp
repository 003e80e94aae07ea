#pragma once
/// Second-order time integrators for M a + K u = f (MFEM-style: the integrator knows nothing
/// about beams). A FEM implementation is a beam discretisation plus one of these.
#include <Eigen/Dense>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace gleb::fem {

class TimeIntegrator {
 public:
  virtual ~TimeIntegrator() = default;
  /// Contract: M, K constant; factors what it needs once. a0 = M^-1 (f0 - K u0).
  virtual void Init(const Eigen::MatrixXd& M, const Eigen::MatrixXd& K, double dt,
                    const Eigen::VectorXd& u0, const Eigen::VectorXd& v0,
                    const Eigen::VectorXd& f0) = 0;
  /// Advance (u, v, a) from t to t + dt with the load at t + dt.
  virtual void Step(const Eigen::VectorXd& f_next) = 0;
  /// The state Step(f_next) would reach, without changing this integrator.
  virtual void Predict(const Eigen::VectorXd& f_next, Eigen::VectorXd* u,
                       Eigen::VectorXd* v) const = 0;
  /// d u_{n+1} / d f_{n+1} (constant); an empty matrix for explicit schemes.
  virtual const Eigen::MatrixXd& Compliance() const = 0;
  /// d v_{n+1} / d u_{n+1} at fixed state at t (0 for explicit schemes).
  virtual double VelocityFactor() const = 0;
  virtual const Eigen::VectorXd& u() const = 0;
  virtual const Eigen::VectorXd& v() const = 0;
  virtual const Eigen::VectorXd& a() const = 0;
};

/// The paper's "stable Galerkin" Newmark member (SPEC §3, paper eqs. 13–15):
/// a1 = 1.5 dt, a2 = -0.5 dt, a3 = 1.25/dt^2, a4 = 1.25/dt, a5 = -0.375.
class GalerkinNewmark final : public TimeIntegrator {
 public:
  void Init(const Eigen::MatrixXd& M, const Eigen::MatrixXd& K, double dt,
            const Eigen::VectorXd& u0, const Eigen::VectorXd& v0,
            const Eigen::VectorXd& f0) override;
  void Step(const Eigen::VectorXd& f_next) override;
  void Predict(const Eigen::VectorXd& f_next, Eigen::VectorXd* u,
               Eigen::VectorXd* v) const override;
  const Eigen::MatrixXd& Compliance() const override { return G_; }
  double VelocityFactor() const override { return a1_ * a3_; }
  const Eigen::VectorXd& u() const override { return u_; }
  const Eigen::VectorXd& v() const override { return v_; }
  const Eigen::VectorXd& a() const override { return a_; }

 private:
  double a1_ = 0, a2_ = 0, a3_ = 0, a4_ = 0, a5_ = 0;
  Eigen::MatrixXd M_;
  Eigen::LLT<Eigen::MatrixXd> Keff_;  // K + a3 M, factored once
  Eigen::MatrixXd G_;                 // Keff^-1
  Eigen::VectorXd u_, v_, a_;
};

/// Registry of FEM time integrators by scene name (LAMMPS-style keyword table).
struct IntegratorEntry {
  const char* name;
  const char* description;
  std::function<std::unique_ptr<TimeIntegrator>()> make;
};
const std::vector<IntegratorEntry>& IntegratorRegistry();
/// Throws std::invalid_argument listing the valid names if name is unknown.
std::unique_ptr<TimeIntegrator> MakeIntegrator(const std::string& name);

}  // namespace gleb::fem
