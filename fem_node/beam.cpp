// Euler–Bernoulli beam with cubic Hermite elements (SPEC §3).
#include "fem_node/beam.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace gleb::fem {

namespace {

// SPEC §3: element stiffness K_e = EI/l^3 [...].
Eigen::Matrix4d ElementStiffness(double EI, double l) {
  Eigen::Matrix4d k;
  k << 12, 6 * l, -12, 6 * l,               //
      6 * l, 4 * l * l, -6 * l, 2 * l * l,  //
      -12, -6 * l, 12, -6 * l,              //
      6 * l, 2 * l * l, -6 * l, 4 * l * l;
  return EI / (l * l * l) * k;
}

// SPEC §3: consistent element mass M_e = rho A l/420 [...].
Eigen::Matrix4d ElementMass(double rhoA, double l) {
  Eigen::Matrix4d m;
  m << 156, 22 * l, 54, -13 * l,              //
      22 * l, 4 * l * l, 13 * l, -3 * l * l,  //
      54, 13 * l, 156, -22 * l,               //
      -13 * l, -3 * l * l, -22 * l, 4 * l * l;
  return rhoA * l / 420.0 * m;
}

}  // namespace

double Load::Value(double t) const {
  double env = 0.0;
  if (!envelope.empty()) {
    if (t <= envelope.front().first) {
      env = envelope.front().second;
    } else if (t >= envelope.back().first) {
      env = envelope.back().second;
    } else {
      // First point with time > t; t lies in [it-1, it).
      auto it = std::upper_bound(envelope.begin(), envelope.end(), t,
                                 [](double tt, const auto& p) { return tt < p.first; });
      const auto& b = *it;
      const auto& a = *(it - 1);
      const double span = b.first - a.first;
      env = span > 0 ? a.second + (b.second - a.second) * (t - a.first) / span : b.second;
    }
  }
  const double s = frequency > 0 ? std::sin(2.0 * std::numbers::pi * frequency * t + phase) : 1.0;
  return offset + env * s;
}

BeamModel::BeamModel(const BeamParams& p) : p_(p) {
  if (p_.boundary != "clamped-clamped") {
    throw std::invalid_argument("BeamModel: unsupported boundary \"" + p_.boundary +
                                "\"; allowed: \"clamped-clamped\"");
  }
  if (p_.elements < 2) {
    throw std::invalid_argument("BeamModel: elements must be >= 2 (clamped-clamped)");
  }
  if (!(p_.length > 0 && p_.thickness > 0 && p_.depth > 0 && p_.density > 0 &&
        p_.youngs_modulus > 0)) {
    throw std::invalid_argument("BeamModel: length, thickness, depth, density, E must be > 0");
  }
  const int nfull = num_full_dof();
  const double l = element_length();
  Eigen::MatrixXd Kf = Eigen::MatrixXd::Zero(nfull, nfull);
  Eigen::MatrixXd Mf = Eigen::MatrixXd::Zero(nfull, nfull);
  const Eigen::Matrix4d ke = ElementStiffness(EI(), l);
  const Eigen::Matrix4d me = ElementMass(mass_per_length(), l);
  for (int e = 0; e < p_.elements; ++e) {
    Kf.block<4, 4>(2 * e, 2 * e) += ke;
    Mf.block<4, 4>(2 * e, 2 * e) += me;
  }
  // SPEC §3 clamped–clamped: drop w, theta of the first and last node.
  for (int i = 2; i < nfull - 2; ++i) free_.push_back(i);
  const int n = num_free_dof();
  K_.resize(n, n);
  M_.resize(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      K_(i, j) = Kf(free_[i], free_[j]);
      M_(i, j) = Mf(free_[i], free_[j]);
    }
  }
}

// I = depth * thickness^3 / 12 (bending in the thickness plane).
double BeamModel::EI() const {
  return p_.youngs_modulus * p_.depth * p_.thickness * p_.thickness * p_.thickness / 12.0;
}

double BeamModel::mass_per_length() const { return p_.density * p_.thickness * p_.depth; }

Eigen::VectorXd BeamModel::ToFull(const Eigen::VectorXd& free) const {
  if (free.size() != num_free_dof()) throw std::invalid_argument("ToFull: wrong size");
  Eigen::VectorXd full = Eigen::VectorXd::Zero(num_full_dof());
  for (int i = 0; i < num_free_dof(); ++i) full(free_[i]) = free(i);
  return full;
}

Eigen::VectorXd BeamModel::ToFree(const Eigen::VectorXd& full) const {
  if (full.size() != num_full_dof()) throw std::invalid_argument("ToFree: wrong size");
  Eigen::VectorXd free(num_free_dof());
  for (int i = 0; i < num_free_dof(); ++i) free(i) = full(free_[i]);
  return free;
}

Eigen::VectorXd BeamModel::PointLoad(double x, double P) const {
  if (!(x >= 0.0 && x <= p_.length)) {
    throw std::invalid_argument("PointLoad: x = " + std::to_string(x) + " outside [0, " +
                                std::to_string(p_.length) + "]");
  }
  const double l = element_length();
  int e = static_cast<int>(std::floor(x / l));
  e = std::clamp(e, 0, p_.elements - 1);
  const double s = std::clamp(x - node_x(e), 0.0, l);
  double N[4], dN[4];
  HermiteShape(s, l, N, dN);
  Eigen::VectorXd f = Eigen::VectorXd::Zero(num_full_dof());
  for (int k = 0; k < 4; ++k) f(2 * e + k) += P * N[k];
  return f;
}

Eigen::VectorXd BeamModel::UniformLoad(double q) const {
  const double l = element_length();
  Eigen::VectorXd f = Eigen::VectorXd::Zero(num_full_dof());
  for (int e = 0; e < p_.elements; ++e) {
    f(2 * e) += q * l / 2;
    f(2 * e + 1) += q * l * l / 12;
    f(2 * e + 2) += q * l / 2;
    f(2 * e + 3) -= q * l * l / 12;
  }
  return f;
}

Eigen::VectorXd BeamModel::LoadVector(const std::vector<Load>& loads, double t) const {
  Eigen::VectorXd f = Eigen::VectorXd::Zero(num_full_dof());
  for (const Load& ld : loads) {
    const double v = ld.Value(t);
    f += ld.kind == Load::Kind::kPoint ? PointLoad(ld.x, v) : UniformLoad(v);
  }
  return f;
}

std::vector<double> BeamModel::Frequencies(int n) const {
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> es(K_, M_, Eigen::EigenvaluesOnly);
  if (es.info() != Eigen::Success) throw std::runtime_error("Frequencies: eigensolver failed");
  const Eigen::VectorXd& w2 = es.eigenvalues();  // ascending
  n = std::clamp(n, 0, static_cast<int>(w2.size()));
  std::vector<double> f(n);
  for (int i = 0; i < n; ++i) f[i] = std::sqrt(std::max(w2(i), 0.0)) / (2.0 * std::numbers::pi);
  return f;
}

Eigen::VectorXd BeamModel::StaticSolve(const Eigen::VectorXd& f_full) const {
  Eigen::LLT<Eigen::MatrixXd> llt(K_);
  if (llt.info() != Eigen::Success) throw std::runtime_error("StaticSolve: K not SPD");
  return ToFull(llt.solve(ToFree(f_full)));
}

// Standard cubic Hermite shape functions, xi = s/l (SPEC §3).
void HermiteShape(double s, double l, double N[4], double dN[4]) {
  const double xi = s / l;
  const double xi2 = xi * xi, xi3 = xi2 * xi;
  N[0] = 1 - 3 * xi2 + 2 * xi3;
  N[1] = l * (xi - 2 * xi2 + xi3);
  N[2] = 3 * xi2 - 2 * xi3;
  N[3] = l * (-xi2 + xi3);
  dN[0] = (-6 * xi + 6 * xi2) / l;
  dN[1] = 1 - 4 * xi + 3 * xi2;
  dN[2] = (6 * xi - 6 * xi2) / l;
  dN[3] = -2 * xi + 3 * xi2;
}

}  // namespace gleb::fem
