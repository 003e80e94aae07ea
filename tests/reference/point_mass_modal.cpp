#include "tests/reference/point_mass_modal.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <stdexcept>

namespace gleb::reference {
namespace {

// f(x) = cos(x) - 1/cosh(x); its roots are those of cos(x) cosh(x) = 1 without overflow.
double RootFunction(double x) { return std::cos(x) - 1.0 / std::cosh(x); }
double RootDerivative(double x) { return -std::sin(x) + std::tanh(x) / std::cosh(x); }

// Gauss-Legendre nodes/weights on [-1, 1] (Newton on the Legendre recurrence).
void GaussLegendre(int n, std::vector<double>& nodes, std::vector<double>& weights) {
  nodes.assign(n, 0.0);
  weights.assign(n, 0.0);
  for (int i = 0; i < n; ++i) {
    double x = std::cos(std::numbers::pi * (i + 0.75) / (n + 0.5));
    double dp = 0.0;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1.0, p1 = x;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      dp = n * (x * p1 - p0) / (x * x - 1.0);
      const double dx = p1 / dp;
      x -= dx;
      if (std::abs(dx) < 1e-16) break;
    }
    nodes[i] = x;
    weights[i] = 2.0 / ((1.0 - x * x) * dp * dp);
  }
}

struct CoupledSystem {
  Eigen::VectorXd omega2;  // eigenvalues of K v = omega^2 M v
  Eigen::MatrixXd vecs;    // M-orthonormal eigenvectors (columns)
  Eigen::VectorXd phi_mid;
  Eigen::VectorXd k;
  Eigen::VectorXd load_const;  // modal load of gravity (point mass + beam)
  Eigen::MatrixXd mass;
};

CoupledSystem BuildCoupled(const PointMassBeamParams& p) {
  const ModalData d = BuildModalData(p);
  const int n = p.modes;
  CoupledSystem s;
  s.phi_mid = Eigen::Map<const Eigen::VectorXd>(d.phi_mid.data(), n);
  s.k = Eigen::Map<const Eigen::VectorXd>(d.modal_stiff.data(), n);
  const Eigen::VectorXd fg = Eigen::Map<const Eigen::VectorXd>(d.gravity_load.data(), n);
  s.mass = Eigen::Map<const Eigen::VectorXd>(d.modal_mass.data(), n).asDiagonal();
  s.mass += p.point_mass * s.phi_mid * s.phi_mid.transpose();
  const Eigen::MatrixXd K = s.k.asDiagonal();
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> es(K, s.mass);
  if (es.info() != Eigen::Success) throw std::runtime_error("eigen solver failed");
  s.omega2 = es.eigenvalues();
  s.vecs = es.eigenvectors();
  s.load_const = -p.point_mass * p.gravity * s.phi_mid + fg;
  return s;
}

Eigen::VectorXd StaticModal(const CoupledSystem& s, double P0) {
  return ((s.phi_mid * P0 + s.load_const).array() / s.k.array()).matrix();
}

}  // namespace

double ClampedClampedRoot(int n) {
  if (n < 1) throw std::invalid_argument("root index must be >= 1");
  // The n-th root lies within (n + 1/2) pi +- 0.1 (offset 0.0176 for n = 1, then smaller).
  const double c = (n + 0.5) * std::numbers::pi;
  double a = c - 0.1, b = c + 0.1;
  double fa = RootFunction(a);
  if (fa * RootFunction(b) > 0) throw std::runtime_error("root not bracketed");
  for (int it = 0; it < 60; ++it) {
    const double m = 0.5 * (a + b);
    const double fm = RootFunction(m);
    if (fa * fm <= 0) {
      b = m;
    } else {
      a = m;
      fa = fm;
    }
  }
  double x = 0.5 * (a + b);
  for (int it = 0; it < 3; ++it) x -= RootFunction(x) / RootDerivative(x);
  return x;
}

double ClampedClampedMode(double beta_l, double length, double x) {
  // With e = exp(-bL) and S = 1 - e^2 - 2 e sin(bL) (= 2 e (sinh bL - sin bL)):
  //   sigma     = (1 + e^2 - 2 e cos bL) / S,
  //   1 - sigma = 2 e (cos bL - sin bL - e) / S,
  //   cosh z - sigma sinh z = e^z (1 - sigma)/2 + e^-z (1 + sigma)/2
  //                         = e^(z - bL) (cos bL - sin bL - e) / S + e^-z (1 + sigma)/2,
  // free of the cancellation of large cosh and sinh for the higher modes.
  const double bl = beta_l;
  const double z = bl * x / length;
  const double e = std::exp(-bl);
  const double S = 1.0 - e * e - 2.0 * e * std::sin(bl);
  const double sigma = (1.0 + e * e - 2.0 * e * std::cos(bl)) / S;
  const double hyper =
      std::exp(z - bl) * (std::cos(bl) - std::sin(bl) - e) / S + 0.5 * std::exp(-z) * (1.0 + sigma);
  return hyper - std::cos(z) + sigma * std::sin(z);
}

ModalData BuildModalData(const PointMassBeamParams& p) {
  if (p.modes < 1) throw std::invalid_argument("modes must be >= 1");
  const double L = p.length;
  const double A = p.thickness * p.depth;
  const double I = p.depth * std::pow(p.thickness, 3) / 12.0;
  const double EI = p.youngs_modulus * I;
  const double rhoA = p.density * A;

  // Composite Gauss-Legendre: 12 points on each of 16 panels per half-wave of the highest mode.
  std::vector<double> gx, gw;
  GaussLegendre(12, gx, gw);
  const int panels = 16 * (2 * p.modes + 1);
  const double h = L / panels;

  ModalData d;
  for (int j = 0; j < p.modes; ++j) {
    const double bl = ClampedClampedRoot(2 * j + 1);
    double int_phi2 = 0.0, int_phi = 0.0;
    for (int e = 0; e < panels; ++e) {
      for (std::size_t g = 0; g < gx.size(); ++g) {
        const double x = h * (e + 0.5 * (gx[g] + 1.0));
        const double phi = ClampedClampedMode(bl, L, x);
        int_phi2 += 0.5 * h * gw[g] * phi * phi;
        int_phi += 0.5 * h * gw[g] * phi;
      }
    }
    const double b = bl / L;
    const double omega2 = EI * std::pow(b, 4) / rhoA;
    d.beta_l.push_back(bl);
    d.modal_mass.push_back(rhoA * int_phi2);
    d.modal_stiff.push_back(omega2 * rhoA * int_phi2);
    d.phi_mid.push_back(ClampedClampedMode(bl, L, 0.5 * L));
    d.gravity_load.push_back(p.beam_gravity ? -rhoA * p.gravity * int_phi : 0.0);
  }
  return d;
}

std::vector<double> SimulateMidspan(const PointMassBeamParams& p,
                                    const std::function<double(double)>& force, double t_end,
                                    double dt, const std::vector<double>& sample_times,
                                    std::optional<double> initial_static_force,
                                    const std::function<double(double)>& gravity_of_t) {
  // The constant modal load c is linear in gravity: scaled by G(t) / g.
  const auto G = [&](double t) { return gravity_of_t ? gravity_of_t(t) / p.gravity : 1.0; };
  if (!(dt > 0) || !(t_end >= 0)) throw std::invalid_argument("bad dt / t_end");
  for (double ts : sample_times) {
    if (ts < 0 || ts > t_end * (1 + 1e-12)) throw std::invalid_argument("sample out of range");
  }
  const CoupledSystem s = BuildCoupled(p);
  const int n = p.modes;
  const Eigen::VectorXd a = s.vecs.transpose() * s.phi_mid;     // modal load per unit F
  const Eigen::VectorXd c = s.vecs.transpose() * s.load_const;  // constant modal load
  const Eigen::ArrayXd w2 = s.omega2.array();
  const Eigen::ArrayXd w = w2.sqrt();

  Eigen::VectorXd eta = Eigen::VectorXd::Zero(n), vel = Eigen::VectorXd::Zero(n);
  if (initial_static_force) {
    const Eigen::VectorXd q0 = StaticModal(s, *initial_static_force);
    eta = s.vecs.transpose() * s.mass * q0;  // V^T M V = I
  }

  std::vector<std::size_t> order(sample_times.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](std::size_t i, std::size_t j) { return sample_times[i] < sample_times[j]; });
  std::vector<double> out(sample_times.size(), 0.0);
  std::size_t next = 0;
  while (next < order.size() && sample_times[order[next]] <= 0.0) {
    out[order[next++]] = a.dot(eta);
  }

  // Exact solution of eta'' + w^2 eta = g0 + slope tau from state (e0, v0) at tau.
  auto advance = [&](const Eigen::ArrayXd& e0, const Eigen::ArrayXd& v0, const Eigen::ArrayXd& g0,
                     const Eigen::ArrayXd& slope, double tau, Eigen::ArrayXd& e1,
                     Eigen::ArrayXd& v1) {
    const Eigen::ArrayXd A = e0 - g0 / w2;
    const Eigen::ArrayXd B = (v0 - slope / w2) / w;
    const Eigen::ArrayXd cs = (w * tau).cos(), sn = (w * tau).sin();
    e1 = (g0 + slope * tau) / w2 + A * cs + B * sn;
    v1 = slope / w2 - A * w * sn + B * w * cs;
  };

  const long steps = std::max(0L, static_cast<long>(std::ceil(t_end / dt - 1e-9)));
  double f0 = force(0.0), s0 = G(0.0);
  for (long k = 0; k < steps && next < order.size(); ++k) {
    const double t0 = k * dt;
    const double t1 = std::min((k + 1) * dt, t_end);
    const double h = t1 - t0;
    const double f1 = force(t1), s1 = G(t1);
    const Eigen::ArrayXd g0 = (a * f0 + c * s0).array();
    const Eigen::ArrayXd slope = (a * ((f1 - f0) / h) + c * ((s1 - s0) / h)).array();
    Eigen::ArrayXd e1, v1;
    const bool last = (k + 1 == steps);
    while (next < order.size() && (sample_times[order[next]] <= t1 || last)) {
      const double tau = std::min(sample_times[order[next]], t1) - t0;
      advance(eta.array(), vel.array(), g0, slope, tau, e1, v1);
      out[order[next++]] = a.dot(e1.matrix());
    }
    advance(eta.array(), vel.array(), g0, slope, h, e1, v1);
    eta = e1.matrix();
    vel = v1.matrix();
    f0 = f1;
    s0 = s1;
  }
  return out;
}

double FundamentalFrequency(const PointMassBeamParams& p) {
  const CoupledSystem s = BuildCoupled(p);
  return std::sqrt(s.omega2.minCoeff()) / (2.0 * std::numbers::pi);
}

double StaticMidspan(const PointMassBeamParams& p, double P0) {
  const CoupledSystem s = BuildCoupled(p);
  return s.phi_mid.dot(StaticModal(s, P0));
}

}  // namespace gleb::reference
