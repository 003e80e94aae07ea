// Euler–Bernoulli (cubic Hermite) and Timoshenko (interdependent interpolation) beam (SPEC §3).
#include "fem_node/beam.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "common/drive.hpp"

namespace gleb::fem {

namespace {

const char* const kBoundaries[] = {"clamped-clamped", "pinned-pinned", "cantilever", "springs"};
const char* const kTheories[] = {"euler-bernoulli", "timoshenko"};

template <size_t N>
bool OneOf(const std::string& v, const char* const (&allowed)[N], std::string* list) {
  bool found = false;
  list->clear();
  for (const char* a : allowed) {
    found = found || v == a;
    *list += (list->empty() ? "\"" : ", \"") + std::string(a) + "\"";
  }
  return found;
}

}  // namespace

// SPEC §3: element stiffness K_e = EI/l^3 [...].
Eigen::Matrix4d EulerBernoulliElementStiffness(double EI, double l) {
  Eigen::Matrix4d k;
  k << 12, 6 * l, -12, 6 * l,               //
      6 * l, 4 * l * l, -6 * l, 2 * l * l,  //
      -12, -6 * l, 12, -6 * l,              //
      6 * l, 2 * l * l, -6 * l, 4 * l * l;
  return EI / (l * l * l) * k;
}

// SPEC §3: consistent element mass M_e = rho A l/420 [...].
Eigen::Matrix4d EulerBernoulliElementMass(double rhoA, double l) {
  Eigen::Matrix4d m;
  m << 156, 22 * l, 54, -13 * l,              //
      22 * l, 4 * l * l, 13 * l, -3 * l * l,  //
      54, 13 * l, 156, -22 * l,               //
      -13 * l, -3 * l * l, -22 * l, 4 * l * l;
  return rhoA * l / 420.0 * m;
}

// Timoshenko element stiffness with shear deformation: Przemieniecki, Theory of Matrix
// Structural Analysis (1968), eq. 5.116; Friedman & Kosmatka, Comput. Struct. 47 (1993) 473,
// eq. 16 (exact for the static homogeneous Timoshenko equations):
//   K_e = EI / ((1 + phi) l^3) [[12, 6l, -12, 6l], [6l, (4+phi) l^2, -6l, (2-phi) l^2],
//                               [-12, -6l, 12, -6l], [6l, (2-phi) l^2, -6l, (4+phi) l^2]],
//   phi = 12 EI / (kappa G A l^2). phi = 0 gives the Euler–Bernoulli matrix.
Eigen::Matrix4d TimoshenkoElementStiffness(double EI, double kGA, double l) {
  const double phi = 12.0 * EI / (kGA * l * l);
  Eigen::Matrix4d k;
  k << 12, 6 * l, -12, 6 * l,                               //
      6 * l, (4 + phi) * l * l, -6 * l, (2 - phi) * l * l,  //
      -12, -6 * l, 12, -6 * l,                              //
      6 * l, (2 - phi) * l * l, -6 * l, (4 + phi) * l * l;
  return EI / ((1 + phi) * l * l * l) * k;
}

// Timoshenko consistent mass from the interdependent shape functions, Friedman & Kosmatka
// (1993) eq. 19 (equivalently Przemieniecki 1968 eqs. 11.41–11.42), M = M_rhoA + M_rhoI:
//   M_rhoA = rho A l / (210 (1+phi)^2) *
//     [[70p2+147p+78, (35p2+77p+44) l/4, 35p2+63p+27, -(35p2+63p+26) l/4],
//      [., (7p2+14p+8) l^2/4, (35p2+63p+26) l/4, -(7p2+14p+6) l^2/4],
//      [., ., 70p2+147p+78, -(35p2+77p+44) l/4], [., ., ., (7p2+14p+8) l^2/4]]
//   M_rhoI = rho I / (30 (1+phi)^2 l) *
//     [[36, -(15p-3) l, -36, -(15p-3) l], [., (10p2+5p+4) l^2, (15p-3) l, (5p2-5p-1) l^2],
//      [., ., 36, (15p-3) l], [., ., ., (10p2+5p+4) l^2]]   (p = phi, p2 = phi^2).
// phi = 0 gives the SPEC §3 matrix plus the classical rotary-inertia matrix rho I/(30 l) [...].
// Checked against Gauss quadrature of the shape functions in tests/fem/timoshenko_test.cpp.
Eigen::Matrix4d TimoshenkoElementMass(double rhoA, double rhoI, double phi, double l) {
  const double p = phi, p2 = phi * phi;
  const double a11 = 70 * p2 + 147 * p + 78, a12 = (35 * p2 + 77 * p + 44) * l / 4;
  const double a13 = 35 * p2 + 63 * p + 27, a14 = -(35 * p2 + 63 * p + 26) * l / 4;
  const double a22 = (7 * p2 + 14 * p + 8) * l * l / 4, a24 = -(7 * p2 + 14 * p + 6) * l * l / 4;
  Eigen::Matrix4d mt;
  mt << a11, a12, a13, a14,  //
      a12, a22, -a14, a24,   //
      a13, -a14, a11, -a12,  //
      a14, a24, -a12, a22;
  const double b12 = -(15 * p - 3) * l, b22 = (10 * p2 + 5 * p + 4) * l * l;
  const double b24 = (5 * p2 - 5 * p - 1) * l * l;
  Eigen::Matrix4d mr;
  mr << 36, b12, -36, b12,  //
      b12, b22, -b12, b24,  //
      -36, -b12, 36, -b12,  //
      b12, b24, -b12, b22;
  const double d = (1 + p) * (1 + p);
  return rhoA * l / (210.0 * d) * mt + rhoI / (30.0 * d * l) * mr;
}

double Load::Value(double t) const { return DriveValue(*this, t); }

BeamModel::BeamModel(const BeamParams& p) : p_(p) {
  std::string allowed;
  if (!OneOf(p_.boundary, kBoundaries, &allowed)) {
    throw std::invalid_argument("BeamModel: unknown boundary \"" + p_.boundary +
                                "\"; allowed: " + allowed);
  }
  if (!OneOf(p_.theory, kTheories, &allowed)) {
    throw std::invalid_argument("BeamModel: unknown theory \"" + p_.theory +
                                "\"; allowed: " + allowed);
  }
  timoshenko_ = p_.theory == "timoshenko";
  const bool cc = p_.boundary == "clamped-clamped";
  if (p_.elements < (cc ? 2 : 1)) {
    throw std::invalid_argument(cc ? "BeamModel: elements must be >= 2 (clamped-clamped)"
                                   : "BeamModel: elements must be >= 1");
  }
  if (!(p_.length > 0 && p_.thickness > 0 && p_.depth > 0 && p_.density > 0 &&
        p_.youngs_modulus > 0)) {
    throw std::invalid_argument("BeamModel: length, thickness, depth, density, E must be > 0");
  }
  if (timoshenko_ &&
      !(p_.shear_coefficient > 0 && p_.poisson_ratio > -1.0 && p_.poisson_ratio <= 0.5)) {
    throw std::invalid_argument(
        "BeamModel: timoshenko needs shear_coefficient > 0 and -1 < poisson_ratio <= 0.5");
  }
  const double springs[4] = {p_.k_trans_left, p_.k_rot_left, p_.k_trans_right, p_.k_rot_right};
  for (double k : springs) {
    if (!(k >= 0 && std::isfinite(k))) {
      throw std::invalid_argument("BeamModel: spring stiffnesses must be finite and >= 0");
    }
    if (k != 0 && p_.boundary != "springs") {
      throw std::invalid_argument(
          "BeamModel: k_trans_*/k_rot_* are used only with boundary "
          "\"springs\" (boundary is \"" +
          p_.boundary + "\")");
    }
  }
  if (!(p_.rayleigh_alpha >= 0 && p_.rayleigh_beta >= 0 && std::isfinite(p_.rayleigh_alpha) &&
        std::isfinite(p_.rayleigh_beta))) {
    throw std::invalid_argument("BeamModel: rayleigh_alpha and rayleigh_beta must be >= 0");
  }
  const int nfull = num_full_dof();
  const double l = element_length();
  Eigen::MatrixXd Kf = Eigen::MatrixXd::Zero(nfull, nfull);
  Eigen::MatrixXd Mf = Eigen::MatrixXd::Zero(nfull, nfull);
  const Eigen::Matrix4d ke = timoshenko_ ? TimoshenkoElementStiffness(EI(), shear_stiffness(), l)
                                         : EulerBernoulliElementStiffness(EI(), l);
  const Eigen::Matrix4d me =
      timoshenko_ ? TimoshenkoElementMass(mass_per_length(), rotary_inertia_per_length(),
                                          shear_parameter(), l)
                  : EulerBernoulliElementMass(mass_per_length(), l);
  for (int e = 0; e < p_.elements; ++e) {
    Kf.block<4, 4>(2 * e, 2 * e) += ke;
    Mf.block<4, 4>(2 * e, 2 * e) += me;
  }
  // Boundary conditions: constrained DOFs are dropped; springs go on the diagonal.
  std::vector<int> fixed;
  if (cc) {
    fixed = {0, 1, nfull - 2, nfull - 1};
  } else if (p_.boundary == "pinned-pinned") {
    fixed = {0, nfull - 2};
  } else if (p_.boundary == "cantilever") {
    fixed = {0, 1};
  } else {  // springs
    Kf(0, 0) += p_.k_trans_left;
    Kf(1, 1) += p_.k_rot_left;
    Kf(nfull - 2, nfull - 2) += p_.k_trans_right;
    Kf(nfull - 1, nfull - 1) += p_.k_rot_right;
  }
  for (int i = 0; i < nfull; ++i) {
    if (std::find(fixed.begin(), fixed.end(), i) == fixed.end()) free_.push_back(i);
  }
  const int n = num_free_dof();
  K_.resize(n, n);
  M_.resize(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      K_(i, j) = Kf(free_[i], free_[j]);
      M_(i, j) = Mf(free_[i], free_[j]);
    }
  }
  C_ = p_.rayleigh_alpha * M_ + p_.rayleigh_beta * K_;
}

// I = depth * thickness^3 / 12 (bending in the thickness plane).
double BeamModel::EI() const {
  return p_.youngs_modulus * p_.depth * p_.thickness * p_.thickness * p_.thickness / 12.0;
}

double BeamModel::mass_per_length() const { return p_.density * p_.thickness * p_.depth; }

double BeamModel::rotary_inertia_per_length() const {
  return p_.density * p_.depth * p_.thickness * p_.thickness * p_.thickness / 12.0;
}

double BeamModel::shear_stiffness() const {
  const double G = p_.youngs_modulus / (2.0 * (1.0 + p_.poisson_ratio));
  return p_.shear_coefficient * G * p_.thickness * p_.depth;
}

double BeamModel::shear_parameter() const {
  if (!timoshenko_) return 0.0;
  const double l = element_length();
  return 12.0 * EI() / (shear_stiffness() * l * l);
}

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
  if (timoshenko_) {
    TimoshenkoShape(s, l, shear_parameter(), N, dN);
  } else {
    HermiteShape(s, l, N, dN);
  }
  Eigen::VectorXd f = Eigen::VectorXd::Zero(num_full_dof());
  for (int k = 0; k < 4; ++k) f(2 * e + k) += P * N[k];
  return f;
}

// int_0^l N ds = l/2, l^2/12, l/2, -l^2/12 for Hermite and, for every phi, for TimoshenkoShape.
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
  // If K is SPD, solve the inverted problem M phi = mu K phi, mu = 1/w^2 (largest mu first):
  // the round-off in mu_i is ~eps mu_1, so the low modes are accurate to ~eps (w_n/w_1)^2
  // even when K is very stiff somewhere (large boundary springs). Otherwise (free rigid-body
  // modes) solve K phi = w^2 M phi, whose low modes carry ~eps w_max^2 absolute error.
  const int nd = num_free_dof();
  n = std::clamp(n, 0, nd);
  std::vector<double> f(n);
  Eigen::LLT<Eigen::MatrixXd> kllt(K_);
  if (kllt.info() == Eigen::Success) {
    Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> es(M_, K_, Eigen::EigenvaluesOnly);
    if (es.info() == Eigen::Success && es.eigenvalues()(0) > 0) {
      const Eigen::VectorXd& mu = es.eigenvalues();  // ascending
      for (int i = 0; i < n; ++i) {
        f[i] = 1.0 / (std::sqrt(mu(nd - 1 - i)) * 2.0 * std::numbers::pi);
      }
      return f;
    }
  }
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> es(K_, M_, Eigen::EigenvaluesOnly);
  if (es.info() != Eigen::Success) throw std::runtime_error("Frequencies: eigensolver failed");
  const Eigen::VectorXd& w2 = es.eigenvalues();  // ascending
  for (int i = 0; i < n; ++i) f[i] = std::sqrt(std::max(w2(i), 0.0)) / (2.0 * std::numbers::pi);
  return f;
}

Eigen::VectorXd BeamModel::StaticSolve(const Eigen::VectorXd& f_full) const {
  Eigen::LLT<Eigen::MatrixXd> llt(K_);
  if (llt.info() != Eigen::Success) {
    throw std::runtime_error("StaticSolve: K is not SPD (boundary \"" + p_.boundary +
                             "\" leaves rigid-body modes?)");
  }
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

namespace gleb::fem {

// Friedman & Kosmatka (1993) eq. 12: w shape functions of the interdependent-interpolation
// element (cubic w, quadratic psi, exact for the static homogeneous Timoshenko equations).
void TimoshenkoShape(double s, double l, double phi, double N[4], double dN[4]) {
  const double xi = s / l;
  const double xi2 = xi * xi, xi3 = xi2 * xi;
  const double c = 1.0 / (1.0 + phi);
  N[0] = c * (2 * xi3 - 3 * xi2 - phi * xi + 1 + phi);
  N[1] = c * l * (xi3 - (2 + phi / 2) * xi2 + (1 + phi / 2) * xi);
  N[2] = -c * (2 * xi3 - 3 * xi2 - phi * xi);
  N[3] = c * l * (xi3 - (1 - phi / 2) * xi2 - (phi / 2) * xi);
  dN[0] = c * (6 * xi2 - 6 * xi - phi) / l;
  dN[1] = c * (3 * xi2 - (4 + phi) * xi + 1 + phi / 2);
  dN[2] = -c * (6 * xi2 - 6 * xi - phi) / l;
  dN[3] = c * (3 * xi2 - (2 - phi) * xi - phi / 2);
}

}  // namespace gleb::fem
