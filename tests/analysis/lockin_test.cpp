// Lock-in amplitude and phase and the steady-state detector (analysis/lockin.hpp) against
// closed forms: a driven damped oscillator started from rest (its transient and steady parts
// exactly), and the bare clamped beam's forced response from the FEM alone (time-stepped with
// the average-acceleration rule, against the complex solve of its frequency response). Stated
// tolerance 1e-3 (issue 16) on the amplitude (relative) and the phase (rad); measured errors
// are far below (printed), the steady tolerance of 1e-4 bounds the transient left.
#include "analysis/lockin.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <complex>

#include "fem_node/beam.hpp"
#include "fem_node/integrator.hpp"

namespace gleb::analysis {
namespace {

/// m x'' + c x' + k x = F cos(w t), x(0) = x'(0) = 0, m = 1: exact samples.
struct Oscillator {
  double w0, zeta, w, F = 1.0;
  double X() const { return F / std::hypot(w0 * w0 - w * w, 2 * zeta * w0 * w); }
  double delta() const { return std::atan2(2 * zeta * w0 * w, w0 * w0 - w * w); }
  std::vector<double> Samples(double dt, int n) const {
    const double wd = w0 * std::sqrt(1 - zeta * zeta), s = zeta * w0, d = delta();
    const double c1 = -X() * std::cos(d), c2 = (s * c1 - X() * w * std::sin(d)) / wd;
    std::vector<double> y(n);
    for (int k = 0; k < n; ++k) {
      const double t = k * dt;
      y[k] = X() * std::cos(w * t - d) +
             std::exp(-s * t) * (c1 * std::cos(wd * t) + c2 * std::sin(wd * t));
    }
    return y;
  }
};

double PhaseError(double a, double b) { return std::fabs(std::remainder(a - b, 2 * M_PI)); }

TEST(LockIn, IsExactForASinusoidOnAnyWindow) {
  // 7.3 Hz at dt = 1 ms: 136.99 samples per period; a window of 2.6 periods.
  const double f = 7.3, dt = 1e-3, A = 0.37, phi = 2.1, c = -0.05;
  std::vector<double> y;
  for (int k = 0; k < 2000; ++k) y.push_back(c + A * std::cos(2 * M_PI * f * k * dt - phi));
  const LockInResult r = LockIn(y, dt, 0.0, f, 0.311, 0.311 + 2.6 / f);
  EXPECT_NEAR(r.amplitude, A, 1e-12);
  EXPECT_LT(PhaseError(r.phase, phi), 1e-12);
  EXPECT_NEAR(r.offset, c, 1e-12);
  EXPECT_THROW(LockIn(y, dt, 0.0, f, 0.5, 0.503), std::invalid_argument);  // 4 samples
}

TEST(LockIn, DrivenDampedOscillatorFromRestMatchesItsSteadyStateClosedForm) {
  const double f0 = 10.0, dt = 1e-3;
  for (double ratio : {0.5, 0.95, 1.0, 1.5}) {
    const Oscillator o{2 * M_PI * f0, 0.02, 2 * M_PI * f0 * ratio};
    const std::vector<double> y = o.Samples(dt, 30000);
    const SteadyStateResult s = DetectSteadyState(y, dt, 0.0, o.w / (2 * M_PI), 1e-4, 3);
    ASSERT_TRUE(s.steady) << ratio;
    const double ea = std::fabs(s.lockin.amplitude / o.X() - 1),
                 ep = PhaseError(s.lockin.phase, o.delta());
    std::printf(
        "w/w0 = %.2f: steady from period %d (t = %.2f s), amplitude error %.1e, phase %.1e rad\n",
        ratio, s.first_period, s.lockin.t_from, ea, ep);
    EXPECT_LT(ea, 1e-3) << ratio;
    EXPECT_LT(ep, 1e-3) << ratio;
  }
}

// The convergence behind the 1e-3: the error left is the transient at detection, which the
// detector's tolerance bounds; tightening it tenfold cuts the error (here near resonance, the
// slowest case) by about tenfold.
TEST(LockIn, TheErrorFallsWithTheDetectorsTolerance) {
  const Oscillator o{2 * M_PI * 10.0, 0.02, 2 * M_PI * 9.5};
  const std::vector<double> y = o.Samples(1e-3, 60000);
  double prev = 1;
  for (double tol : {1e-3, 1e-4, 1e-5}) {
    const SteadyStateResult s = DetectSteadyState(y, 1e-3, 0.0, 9.5, tol, 3);
    ASSERT_TRUE(s.steady) << tol;
    const double e =
        std::fabs(s.lockin.amplitude / o.X() - 1) + PhaseError(s.lockin.phase, o.delta());
    std::printf("tolerance %.0e: steady at t = %.2f s, error %.1e\n", tol, s.lockin.t_from, e);
    EXPECT_LT(e, 5 * tol) << tol;
    EXPECT_LT(e, prev) << tol;
    prev = e;
  }
}

TEST(LockIn, AnUndampedBeatIsNeverSteady) {
  const Oscillator o{2 * M_PI * 10.0, 0.0, 2 * M_PI * 9.0};
  const SteadyStateResult s = DetectSteadyState(o.Samples(1e-3, 5000), 1e-3, 0.0, 9.0, 1e-3, 3);
  EXPECT_FALSE(s.steady);
  EXPECT_EQ(s.period_amplitudes.size(), 44u);  // the whole periods of 5 s at 9 Hz
}

TEST(LockIn, TheBareBeamsForcedResponseMatchesTheFrequencyResponseOfItsFem) {
  fem::BeamParams p;  // the Table-1 beam, clamped-clamped
  p.elements = 20;
  const fem::BeamModel probe(p);
  const double w1 = 2 * M_PI * probe.Frequencies(1)[0];
  p.rayleigh_alpha = 2 * 0.05 * w1;  // 5 % of critical damping in the first mode
  const fem::BeamModel b(p);
  const double w = 0.8 * w1, T = 2 * M_PI / w, dt = T / 400, P = 1e-3;
  const Eigen::VectorXd F = b.ToFree(b.PointLoad(0.5 * p.length, P));
  // Independent: the complex solve (K - w^2 M + i w C) X = F.
  const Eigen::MatrixXcd D = b.K().cast<std::complex<double>>() -
                             w * w * b.M().cast<std::complex<double>>() +
                             std::complex<double>(0, w) * b.C().cast<std::complex<double>>();
  const Eigen::VectorXcd X = D.partialPivLu().solve(F.cast<std::complex<double>>());
  const int mid = 2 * (p.elements / 2);  // w of the midspan node in the full DOFs
  int mid_free = -1;
  for (size_t i = 0; i < b.free_dofs().size(); ++i)
    if (b.free_dofs()[i] == mid) mid_free = static_cast<int>(i);
  ASSERT_GE(mid_free, 0);
  const std::complex<double> xm = X[mid_free];
  // Time-stepped from rest: the average-acceleration rule, load P cos(w t).
  fem::NewmarkAverage integ;
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(F.size());
  integ.Init(b.M(), b.C(), b.K(), dt, zero, zero, F);
  std::vector<double> y = {0.0};
  for (int k = 1; k <= 400 * 120; ++k) {
    integ.Step(F * std::cos(w * k * dt));
    y.push_back(integ.u()[mid_free]);
  }
  const SteadyStateResult s = DetectSteadyState(y, dt, 0.0, w / (2 * M_PI), 1e-4, 3);
  ASSERT_TRUE(s.steady);
  const double ea = std::fabs(s.lockin.amplitude / std::abs(xm) - 1);
  const double ep = PhaseError(s.lockin.phase, -std::arg(xm));
  std::printf(
      "bare beam at 0.8 f1 = %.2f Hz: steady from period %d, amplitude %.4e m "
      "(error %.1e), phase %.4f rad (error %.1e)\n",
      w / (2 * M_PI), s.first_period, s.lockin.amplitude, ea, s.lockin.phase, ep);
  EXPECT_LT(ea, 1e-3);
  EXPECT_LT(ep, 1e-3);
}

}  // namespace
}  // namespace gleb::analysis
