#pragma once
/// Second-order time integrators for M a + C v + K u = f (MFEM-style: the integrator knows
/// nothing about beams). A FEM implementation is a beam discretisation plus one of these.
#include <Eigen/Dense>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace gleb::fem {

class TimeIntegrator {
 public:
  virtual ~TimeIntegrator() = default;
  /// Contract: M, C, K constant; factors what it needs once. a0 = M^-1 (f0 - C v0 - K u0).
  /// Throws std::invalid_argument on inconsistent sizes, dt <= 0 or (explicit schemes) dt above
  /// the critical step.
  virtual void Init(const Eigen::MatrixXd& M, const Eigen::MatrixXd& C, const Eigen::MatrixXd& K,
                    double dt, const Eigen::VectorXd& u0, const Eigen::VectorXd& v0,
                    const Eigen::VectorXd& f0) = 0;
  /// Advance (u, v, a) from t to t + dt with the load at t + dt.
  virtual void Step(const Eigen::VectorXd& f_next) = 0;
  /// The state Step(f_next) would reach, without changing this integrator.
  virtual void Predict(const Eigen::VectorXd& f_next, Eigen::VectorXd* u,
                       Eigen::VectorXd* v) const = 0;
  /// G = d u_{n+1} / d f_{n+1} (constant): after Step(f1), u = u_pred(f0) + G (f1 - f0) exactly
  /// (u_pred from Predict(f0) before the step). An empty matrix for explicit schemes.
  virtual const Eigen::MatrixXd& Compliance() const = 0;
  /// d v_{n+1} / d u_{n+1} at fixed state at t: v = v_pred + VelocityFactor() (u - u_pred)
  /// exactly (0 for explicit schemes).
  virtual double VelocityFactor() const = 0;
  /// Largest stable dt, s (after Init); infinity for unconditionally stable schemes.
  virtual double CriticalStep() const { return std::numeric_limits<double>::infinity(); }
  virtual const Eigen::VectorXd& u() const = 0;
  virtual const Eigen::VectorXd& v() const = 0;
  virtual const Eigen::VectorXd& a() const = 0;
  /// Every vector of its state that changes from step to step (after Init: checkpoints save
  /// and restore them; the factorisations are Init's, from the constant matrices).
  virtual std::vector<Eigen::VectorXd*> History() = 0;
};

/// Generalised-alpha family (Chung & Hulbert 1993, J. Appl. Mech. 60:371) on
///   M a_{n+1-am} + C v_{n+1-af} + K u_{n+1-af} = f_{n+1-af},  x_{n+1-a} = (1-a) x_{n+1} + a x_n,
/// with the Newmark updates u_{n+1} = u_n + dt v_n + dt^2 ((1/2 - beta) a_n + beta a_{n+1}),
/// v_{n+1} = v_n + dt ((1 - gamma) a_n + gamma a_{n+1}). alpha_m = alpha_f = 0 is the classical
/// Newmark (gamma, beta) method: (K + a3 M + gamma/(beta dt) C) u_{n+1} = f_{n+1} + ...
/// The step is affine in f_{n+1} and v_{n+1} affine in u_{n+1} at fixed state at t_n:
///   Compliance = (1 - alpha_f) [(1-am)/(beta dt^2) M + (1-af) gamma/(beta dt) C + (1-af) K]^-1,
///   VelocityFactor = gamma / (beta dt)  (for every alpha_m, alpha_f: v_{n+1}, not v_{n+1-af}).
/// f_n (the load of the previous step, f0 after Init) is part of the state.
class NewmarkFamily : public TimeIntegrator {
 public:
  NewmarkFamily(double alpha_m, double alpha_f, double gamma, double beta);
  void Init(const Eigen::MatrixXd& M, const Eigen::MatrixXd& C, const Eigen::MatrixXd& K, double dt,
            const Eigen::VectorXd& u0, const Eigen::VectorXd& v0,
            const Eigen::VectorXd& f0) override;
  void Step(const Eigen::VectorXd& f_next) override;
  void Predict(const Eigen::VectorXd& f_next, Eigen::VectorXd* u,
               Eigen::VectorXd* v) const override;
  const Eigen::MatrixXd& Compliance() const override { return G_; }
  double VelocityFactor() const override { return gamma_ / (beta_ * dt_); }
  const Eigen::VectorXd& u() const override { return u_; }
  const Eigen::VectorXd& v() const override { return v_; }
  const Eigen::VectorXd& a() const override { return a_; }
  double alpha_m() const { return am_; }
  double alpha_f() const { return af_; }
  double gamma() const { return gamma_; }
  double beta() const { return beta_; }
  std::vector<Eigen::VectorXd*> History() override { return {&u_, &v_, &a_, &f_}; }

 private:
  void Advance(const Eigen::VectorXd& f_next, Eigen::VectorXd* u1, Eigen::VectorXd* v1,
               Eigen::VectorXd* a1) const;
  double am_, af_, gamma_, beta_;
  double dt_ = 0;
  Eigen::MatrixXd M_, C_, K_;
  Eigen::LLT<Eigen::MatrixXd> Keff_;  // factored once
  Eigen::MatrixXd G_;
  Eigen::VectorXd u_, v_, a_, f_;
};

/// The paper's "stable Galerkin" Newmark member (SPEC §3, paper eqs. 13–15): gamma = 1.5,
/// beta = 0.8, i.e. a1 = 1.5 dt, a2 = -0.5 dt, a3 = 1.25/dt^2, a4 = 1.25/dt, a5 = -0.375.
/// First order, unconditionally stable, dissipative.
class GalerkinNewmark final : public NewmarkFamily {
 public:
  GalerkinNewmark() : NewmarkFamily(0.0, 0.0, 1.5, 0.8) {}
};

/// Newmark average acceleration (trapezoidal rule): gamma = 1/2, beta = 1/4. Second order,
/// unconditionally stable, no numerical dissipation.
class NewmarkAverage final : public NewmarkFamily {
 public:
  NewmarkAverage() : NewmarkFamily(0.0, 0.0, 0.5, 0.25) {}
};

/// Chung–Hulbert (1993) generalised-alpha with spectral radius rho_infinity in [0, 1] at
/// omega dt -> infinity: alpha_m = (2 rho - 1)/(rho + 1), alpha_f = rho/(rho + 1),
/// gamma = 1/2 - alpha_m + alpha_f, beta = (1 - alpha_m + alpha_f)^2 / 4. Second order.
class GeneralizedAlpha final : public NewmarkFamily {
 public:
  explicit GeneralizedAlpha(double rho_infinity);
};

/// Explicit central difference in velocity-Verlet form (Newmark gamma = 1/2, beta = 0):
///   u_{n+1} = u_n + dt v_n + dt^2/2 a_n,  v* = v_n + dt/2 a_n,
///   (M + dt/2 C) a_{n+1} = f_{n+1} - K u_{n+1} - C v*,  v_{n+1} = v* + dt/2 a_{n+1}.
/// Stable for dt <= 2/omega_max (omega_max^2 = largest eigenvalue of K phi = w^2 M phi). With
/// the damping taken at v_{n+1} as above this bound holds for every modal damping ratio
/// (Hughes 1987, eq. 9.1.29 with gamma = 1/2, beta = 0: Omega_crit = 2), i.e. exactly for
/// Rayleigh (proportional) damping; the smaller bound 2/w (sqrt(1 + xi^2) - xi) is for the
/// velocity-lagged form, not used here. Non-proportional C: the bound is not guaranteed.
/// u_{n+1} does not depend on f_{n+1}: Compliance() is empty, VelocityFactor() 0.
class CentralDifference final : public TimeIntegrator {
 public:
  /// Throws std::invalid_argument if dt > CriticalStep() (message gives both, in s).
  void Init(const Eigen::MatrixXd& M, const Eigen::MatrixXd& C, const Eigen::MatrixXd& K, double dt,
            const Eigen::VectorXd& u0, const Eigen::VectorXd& v0,
            const Eigen::VectorXd& f0) override;
  void Step(const Eigen::VectorXd& f_next) override;
  void Predict(const Eigen::VectorXd& f_next, Eigen::VectorXd* u,
               Eigen::VectorXd* v) const override;
  const Eigen::MatrixXd& Compliance() const override { return empty_; }
  double VelocityFactor() const override { return 0.0; }
  double CriticalStep() const override { return dt_crit_; }
  double omega_max() const { return omega_max_; }
  std::vector<Eigen::VectorXd*> History() override { return {&u_, &v_, &a_}; }
  const Eigen::VectorXd& u() const override { return u_; }
  const Eigen::VectorXd& v() const override { return v_; }
  const Eigen::VectorXd& a() const override { return a_; }

 private:
  void Advance(const Eigen::VectorXd& f_next, Eigen::VectorXd* u1, Eigen::VectorXd* v1,
               Eigen::VectorXd* a1) const;
  double dt_ = 0, dt_crit_ = 0, omega_max_ = 0;
  Eigen::MatrixXd C_, K_, empty_;
  Eigen::LLT<Eigen::MatrixXd> Meff_;  // M + dt/2 C
  Eigen::VectorXd u_, v_, a_;
};

/// Modal superposition: the lowest N modes of K phi = w^2 M phi (M-orthonormal Phi, n x N),
/// u = Phi q. Each modal equation q'' + c_i q' + w_i^2 q = phi_i^T f, c_i = phi_i^T C phi_i
/// (= 2 xi_i w_i = alpha + beta w_i^2 for Rayleigh damping, where Phi^T C Phi is diagonal;
/// the off-diagonal modal damping of a non-proportional C is ignored), is integrated by the
/// average-acceleration Newmark rule. Compliance = Phi diag(1/k_eff,i) Phi^T,
/// k_eff,i = w_i^2 + 4/dt^2 + 2 c_i/dt; VelocityFactor = 2/dt. Initial conditions are projected
/// on the modes (q0 = Phi^T M u0), so u() after Init is the projection of u0.
class ModalSuperposition final : public TimeIntegrator {
 public:
  explicit ModalSuperposition(int modes);
  void Init(const Eigen::MatrixXd& M, const Eigen::MatrixXd& C, const Eigen::MatrixXd& K, double dt,
            const Eigen::VectorXd& u0, const Eigen::VectorXd& v0,
            const Eigen::VectorXd& f0) override;
  void Step(const Eigen::VectorXd& f_next) override;
  void Predict(const Eigen::VectorXd& f_next, Eigen::VectorXd* u,
               Eigen::VectorXd* v) const override;
  const Eigen::MatrixXd& Compliance() const override { return G_; }
  double VelocityFactor() const override { return 2.0 / dt_; }
  const Eigen::VectorXd& u() const override { return u_; }
  const Eigen::VectorXd& v() const override { return v_; }
  const Eigen::VectorXd& a() const override { return a_; }
  /// Modes actually used (min(requested, number of DOFs)), their w_i (rad/s) and c_i (1/s).
  int num_modes() const { return static_cast<int>(w2_.size()); }
  Eigen::VectorXd omegas() const { return w2_.cwiseSqrt(); }
  const Eigen::VectorXd& modal_damping() const { return c_; }
  const Eigen::MatrixXd& modes() const { return Phi_; }
  std::vector<Eigen::VectorXd*> History() override { return {&q_, &qd_, &qdd_, &u_, &v_, &a_}; }

 private:
  void Advance(const Eigen::VectorXd& f_next, Eigen::VectorXd* q1, Eigen::VectorXd* qd1,
               Eigen::VectorXd* qdd1) const;
  int requested_;
  double dt_ = 0;
  Eigen::MatrixXd Phi_, G_;
  Eigen::VectorXd w2_, c_, keff_;
  Eigen::VectorXd q_, qd_, qdd_;
  Eigen::VectorXd u_, v_, a_;
};

/// Options of the registry's constructors.
struct IntegratorOptions {
  double rho_infinity = 0.8;  ///< generalized-alpha
  int modes = 10;             ///< modal
};

/// Registry of FEM time integrators by scene name (LAMMPS-style keyword table).
struct IntegratorEntry {
  const char* name;
  const char* description;
  std::function<std::unique_ptr<TimeIntegrator>(const IntegratorOptions&)> make;
};
const std::vector<IntegratorEntry>& IntegratorRegistry();
/// Throws std::invalid_argument listing the valid names if name is unknown, or on invalid
/// options (rho_infinity outside [0, 1], modes < 1).
std::unique_ptr<TimeIntegrator> MakeIntegrator(const std::string& name,
                                               const IntegratorOptions& options);
std::unique_ptr<TimeIntegrator> MakeIntegrator(const std::string& name);

}  // namespace gleb::fem
