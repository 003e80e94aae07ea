// Time integrators for M a + C v + K u = f (SPEC §3).
#include "fem_node/integrator.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <utility>

namespace gleb::fem {

namespace {

void CheckSizes(const char* who, const Eigen::MatrixXd& M, const Eigen::MatrixXd& C,
                const Eigen::MatrixXd& K, double dt, const Eigen::VectorXd& u0,
                const Eigen::VectorXd& v0, const Eigen::VectorXd& f0) {
  if (!(dt > 0)) throw std::invalid_argument(std::string(who) + "::Init: dt must be > 0");
  const auto n = M.rows();
  if (M.cols() != n || K.rows() != n || K.cols() != n || C.rows() != n || C.cols() != n ||
      u0.size() != n || v0.size() != n || f0.size() != n) {
    throw std::invalid_argument(std::string(who) + "::Init: inconsistent sizes");
  }
}

// a0 = M^-1 (f0 - C v0 - K u0).
Eigen::VectorXd InitialAcceleration(const char* who, const Eigen::MatrixXd& M,
                                    const Eigen::MatrixXd& C, const Eigen::MatrixXd& K,
                                    const Eigen::VectorXd& u0, const Eigen::VectorXd& v0,
                                    const Eigen::VectorXd& f0) {
  Eigen::LLT<Eigen::MatrixXd> mllt(M);
  if (mllt.info() != Eigen::Success) {
    throw std::runtime_error(std::string(who) + "::Init: M is not SPD");
  }
  return mllt.solve(f0 - C * v0 - K * u0);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Generalised-alpha family (Chung & Hulbert 1993). With a3 = 1/(beta dt^2), a4 = 1/(beta dt),
// a5 = 1/(2 beta) - 1 and cv = gamma/(beta dt) the Newmark updates read
//   a_{n+1} = a3 (u_{n+1} - u_n) - a4 v_n - a5 a_n,
//   v_{n+1} = cv (u_{n+1} - u_n) + (1 - gamma/beta) v_n + dt (1 - gamma/(2 beta)) a_n,
// and the balance at t_{n+1-af} becomes Keff u_{n+1} = rhs with
//   Keff = (1-am) a3 M + (1-af) cv C + (1-af) K,
//   rhs  = (1-af) f_{n+1} + af f_n - am M a_n - af (C v_n + K u_n)
//          + (1-am) M (a3 u_n + a4 v_n + a5 a_n)
//          + (1-af) C (cv u_n - (1 - gamma/beta) v_n - dt (1 - gamma/(2 beta)) a_n).
// am = af = 0 and C = 0 is SPEC §3's (K + a3 M) U_{s+1} = F_{s+1} + M (a3 U_s + a4 V_s + a5 A_s).

NewmarkFamily::NewmarkFamily(double alpha_m, double alpha_f, double gamma, double beta)
    : am_(alpha_m), af_(alpha_f), gamma_(gamma), beta_(beta) {
  if (!(beta_ > 0 && gamma_ >= 0.5 && am_ < 1 && af_ < 1)) {
    throw std::invalid_argument("NewmarkFamily: need beta > 0, gamma >= 1/2, alpha_m, alpha_f < 1");
  }
}

void NewmarkFamily::Init(const Eigen::MatrixXd& M, const Eigen::MatrixXd& C,
                         const Eigen::MatrixXd& K, double dt, const Eigen::VectorXd& u0,
                         const Eigen::VectorXd& v0, const Eigen::VectorXd& f0) {
  CheckSizes("NewmarkFamily", M, C, K, dt, u0, v0, f0);
  dt_ = dt;
  M_ = M;
  C_ = C;
  K_ = K;
  const double a3 = 1.0 / (beta_ * dt * dt), cv = gamma_ / (beta_ * dt);
  Keff_.compute((1 - am_) * a3 * M + (1 - af_) * cv * C + (1 - af_) * K);
  if (Keff_.info() != Eigen::Success) {
    throw std::runtime_error("NewmarkFamily::Init: the effective stiffness is not SPD");
  }
  const auto n = M.rows();
  G_ = (1 - af_) * Keff_.solve(Eigen::MatrixXd::Identity(n, n));
  u_ = u0;
  v_ = v0;
  f_ = f0;
  a_ = InitialAcceleration("NewmarkFamily", M, C, K, u0, v0, f0);
}

void NewmarkFamily::Advance(const Eigen::VectorXd& f_next, Eigen::VectorXd* u1, Eigen::VectorXd* v1,
                            Eigen::VectorXd* a1) const {
  const double dt = dt_;
  const double a3 = 1.0 / (beta_ * dt * dt), a4 = 1.0 / (beta_ * dt), a5 = 0.5 / beta_ - 1.0;
  const double cv = gamma_ / (beta_ * dt);
  const double bv = 1.0 - gamma_ / beta_, ba = dt * (1.0 - 0.5 * gamma_ / beta_);
  Eigen::VectorXd rhs = (1 - af_) * f_next + (1 - am_) * (M_ * (a3 * u_ + a4 * v_ + a5 * a_));
  if (af_ != 0) rhs += af_ * (f_ - C_ * v_ - K_ * u_);
  if (am_ != 0) rhs -= am_ * (M_ * a_);
  rhs += (1 - af_) * (C_ * (cv * u_ - bv * v_ - ba * a_));
  *u1 = Keff_.solve(rhs);
  const Eigen::VectorXd du = *u1 - u_;
  if (a1) *a1 = a3 * du - a4 * v_ - a5 * a_;
  if (v1) *v1 = cv * du + bv * v_ + ba * a_;
}

void NewmarkFamily::Predict(const Eigen::VectorXd& f_next, Eigen::VectorXd* u,
                            Eigen::VectorXd* v) const {
  Eigen::VectorXd u1, v1;
  Advance(f_next, &u1, &v1, nullptr);
  if (u) *u = std::move(u1);
  if (v) *v = std::move(v1);
}

void NewmarkFamily::Step(const Eigen::VectorXd& f_next) {
  Eigen::VectorXd u1, v1, a1;
  Advance(f_next, &u1, &v1, &a1);
  u_ = std::move(u1);
  v_ = std::move(v1);
  a_ = std::move(a1);
  f_ = f_next;
}

// Chung & Hulbert (1993) eqs. 25, 17, 20: second order, spectral radius rho_infinity at
// omega dt -> infinity, high-frequency dissipation maximised for a given low-frequency one.
GeneralizedAlpha::GeneralizedAlpha(double rho)
    : NewmarkFamily((2 * rho - 1) / (rho + 1), rho / (rho + 1),
                    0.5 - (2 * rho - 1) / (rho + 1) + rho / (rho + 1),
                    0.25 * std::pow(1 - (2 * rho - 1) / (rho + 1) + rho / (rho + 1), 2)) {
  if (!(rho >= 0 && rho <= 1)) {
    throw std::invalid_argument("GeneralizedAlpha: rho_infinity must be in [0, 1], got " +
                                std::to_string(rho));
  }
}

// ---------------------------------------------------------------------------------------------
// Central difference, velocity-Verlet form.

void CentralDifference::Init(const Eigen::MatrixXd& M, const Eigen::MatrixXd& C,
                             const Eigen::MatrixXd& K, double dt, const Eigen::VectorXd& u0,
                             const Eigen::VectorXd& v0, const Eigen::VectorXd& f0) {
  CheckSizes("CentralDifference", M, C, K, dt, u0, v0, f0);
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> es(K, M, Eigen::EigenvaluesOnly);
  if (es.info() != Eigen::Success) {
    throw std::runtime_error("CentralDifference::Init: eigensolver failed (M not SPD?)");
  }
  omega_max_ = std::sqrt(std::max(es.eigenvalues().maxCoeff(), 0.0));
  dt_crit_ = omega_max_ > 0 ? 2.0 / omega_max_ : std::numeric_limits<double>::infinity();
  if (dt > dt_crit_) {
    char msg[256];
    std::snprintf(msg, sizeof msg,
                  "central-difference: dt = %.9e s exceeds the critical step 2/omega_max = "
                  "%.9e s (omega_max = %.9e rad/s)",
                  dt, dt_crit_, omega_max_);
    throw std::invalid_argument(msg);
  }
  dt_ = dt;
  C_ = C;
  K_ = K;
  Meff_.compute(M + 0.5 * dt * C);
  if (Meff_.info() != Eigen::Success) {
    throw std::runtime_error("CentralDifference::Init: M + dt/2 C is not SPD");
  }
  u_ = u0;
  v_ = v0;
  a_ = InitialAcceleration("CentralDifference", M, C, K, u0, v0, f0);
}

void CentralDifference::Advance(const Eigen::VectorXd& f_next, Eigen::VectorXd* u1,
                                Eigen::VectorXd* v1, Eigen::VectorXd* a1) const {
  const Eigen::VectorXd vh = v_ + 0.5 * dt_ * a_;
  *u1 = u_ + dt_ * vh;
  const Eigen::VectorXd acc = Meff_.solve(f_next - K_ * *u1 - C_ * vh);
  if (v1) *v1 = vh + 0.5 * dt_ * acc;
  if (a1) *a1 = acc;
}

void CentralDifference::Predict(const Eigen::VectorXd& f_next, Eigen::VectorXd* u,
                                Eigen::VectorXd* v) const {
  Eigen::VectorXd u1, v1;
  Advance(f_next, &u1, &v1, nullptr);
  if (u) *u = std::move(u1);
  if (v) *v = std::move(v1);
}

void CentralDifference::Step(const Eigen::VectorXd& f_next) {
  Eigen::VectorXd u1, v1, a1;
  Advance(f_next, &u1, &v1, &a1);
  u_ = std::move(u1);
  v_ = std::move(v1);
  a_ = std::move(a1);
}

// ---------------------------------------------------------------------------------------------
// Modal superposition with average-acceleration Newmark per mode.

ModalSuperposition::ModalSuperposition(int modes) : requested_(modes) {
  if (modes < 1) {
    throw std::invalid_argument("ModalSuperposition: modes must be >= 1, got " +
                                std::to_string(modes));
  }
}

void ModalSuperposition::Init(const Eigen::MatrixXd& M, const Eigen::MatrixXd& C,
                              const Eigen::MatrixXd& K, double dt, const Eigen::VectorXd& u0,
                              const Eigen::VectorXd& v0, const Eigen::VectorXd& f0) {
  CheckSizes("ModalSuperposition", M, C, K, dt, u0, v0, f0);
  dt_ = dt;
  // Eigen normalises the eigenvectors of K x = lambda M x to Phi^T M Phi = I.
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> es(K, M, Eigen::ComputeEigenvectors);
  if (es.info() != Eigen::Success) {
    throw std::runtime_error("ModalSuperposition::Init: eigensolver failed (M not SPD?)");
  }
  const int n = static_cast<int>(M.rows());
  const int N = std::min(requested_, n);
  Phi_ = es.eigenvectors().leftCols(N);
  w2_ = es.eigenvalues().head(N).cwiseMax(0.0);
  c_ = (Phi_.transpose() * C * Phi_).diagonal();
  const double a3 = 4.0 / (dt * dt), cv = 2.0 / dt;
  keff_ = w2_.array() + a3 + cv * c_.array();
  G_ = Phi_ * keff_.cwiseInverse().asDiagonal() * Phi_.transpose();
  q_ = Phi_.transpose() * (M * u0);
  qd_ = Phi_.transpose() * (M * v0);
  qdd_ = Phi_.transpose() * f0 - c_.cwiseProduct(qd_) - w2_.cwiseProduct(q_);
  u_ = Phi_ * q_;
  v_ = Phi_ * qd_;
  a_ = Phi_ * qdd_;
}

// Newmark gamma = 1/2, beta = 1/4 on q'' + c q' + w^2 q = p:
//   k_eff q1 = p1 + 4/dt^2 q + 4/dt q' + q'' + c (2/dt q + q'),  k_eff = w^2 + 4/dt^2 + 2c/dt,
//   q1' = 2/dt (q1 - q) - q',  q1'' = 4/dt^2 (q1 - q) - 4/dt q' - q''.
void ModalSuperposition::Advance(const Eigen::VectorXd& f_next, Eigen::VectorXd* q1,
                                 Eigen::VectorXd* qd1, Eigen::VectorXd* qdd1) const {
  const double dt = dt_, a3 = 4.0 / (dt * dt), a4 = 4.0 / dt, cv = 2.0 / dt;
  const Eigen::VectorXd p1 = Phi_.transpose() * f_next;
  const Eigen::VectorXd rhs = p1 + a3 * q_ + a4 * qd_ + qdd_ + c_.cwiseProduct(cv * q_ + qd_);
  *q1 = rhs.cwiseQuotient(keff_);
  const Eigen::VectorXd dq = *q1 - q_;
  if (qd1) *qd1 = cv * dq - qd_;
  if (qdd1) *qdd1 = a3 * dq - a4 * qd_ - qdd_;
}

void ModalSuperposition::Predict(const Eigen::VectorXd& f_next, Eigen::VectorXd* u,
                                 Eigen::VectorXd* v) const {
  Eigen::VectorXd q1, qd1;
  Advance(f_next, &q1, &qd1, nullptr);
  if (u) *u = Phi_ * q1;
  if (v) *v = Phi_ * qd1;
}

void ModalSuperposition::Step(const Eigen::VectorXd& f_next) {
  Eigen::VectorXd q1, qd1, qdd1;
  Advance(f_next, &q1, &qd1, &qdd1);
  q_ = std::move(q1);
  qd_ = std::move(qd1);
  qdd_ = std::move(qdd1);
  u_ = Phi_ * q_;
  v_ = Phi_ * qd_;
  a_ = Phi_ * qdd_;
}

// ---------------------------------------------------------------------------------------------

const std::vector<IntegratorEntry>& IntegratorRegistry() {
  static const std::vector<IntegratorEntry> registry = {
      {"galerkin-newmark",
       "paper's stable Galerkin Newmark member (gamma=1.5, beta=0.8), first order, dissipative",
       [](const IntegratorOptions&) { return std::make_unique<GalerkinNewmark>(); }},
      {"newmark-average",
       "Newmark average acceleration (gamma=1/2, beta=1/4), second order, no dissipation",
       [](const IntegratorOptions&) { return std::make_unique<NewmarkAverage>(); }},
      {"generalized-alpha",
       "Chung-Hulbert generalised-alpha, second order, high-frequency damping set by "
       "rho_infinity",
       [](const IntegratorOptions& o) {
         return std::make_unique<GeneralizedAlpha>(o.rho_infinity);
       }},
      {"central-difference",
       "explicit central difference (velocity Verlet), second order, dt <= 2/omega_max",
       [](const IntegratorOptions&) { return std::make_unique<CentralDifference>(); }},
      {"modal", "modal superposition of the lowest `modes` modes, average acceleration per mode",
       [](const IntegratorOptions& o) { return std::make_unique<ModalSuperposition>(o.modes); }},
  };
  return registry;
}

std::unique_ptr<TimeIntegrator> MakeIntegrator(const std::string& name,
                                               const IntegratorOptions& options) {
  std::string valid;
  for (const auto& e : IntegratorRegistry()) {
    if (name == e.name) return e.make(options);
    valid += (valid.empty() ? "" : ", ") + std::string(e.name);
  }
  throw std::invalid_argument("unknown FEM integrator \"" + name + "\"; valid names: " + valid);
}

std::unique_ptr<TimeIntegrator> MakeIntegrator(const std::string& name) {
  return MakeIntegrator(name, IntegratorOptions{});
}

}  // namespace gleb::fem
