// Time integrators for M a + K u = f (SPEC §3).
#include "fem_node/integrator.hpp"

#include <stdexcept>
#include <string>
#include <utility>

namespace gleb::fem {

// SPEC §3: paper's "stable Galerkin" Newmark member (gamma_N = 1.5, beta_N = 0.8).
void GalerkinNewmark::Init(const Eigen::MatrixXd& M, const Eigen::MatrixXd& K, double dt,
                           const Eigen::VectorXd& u0, const Eigen::VectorXd& v0,
                           const Eigen::VectorXd& f0) {
  if (!(dt > 0)) throw std::invalid_argument("GalerkinNewmark::Init: dt must be > 0");
  const auto n = M.rows();
  if (M.cols() != n || K.rows() != n || K.cols() != n || u0.size() != n || v0.size() != n ||
      f0.size() != n) {
    throw std::invalid_argument("GalerkinNewmark::Init: inconsistent sizes");
  }
  a1_ = 1.5 * dt;
  a2_ = -0.5 * dt;
  a3_ = 1.25 / (dt * dt);
  a4_ = 1.25 / dt;
  a5_ = -0.375;
  M_ = M;
  Keff_.compute(K + a3_ * M);
  if (Keff_.info() != Eigen::Success) {
    throw std::runtime_error("GalerkinNewmark::Init: K + a3 M is not SPD");
  }
  G_ = Keff_.solve(Eigen::MatrixXd::Identity(n, n));
  u_ = u0;
  v_ = v0;
  // SPEC §3: A_0 = M^-1 (F_0 - K U_0).
  Eigen::LLT<Eigen::MatrixXd> mllt(M);
  if (mllt.info() != Eigen::Success) {
    throw std::runtime_error("GalerkinNewmark::Init: M is not SPD");
  }
  a_ = mllt.solve(f0 - K * u0);
}

void GalerkinNewmark::Predict(const Eigen::VectorXd& f_next, Eigen::VectorXd* u,
                              Eigen::VectorXd* v) const {
  // SPEC §3: (K + a3 M) U1 = F1 + M (a3 U + a4 V + a5 A).
  const Eigen::VectorXd u1 = Keff_.solve(f_next + M_ * (a3_ * u_ + a4_ * v_ + a5_ * a_));
  if (v) {
    const Eigen::VectorXd a1 = a3_ * (u1 - u_) - a4_ * v_ - a5_ * a_;
    *v = v_ + a2_ * a_ + a1_ * a1;
  }
  if (u) *u = u1;
}

void GalerkinNewmark::Step(const Eigen::VectorXd& f_next) {
  // SPEC §3: U1 from the factored K + a3 M, then A1, V1.
  Eigen::VectorXd u1 = Keff_.solve(f_next + M_ * (a3_ * u_ + a4_ * v_ + a5_ * a_));
  Eigen::VectorXd acc1 = a3_ * (u1 - u_) - a4_ * v_ - a5_ * a_;
  v_ += a2_ * a_ + a1_ * acc1;
  u_ = std::move(u1);
  a_ = std::move(acc1);
}

const std::vector<IntegratorEntry>& IntegratorRegistry() {
  static const std::vector<IntegratorEntry> registry = {
      {"galerkin-newmark",
       "paper's stable Galerkin Newmark member (gamma=1.5, beta=0.8), first order, dissipative",
       [] { return std::make_unique<GalerkinNewmark>(); }},
  };
  return registry;
}

std::unique_ptr<TimeIntegrator> MakeIntegrator(const std::string& name) {
  std::string valid;
  for (const auto& e : IntegratorRegistry()) {
    if (name == e.name) return e.make();
    valid += (valid.empty() ? "" : ", ") + std::string(e.name);
  }
  throw std::invalid_argument("unknown FEM integrator \"" + name + "\"; valid names: " + valid);
}

}  // namespace gleb::fem
