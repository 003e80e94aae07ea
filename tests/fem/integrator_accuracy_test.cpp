// Accuracy of the swappable FEM time integrators (issue 4): convergence order, numerical
// dissipation, stability limit, Rayleigh damping, modal truncation, compliance relations.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "fem_node/beam.hpp"
#include "fem_node/integrator.hpp"

namespace gleb::fem {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
constexpr double kPi = std::numbers::pi;

MatrixXd Scalar(double x) { return MatrixXd::Constant(1, 1, x); }
VectorXd Vec(double x) { return VectorXd::Constant(1, x); }

const char* const kImplicit[] = {"galerkin-newmark", "newmark-average", "generalized-alpha",
                                 "modal"};

// The forced single-DOF problem of integrator_test.cpp: m u'' + k u = F sin(W t), u(0) =
// u'(0) = 0, w = 2 pi; max |error| over t in [0, 4 s] at step dt.
double ForcedSdofMaxError(const std::string& name, double dt) {
  const double m = 1.0, k = 4 * kPi * kPi;
  const double w = std::sqrt(k / m), W = 2 * kPi * 0.37, F = 3.0, T = 4.0;
  auto exact = [&](double t) {
    return F / (k - m * W * W) * (std::sin(W * t) - W / w * std::sin(w * t));
  };
  auto integ = MakeIntegrator(name);
  integ->Init(Scalar(m), Scalar(0), Scalar(k), dt, Vec(0), Vec(0), Vec(0));
  const int steps = static_cast<int>(std::lround(T / dt));
  double err = 0;
  for (int s = 1; s <= steps; ++s) {
    const double t = s * dt;
    integ->Step(Vec(F * std::sin(W * t)));
    err = std::max(err, std::abs(integ->u()(0) - exact(t)));
  }
  return err;
}

TEST(FemIntegratorAccuracy, ConvergenceOrders) {
  // dt = T_natural/200 ... T_natural/6400. The observed order of the finest pair is asserted
  // in a +-0.1 window around the theoretical one; the printed table shows the orders settle
  // (pre-asymptotic only at the coarsest steps, and only for galerkin-newmark).
  struct Case {
    const char* name;
    double order;
  };
  const std::vector<double> dts = {0.005, 0.0025, 0.00125, 0.000625, 0.0003125, 0.00015625};
  for (const Case& c :
       {Case{"galerkin-newmark", 1}, Case{"newmark-average", 2}, Case{"generalized-alpha", 2},
        Case{"central-difference", 2}, Case{"modal", 2}}) {
    std::vector<double> errs;
    std::printf("%-18s", c.name);
    for (double dt : dts) {
      errs.push_back(ForcedSdofMaxError(c.name, dt));
      std::printf(" %.3e", errs.back());
      if (errs.size() > 1) {
        std::printf(" (%.3f)", std::log2(errs[errs.size() - 2] / errs.back()));
      }
    }
    std::printf("\n");
    const double order = std::log2(errs[errs.size() - 2] / errs.back());
    EXPECT_GE(order, c.order - 0.1) << c.name;
    EXPECT_LE(order, c.order + 0.1) << c.name;
  }
}

// Amplification matrix of the generalised-alpha family (Newmark for am = af = 0) for the
// undamped oscillator, state (u, dt v, dt^2 a), Omega = w dt (Chung & Hulbert 1993 eq. 8),
// written independently of the library.
double SpectralRadius(double am, double af, double gamma, double beta, double Om) {
  Eigen::Matrix3d A;
  for (int j = 0; j < 3; ++j) {
    const Eigen::Vector3d x = Eigen::Vector3d::Unit(j);
    const double U = x(0), V = x(1), Ac = x(2), O2 = Om * Om;
    const double A1 = -(am * Ac + O2 * (U + (1 - af) * V + (1 - af) * (0.5 - beta) * Ac)) /
                      ((1 - am) + (1 - af) * beta * O2);
    A(0, j) = U + V + (0.5 - beta) * Ac + beta * A1;
    A(1, j) = V + (1 - gamma) * Ac + gamma * A1;
    A(2, j) = A1;
  }
  return A.eigenvalues().cwiseAbs().maxCoeff();
}

// Free vibration m = 1, w = 2 pi, u0 = 1, v0 = 0, N steps of dt = T/N; returns E_N/E_0 with
// E = (m v^2 + k u^2)/2 (or, if modified, the central-difference invariant
// m v^2/2 + k (1 - Omega^2/4) u^2/2).
double EnergyRatio(TimeIntegrator* integ, int per_period, int periods, bool modified = false) {
  const double m = 1.0, w = 2 * kPi, k = w * w, dt = 1.0 / per_period, Om = w * dt;
  const double kk = modified ? k * (1 - Om * Om / 4) : k;
  integ->Init(Scalar(m), Scalar(0), Scalar(k), dt, Vec(1), Vec(0), Vec(0));
  const double E0 = 0.5 * kk;
  for (int s = 0; s < per_period * periods; ++s) integ->Step(Vec(0));
  const double u = integ->u()(0), v = integ->v()(0);
  return (0.5 * m * v * v + 0.5 * kk * u * u) / E0;
}

// Per-step energy decay factor r_fit^2 from a least-squares fit of ln E_n against n over
// periods 2..21 (the first period lets the spurious root die out; an integer number of periods
// averages out the oscillation of E along the orbit).
double FittedRadius(TimeIntegrator* integ, int per_period) {
  const double m = 1.0, w = 2 * kPi, k = w * w, dt = 1.0 / per_period;
  integ->Init(Scalar(m), Scalar(0), Scalar(k), dt, Vec(1), Vec(0), Vec(0));
  for (int s = 0; s < per_period; ++s) integ->Step(Vec(0));
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  const int cnt = 20 * per_period;
  for (int s = 0; s < cnt; ++s) {
    integ->Step(Vec(0));
    const double u = integ->u()(0), v = integ->v()(0);
    const double y = std::log(0.5 * m * v * v + 0.5 * k * u * u);
    sx += s;
    sy += y;
    sxx += static_cast<double>(s) * s;
    sxy += s * y;
  }
  const double slope = (cnt * sxy - sx * sy) / (cnt * sxx - sx * sx);  // = 2 ln r
  return std::exp(0.5 * slope);
}

TEST(FemIntegratorAccuracy, NumericalDissipationPerPeriod) {
  // Free vibration at Omega = w dt = 2 pi / 20 = 0.314 (20 steps per period). Expected energy
  // ratio per period for the dissipative schemes: rho(Omega)^(2N), rho = spectral radius of
  // the amplification matrix (computed independently above), N = 20.
  // (a) One period, E_N/E_0: differs from rho^2N because the energy is not the eigen-norm of
  //     the (non-normal) amplification matrix, so E oscillates along the orbit, plus the
  //     decaying spurious root. Measured deviations 4.2e-2 (galerkin-newmark), 2.4e-6 ..
  //     1.4e-2 (generalized-alpha rho_inf 0.8 .. 0); they shrink as Omega^3 .. Omega^4
  //     (NumericalDissipationConvergence), tolerance 6e-2.
  // (b) The per-step decay fitted over 20 periods averages the oscillation out:
  //     |ln r_fit / ln rho - 1| asserted < 1e-2 (measured: printed, <= 1.2e-3), which tells
  //     rho_inf = 0.8 from 0.7 or 0.9 (their ln rho differ by factors 4 and 9 here).
  const int N = 20;
  const double Om = 2 * kPi / N;
  std::printf("Omega = w dt = %.4f, %d steps per period:\n", Om, N);
  struct Case {
    const char* label;
    double rho_inf;  // < 0: galerkin-newmark
  };
  for (const Case& c : {Case{"galerkin-newmark", -1}, Case{"gen-alpha rho_inf 1.0", 1.0},
                        Case{"gen-alpha rho_inf 0.9", 0.9}, Case{"gen-alpha rho_inf 0.8", 0.8},
                        Case{"gen-alpha rho_inf 0.7", 0.7}, Case{"gen-alpha rho_inf 0.5", 0.5},
                        Case{"gen-alpha rho_inf 0.0", 0.0}}) {
    std::unique_ptr<NewmarkFamily> g1, g2;
    if (c.rho_inf < 0) {
      g1 = std::make_unique<GalerkinNewmark>();
      g2 = std::make_unique<GalerkinNewmark>();
    } else {
      g1 = std::make_unique<GeneralizedAlpha>(c.rho_inf);
      g2 = std::make_unique<GeneralizedAlpha>(c.rho_inf);
    }
    const double r = SpectralRadius(g1->alpha_m(), g1->alpha_f(), g1->gamma(), g1->beta(), Om);
    const double e = EnergyRatio(g1.get(), N, 1), ex = std::pow(r, 2 * N);
    const double rfit = FittedRadius(g2.get(), N);
    const double dexp = r < 1 ? std::log(rfit) / std::log(r) - 1 : 0.0;
    std::printf(
        "  %-22s E_N/E_0 %.8f  rho %.8f  rho^2N %.8f  (ratio-1 %+.2e)  fitted r %.8f "
        "(ln r_fit/ln rho - 1 = %+.2e)\n",
        c.label, e, r, ex, e / ex - 1, rfit, dexp);
    EXPECT_NEAR(e / ex, 1.0, 6e-2) << c.label;
    if (c.rho_inf == 1.0) {
      EXPECT_NEAR(e, 1.0, 1e-12);  // rho_inf = 1 is the trapezoidal rule
      EXPECT_NEAR(rfit, 1.0, 1e-13);
    } else {
      EXPECT_LT(e, 1.0) << c.label;
      EXPECT_LT(std::abs(dexp), 1e-2) << c.label;
    }
  }
  {
    NewmarkAverage g;
    const double e = EnergyRatio(&g, N, 1);
    NewmarkAverage h;
    const double e100 = EnergyRatio(&h, N, 100);
    std::printf("  newmark-average        E_N/E_0 - 1 = %.2e, after 100 periods %.2e\n", e - 1,
                e100 - 1);
    EXPECT_NEAR(e, 1.0, 1e-12);  // trapezoidal rule conserves the quadratic energy exactly
    EXPECT_NEAR(e100, 1.0, 1e-11);
  }
  {
    CentralDifference g;
    const double e = EnergyRatio(&g, N, 100, true);
    CentralDifference h;
    const double eraw = EnergyRatio(&h, N, 100, false);
    std::printf(
        "  central-difference     modified energy after 100 periods - 1 = %.2e (plain "
        "energy %.2e)\n",
        e - 1, eraw - 1);
    EXPECT_NEAR(e, 1.0, 1e-12);  // symplectic: exact invariant of the linear map, round-off
  }
}

TEST(FemIntegratorAccuracy, NumericalDissipationConvergence) {
  // Justifies the one-period tolerance above: |E_N/E_0 / rho^2N - 1| falls with Omega
  // (~Omega^3 for galerkin-newmark, ~Omega^4 for generalized-alpha); asserted: it falls by
  // > 5x when Omega halves.
  for (double rho : {-1.0, 0.8, 0.5, 0.0}) {
    double prev = 0;
    for (int N : {20, 40, 80}) {
      std::unique_ptr<NewmarkFamily> g;
      if (rho < 0) {
        g = std::make_unique<GalerkinNewmark>();
      } else {
        g = std::make_unique<GeneralizedAlpha>(rho);
      }
      const double Om = 2 * kPi / N;
      const double r = SpectralRadius(g->alpha_m(), g->alpha_f(), g->gamma(), g->beta(), Om);
      const double dev = std::abs(EnergyRatio(g.get(), N, 1) / std::pow(r, 2 * N) - 1);
      std::printf("%s %.1f N %2d: |E_N/E_0 / rho^2N - 1| = %.3e", rho < 0 ? "galerkin" : "rho_inf",
                  rho < 0 ? 0.0 : rho, N, dev);
      if (prev > 0) {
        std::printf(" (ratio %.2f)", prev / dev);
        EXPECT_GT(prev / dev, 5.0) << rho << " " << N;
      }
      std::printf("\n");
      prev = dev;
    }
  }
}

// Parses the number after `key` in `s`.
double NumberAfter(const std::string& s, const std::string& key) {
  const auto p = s.find(key);
  if (p == std::string::npos) return -1;
  return std::strtod(s.c_str() + p + key.size(), nullptr);
}

TEST(FemIntegratorAccuracy, CentralDifferenceCriticalStep) {
  // Single DOF: omega = 2 pi exactly, limit 2/omega = 1/pi s.
  {
    const double limit = 1 / kPi;
    CentralDifference cd;
    try {
      cd.Init(Scalar(1), Scalar(0), Scalar(4 * kPi * kPi), 1.001 * limit, Vec(1), Vec(0), Vec(0));
      FAIL() << "expected std::invalid_argument";
    } catch (const std::invalid_argument& e) {
      std::printf("%s\n", e.what());
      const double reported = NumberAfter(e.what(), "2/omega_max = ");
      EXPECT_NEAR(reported / limit, 1.0, 1e-8) << e.what();  // printed with 10 digits
      EXPECT_NEAR(NumberAfter(e.what(), "dt = ") / (1.001 * limit), 1.0, 1e-8) << e.what();
    }
    // Just below the limit it runs and stays bounded: the invariant v^2 + w^2 (1 - Omega^2/4)
    // u^2 with u0 = 1, v0 = 0 gives |u| <= 1 (asserted 1 + 1e-9). Damped oscillators
    // (xi = 0.5, 2; C taken at v_{n+1}) are stable at the same step (the limit does not depend
    // on xi in this form, Hughes 1987 eq. 9.1.29) and decay (asserted |u| < 1e-6 at the end).
    for (double xi : {0.0, 0.5, 2.0}) {
      CentralDifference ok;
      const double c = 2 * xi * 2 * kPi;
      ok.Init(Scalar(1), Scalar(c), Scalar(4 * kPi * kPi), 0.999 * limit, Vec(1), Vec(0), Vec(0));
      EXPECT_NEAR(ok.CriticalStep() / limit, 1.0, 1e-14);
      double umax = 0;
      for (int s = 0; s < 20000; ++s) {
        ok.Step(Vec(0));
        umax = std::max(umax, std::abs(ok.u()(0)));
      }
      std::printf("xi %.1f at dt = 0.999 dt_crit: max |u| over 20000 steps %.3f, final %.3e\n", xi,
                  umax, std::abs(ok.u()(0)));
      EXPECT_LT(umax, 1.0 + 1e-9) << xi;
      if (xi > 0) {
        EXPECT_LT(std::abs(ok.u()(0)), 1e-6) << xi;
      }
    }
  }
  // Table 1 beam: omega_max from the inverted eigenproblem (M phi = mu K phi, mu_min).
  {
    const BeamModel b(BeamParams{});
    Eigen::GeneralizedSelfAdjointEigenSolver<MatrixXd> es(b.M(), b.K(), Eigen::EigenvaluesOnly);
    const double limit = 2 * std::sqrt(es.eigenvalues()(0));
    const int n = b.num_free_dof();
    auto cd = MakeIntegrator("central-difference");
    try {
      cd->Init(b.M(), b.C(), b.K(), 1.01 * limit, VectorXd::Zero(n), VectorXd::Zero(n),
               VectorXd::Zero(n));
      FAIL() << "expected std::invalid_argument";
    } catch (const std::invalid_argument& e) {
      std::printf("%s\n", e.what());
      // Eigenvalue round-off ~1e-15 relative on omega_max: 1e-8.
      EXPECT_NEAR(NumberAfter(e.what(), "2/omega_max = ") / limit, 1.0, 1e-8) << e.what();
    }
    cd->Init(b.M(), b.C(), b.K(), 0.99 * limit, VectorXd::Zero(n), VectorXd::Zero(n),
             VectorXd::Zero(n));
    EXPECT_NEAR(cd->CriticalStep() / limit, 1.0, 1e-8);
    EXPECT_EQ(cd->Compliance().size(), 0);
    EXPECT_EQ(cd->VelocityFactor(), 0.0);
  }
}

// Midspan displacement history of the Table 1 beam under a midspan step load P(t > 0) = 1 mN
// over 20 ms (dt = 1e-5 s).
std::vector<double> MidspanHistory(TimeIntegrator* integ) {
  const BeamModel b(BeamParams{});
  const int n = b.num_free_dof(), steps = 2000;
  const VectorXd f = b.ToFree(b.PointLoad(0.05, 1e-3));
  integ->Init(b.M(), b.C(), b.K(), 1e-5, VectorXd::Zero(n), VectorXd::Zero(n), VectorXd::Zero(n));
  const int mid = 2 * 25 - 2;  // free index of w_25 (clamped: full index minus 2)
  std::vector<double> w;
  for (int s = 0; s < steps; ++s) {
    integ->Step(f);
    w.push_back(integ->u()(mid));
  }
  return w;
}

TEST(FemIntegratorAccuracy, ModalSuperpositionTruncation) {
  // Reference: newmark-average on all 98 DOFs, same dt, so only the modal truncation differs.
  // A midspan load excites the symmetric modes only, so N = 2k and 2k - 1 give the same
  // result; the omitted symmetric modes carry a static share ~ sum_{i > N} 1/w_i^2 ~ N^-3.
  // Measured (table): 3.2e-2, 3.2e-2, 6.3e-3, 9.4e-4, 1.24e-4, 1.25e-5 for N = 1 .. 32: the
  // error falls ~N^-3 (ratio 7.6 from N = 8 to 16, asserted > 5). Asserted: non-increasing in
  // N (1e-9 relative slack), < 2e-4 at N = 16, and with all 98 modes (the same scheme as the
  // reference) round-off: eps (w_max/w_1)^2 ~ 7e-9, asserted < 1e-7 (measured 8e-10).
  NewmarkAverage full;
  const std::vector<double> ref = MidspanHistory(&full);
  double peak = 0;
  for (double w : ref) peak = std::max(peak, std::abs(w));
  std::printf("modes  max|w_modal - w_full| / max|w_full|\n");
  double prev = 1e300;
  for (int N : {1, 2, 4, 8, 16, 32, 98}) {
    IntegratorOptions o;
    o.modes = N;
    auto modal = MakeIntegrator("modal", o);
    const std::vector<double> w = MidspanHistory(modal.get());
    double err = 0;
    for (size_t i = 0; i < w.size(); ++i) err = std::max(err, std::abs(w[i] - ref[i]));
    err /= peak;
    std::printf("%5d  %.4e\n", N, err);
    EXPECT_LE(err, prev * (1 + 1e-9)) << N;
    if (N == 16) {
      EXPECT_LT(err, 2e-4);
      EXPECT_GT(prev / err, 5.0);
    }
    if (N == 98) {
      EXPECT_LT(err, 1e-7);
    }
    prev = err;
  }
}

// Damping ratio of the midspan free decay of mode 1 of the Table 1 beam with Rayleigh damping,
// from a linear fit of ln(peak) against the peak index (log decrement delta per period;
// xi = delta / sqrt(4 pi^2 + delta^2)). Peaks refined by a parabola through 3 samples.
double MeasuredDampingRatio(TimeIntegrator* integ, const BeamModel& b, double steps_per_period) {
  Eigen::GeneralizedSelfAdjointEigenSolver<MatrixXd> es(b.K(), b.M());
  const VectorXd phi1 = es.eigenvectors().col(0);
  const double w1 = std::sqrt(es.eigenvalues()(0)), dt = 2 * kPi / w1 / steps_per_period;
  const int n = b.num_free_dof(), mid = 2 * 25 - 2;
  const VectorXd u0 = 1e-4 / phi1(mid) * phi1;
  integ->Init(b.M(), b.C(), b.K(), dt, u0, VectorXd::Zero(n), VectorXd::Zero(n));
  std::vector<double> w = {u0(mid)}, peaks;
  const int periods = 10;
  for (int s = 0; s < static_cast<int>(periods * steps_per_period) + 2; ++s) {
    integ->Step(VectorXd::Zero(n));
    w.push_back(integ->u()(mid));
  }
  for (size_t i = 1; i + 1 < w.size(); ++i) {
    if (w[i] > w[i - 1] && w[i] >= w[i + 1]) {
      const double a = 0.5 * (w[i - 1] - 2 * w[i] + w[i + 1]), bb = 0.5 * (w[i + 1] - w[i - 1]);
      peaks.push_back(w[i] - bb * bb / (4 * a));
    }
  }
  // Least-squares slope of ln(peak_k) vs k.
  const int m = static_cast<int>(peaks.size());
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (int k = 0; k < m; ++k) {
    const double y = std::log(peaks[k]);
    sx += k;
    sy += y;
    sxx += k * k;
    sxy += k * y;
  }
  const double delta = -(m * sxy - sx * sy) / (m * sxx - sx * sx);
  return delta / std::sqrt(4 * kPi * kPi + delta * delta);
}

TEST(FemIntegratorAccuracy, RayleighDampingDecay) {
  // alpha and beta chosen so that each contributes xi = 0.01 at mode 1: xi_1 = 0.02.
  // Tolerance 1e-3 relative on xi at 200 steps per period: the deviation is the time
  // discretisation of the decay and falls as dt^2 (measured 2.6e-3, 6.6e-4, 1.6e-4 at 50,
  // 100, 200 steps per period; asserted: ratio > 3 per halving).
  BeamParams p;
  const double w1 = 2 * kPi * BeamModel(p).Frequencies(1)[0];
  p.rayleigh_alpha = 2 * 0.01 * w1;
  p.rayleigh_beta = 2 * 0.01 / w1;
  const BeamModel b(p);
  const double xi = p.rayleigh_alpha / (2 * w1) + p.rayleigh_beta * w1 / 2;
  for (const char* name : {"newmark-average", "modal"}) {
    double prev = 0;
    for (double spp : {50.0, 100.0, 200.0}) {
      auto integ = MakeIntegrator(name);
      const double meas = MeasuredDampingRatio(integ.get(), b, spp);
      const double rel = std::abs(meas / xi - 1);
      std::printf(
          "%-16s %3.0f steps/period: xi measured %.7f, alpha/(2w)+beta w/2 = %.7f, "
          "rel %.2e",
          name, spp, meas, xi, rel);
      if (prev > 0) std::printf(" (ratio %.2f)", prev / rel);
      std::printf("\n");
      if (prev > 0) {
        EXPECT_GT(prev / rel, 3.0) << name;
      }
      if (spp == 200.0) {
        EXPECT_LT(rel, 1e-3) << name;
      }
      prev = rel;
    }
  }
  // Modal damping ratios reported by the modal integrator: c_i = alpha + beta w_i^2.
  ModalSuperposition modal(5);
  const int n = b.num_free_dof();
  modal.Init(b.M(), b.C(), b.K(), 1e-5, VectorXd::Zero(n), VectorXd::Zero(n), VectorXd::Zero(n));
  const VectorXd w = modal.omegas();
  for (int i = 0; i < 5; ++i) {
    EXPECT_NEAR(modal.modal_damping()(i) / (p.rayleigh_alpha + p.rayleigh_beta * w(i) * w(i)), 1.0,
                1e-9);
  }
}

TEST(FemIntegratorAccuracy, ComplianceAndVelocityRelations) {
  // For every implicit scheme (with Rayleigh damping, so C enters): after Step(f1),
  // u = u_pred(f0) + G (f1 - f0) and v = v_pred + VelocityFactor (u - u_pred), exactly (the
  // step is affine in f1 and v affine in u1): round-off, asserted 1e-10 relative.
  BeamParams p;
  p.rayleigh_alpha = 10.0;
  p.rayleigh_beta = 3e-6;
  const BeamModel b(p);
  const int n = b.num_free_dof();
  const double dt = 1e-5;
  const VectorXd f_shape = b.ToFree(b.PointLoad(0.037, 1e-3) + b.UniformLoad(0.02));
  for (const char* name : kImplicit) {
    IntegratorOptions o;
    o.modes = 20;
    auto integ = MakeIntegrator(name, o);
    integ->Init(b.M(), b.C(), b.K(), dt, VectorXd::Zero(n), VectorXd::Zero(n), VectorXd::Zero(n));
    for (int s = 1; s <= 200; ++s) integ->Step(std::sin(s * 0.05) * f_shape);
    ASSERT_EQ(integ->Compliance().rows(), n) << name;
    const VectorXd f0 = 0.3 * f_shape;
    const VectorXd f1 = f0 + b.ToFree(b.PointLoad(0.061, 4e-4));
    VectorXd u_pred, v_pred, u_pred2, v_pred2;
    integ->Predict(f0, &u_pred, &v_pred);
    integ->Predict(f0, &u_pred2, &v_pred2);  // Predict does not mutate
    EXPECT_EQ((u_pred - u_pred2).norm(), 0.0) << name;
    integ->Step(f1);
    const VectorXd u_lin = u_pred + integ->Compliance() * (f1 - f0);
    const VectorXd v_lin = v_pred + integ->VelocityFactor() * (integ->u() - u_pred);
    const double eu = (u_lin - integ->u()).norm() / (integ->u() - u_pred).norm();
    const double ev = (v_lin - integ->v()).norm() / (integ->v() - v_pred).norm();
    std::printf("%-18s rel err of u relation %.2e, of v relation %.2e (VelocityFactor %.6e)\n",
                name, eu, ev, integ->VelocityFactor());
    EXPECT_LT(eu, 1e-10) << name;
    EXPECT_LT(ev, 1e-10) << name;
    // The compliance is symmetric positive definite (a flexibility).
    EXPECT_LT((integ->Compliance() - integ->Compliance().transpose()).norm(),
              1e-12 * integ->Compliance().norm())
        << name;
  }
}

TEST(FemIntegratorAccuracy, StaticEquilibriumWithDampingEveryScheme) {
  // a0 = M^-1 (f0 - C v0 - K u0) and a start at static equilibrium under a constant load stays
  // there (every scheme is consistent): round-off, 1e-10 relative.
  const MatrixXd M = (MatrixXd(2, 2) << 2, 0.5, 0.5, 1).finished();
  const MatrixXd K = (MatrixXd(2, 2) << 30, -10, -10, 20).finished();
  const MatrixXd C = 0.1 * M + 0.01 * K;
  const VectorXd f = (VectorXd(2) << 1, 2).finished();
  const VectorXd u0 = K.ldlt().solve(f);
  for (const auto& e : IntegratorRegistry()) {
    auto integ = e.make(IntegratorOptions{});
    integ->Init(M, C, K, 0.01, u0, VectorXd::Zero(2), f);
    EXPECT_LT(integ->a().norm(), 1e-14) << e.name;
    for (int s = 0; s < 100; ++s) integ->Step(f);
    EXPECT_LT((integ->u() - u0).norm(), 1e-10 * u0.norm()) << e.name;
    const VectorXd u1 = (VectorXd(2) << 0.1, -0.2).finished();
    const VectorXd v1 = (VectorXd(2) << 0.3, 0.4).finished();
    integ->Init(M, C, K, 0.01, u1, v1, f);
    EXPECT_LT((M * integ->a() - (f - C * v1 - K * u1)).norm(), 1e-12) << e.name;
    // Predict(f) equals Step(f).
    VectorXd up, vp;
    integ->Predict(f, &up, &vp);
    integ->Step(f);
    EXPECT_LT((up - integ->u()).norm(), 1e-15 * integ->u().norm() + 1e-300) << e.name;
    EXPECT_LT((vp - integ->v()).norm(), 1e-15 * integ->v().norm() + 1e-300) << e.name;
  }
}

}  // namespace
}  // namespace gleb::fem
