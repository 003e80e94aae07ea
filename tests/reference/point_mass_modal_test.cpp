#include "tests/reference/point_mass_modal.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

namespace gleb::reference {
namespace {

constexpr double kPi = std::numbers::pi;

struct Derived {
  double area, ei, rho_a, beam_mass;
};

Derived Derive(const PointMassBeamParams& p) {
  const double a = p.thickness * p.depth;
  const double ei = p.youngs_modulus * p.depth * std::pow(p.thickness, 3) / 12.0;
  return {a, ei, p.density * a, p.density * a * p.length};
}

PointMassBeamParams BareBeam() {
  PointMassBeamParams p;
  p.point_mass = 0.0;
  p.gravity = 0.0;
  p.beam_gravity = false;
  return p;
}

// Validation disk (SPEC sec. 5): R = 20 mm, h = 0.25 mm, rho = 1600.
double DiskMass() { return 1600.0 * kPi * 0.02 * 0.02 * 2.5e-4; }

TEST(ReferencePointMass, RootsAndModalMasses) {
  // Roots of cos cosh = 1 against the tabulated values of SPEC sec. 7 (given to 4 decimals).
  const double tab[] = {4.7300, 7.8532, 10.9956, 14.1372, 17.2788};
  for (int n = 1; n <= 5; ++n) {
    const double x = ClampedClampedRoot(n);
    EXPECT_NEAR(x, tab[n - 1], 1e-4) << "n = " << n;
    EXPECT_NEAR(std::cos(x) * std::cosh(x), 1.0, 1e-9 * std::cosh(x));
  }
  EXPECT_NEAR(ClampedClampedRoot(1), 4.730040745, 1e-9);
  // With this normalisation int_0^L phi_n^2 dx = L exactly; the stable evaluation and the
  // quadrature reproduce this to ~1e-12 even for the 20th symmetric mode (b L ~ 124).
  PointMassBeamParams p = BareBeam();
  p.modes = 20;
  const ModalData d = BuildModalData(p);
  const double rho_a_l = Derive(p).beam_mass;
  double worst = 0.0;
  for (int j = 0; j < p.modes; ++j) {
    worst = std::max(worst, std::abs(d.modal_mass[j] / rho_a_l - 1.0));
    EXPECT_NEAR(ClampedClampedMode(d.beta_l[j], p.length, 0.0), 0.0, 1e-12);
    EXPECT_NEAR(ClampedClampedMode(d.beta_l[j], p.length, p.length), 0.0, 1e-9);
  }
  std::printf("max |m_n/(rho A L) - 1| over 20 symmetric modes = %.3e\n", worst);
  EXPECT_LT(worst, 1e-10);
}

TEST(ReferencePointMass, BareBeamFundamentalFrequency) {
  const PointMassBeamParams p = BareBeam();
  const Derived g = Derive(p);
  const double bl = 4.730040745;
  const double exact = bl * bl / (2 * kPi * p.length * p.length) * std::sqrt(g.ei / g.rho_a);
  const double f = FundamentalFrequency(p);
  std::printf("bare beam f1 = %.6f Hz, closed form %.6f Hz (SPEC 89.06)\n", f, exact);
  // Without a point mass the modes are uncoupled: only the root precision (1e-10) and the
  // modal-mass quadrature (1e-12) enter, so 0.01 % is a loose bound.
  EXPECT_NEAR(f, exact, 1e-4 * exact);
  EXPECT_NEAR(f, 89.06, 0.01);
}

TEST(ReferencePointMass, StaticPointLoadAndUniformLoad) {
  PointMassBeamParams p = BareBeam();
  const Derived g = Derive(p);
  const double P0 = 1e-3;
  const double exact = P0 * std::pow(p.length, 3) / (192 * g.ei);
  double err8 = 0.0;
  for (int m : {2, 4, 8, 16, 32}) {
    p.modes = m;
    const double y = StaticMidspan(p, P0);
    const double err = std::abs(y / exact - 1.0);
    if (m == 8) err8 = err;
    std::printf("point load, %2d symmetric modes: y = %.9e, rel. error %.3e\n", m, y, err);
  }
  // Truncation error of sum phi_n(L/2)^2 / k_n decays like (b L)^-3 ~ n^-3 (terms ~ n^-4);
  // measured 1.45e-4 with 8 modes, 1.9e-5 with 16, 2.4e-6 with 32.
  EXPECT_LT(err8, 1e-3);

  // Uniform load (beam gravity only): q L^4 / (384 EI), terms ~ n^-5, converges faster.
  p = BareBeam();
  p.gravity = 9.81;
  p.beam_gravity = true;
  const double exact_q = -g.rho_a * p.gravity * std::pow(p.length, 4) / (384 * g.ei);
  const double yq = StaticMidspan(p, 0.0);
  std::printf("uniform load, 8 modes: y = %.9e, exact %.9e, rel. error %.3e\n", yq, exact_q,
              std::abs(yq / exact_q - 1));
  EXPECT_NEAR(yq, exact_q, 1e-5 * std::abs(exact_q));
}

TEST(ReferencePointMass, ValidationDiskFrequency) {
  PointMassBeamParams p;
  p.point_mass = DiskMass();
  const Derived g = Derive(p);
  EXPECT_NEAR(p.point_mass, 5.0265e-4, 1e-8);
  const double k_mid = 192 * g.ei / std::pow(p.length, 3);
  const double rayleigh = std::sqrt(k_mid / (p.point_mass + 13.0 / 35.0 * g.beam_mass)) / (2 * kPi);
  const double f8 = FundamentalFrequency(p);
  p.modes = 32;
  const double f32 = FundamentalFrequency(p);
  std::printf(
      "disk + beam: f1 = %.6f Hz (8 modes), %.6f Hz (32 modes), Rayleigh %.6f Hz, "
      "diff %.3e\n",
      f8, f32, rayleigh, f8 / rayleigh - 1);
  // Rayleigh with the static shape is an upper bound; for Mp / m_beam = 9.4 it is within
  // a few 1e-5 of the exact value (measured +2.2e-5 vs 32 modes). Modal truncation
  // (8 vs 32 modes) is 6.6e-5.
  EXPECT_NEAR(f8, rayleigh, 5e-3 * rayleigh);
  EXPECT_LE(f32, rayleigh);
  EXPECT_NEAR(f8, f32, 2e-4 * f32);
}

// Paper's balanced validation case: F = (Mp + m_beam) g + A(t) sin(2 pi 5 t).
double BalancedForce(double t, double weight) {
  const double amp = 24.65e-3 * std::min(t / 0.5, 1.0);
  return weight + amp * std::sin(2 * kPi * 5 * t);
}

TEST(ReferencePointMass, BalancedCaseConvergence) {
  PointMassBeamParams p;
  p.point_mass = DiskMass();
  const Derived g = Derive(p);
  const double weight = (p.point_mass + g.beam_mass) * p.gravity;
  auto force = [&](double t) { return BalancedForce(t, weight); };
  std::vector<double> ts;
  for (int i = 0; i <= 4000; ++i) ts.push_back(i * 2.5e-4);

  auto run = [&](int modes, double dt) {
    PointMassBeamParams q = p;
    q.modes = modes;
    return SimulateMidspan(q, force, 1.0, dt, ts);
  };
  auto max_diff = [](const std::vector<double>& a, const std::vector<double>& b) {
    double m = 0.0;
    for (std::size_t i = 0; i < a.size(); ++i) m = std::max(m, std::abs(a[i] - b[i]));
    return m;
  };
  const std::vector<double> ref = run(8, 1e-4);
  const auto [lo, hi] = std::minmax_element(ref.begin(), ref.end());
  const double p2p = *hi - *lo;
  const double d_dt = max_diff(ref, run(8, 5e-5)) / p2p;
  const std::vector<double> y6 = run(6, 1e-4), y10 = run(10, 1e-4), y32 = run(32, 1e-4);
  const double d_6_10 = max_diff(y6, y10) / p2p;
  const double d_8_32 = max_diff(ref, y32) / p2p;
  const double d_10_32 = max_diff(y10, y32) / p2p;
  const double d_16_32 = max_diff(run(16, 1e-4), y32) / p2p;
  std::printf("balanced case: peak-to-peak %.6e m (min %.6e, max %.6e)\n", p2p, *lo, *hi);
  std::printf("  max |y(dt=1e-4) - y(dt=5e-5)| / p2p = %.3e (8 modes)\n", d_dt);
  std::printf("  max |y(6) - y(10 modes)| / p2p = %.3e\n", d_6_10);
  std::printf("  max |y(8) - y(32 modes)| / p2p = %.3e\n", d_8_32);
  std::printf("  max |y(10) - y(32 modes)| / p2p = %.3e\n", d_10_32);
  std::printf("  max |y(16) - y(32 modes)| / p2p = %.3e\n", d_16_32);
  // The oscillators are integrated exactly for piecewise-linear force, so dt only enters
  // through the O(dt^2) interpolation of the 5 Hz force: measured 3.8e-7.
  EXPECT_LT(d_dt, 1e-5);
  // Mode truncation enters through the quasi-static response of the omitted modes, which
  // decays like n^-3 (as the static point-load series above). The plain modal series (no
  // static correction) gives 1.8e-4 for 6 vs 10 modes, so 1e-4 is NOT met for that pair;
  // 8 modes (the default) vs 32 modes: 1.0e-4; 10 vs 32: 5.2e-5; 16 vs 32: 1.2e-5.
  EXPECT_LT(d_6_10, 3e-4);
  EXPECT_LT(d_8_32, 1.5e-4);
  EXPECT_LT(d_16_32, 3e-5);
}

TEST(ReferencePointMass, StaticInitialStateStaysAtRest) {
  PointMassBeamParams p;
  p.point_mass = DiskMass();
  const double P0 = 3e-3;
  const double y0 = StaticMidspan(p, P0);
  const std::vector<double> ts = {0.0, 0.013, 0.25, 0.5};
  const auto y = SimulateMidspan(
      p, [&](double) { return P0; }, 0.5, 1e-3, ts, P0);
  for (double v : y) EXPECT_NEAR(v, y0, 1e-10 * std::abs(y0));  // round-off only
  // From a straight beam under constant load the point mass oscillates about the static
  // state between ~0 and ~2 y0 (undamped step response).
  const auto y1 = SimulateMidspan(p, [&](double) { return P0; }, 0.5, 1e-3,
                                  {1.0 / (2 * FundamentalFrequency(p))});
  EXPECT_NEAR(y1[0], 2 * y0, 0.05 * std::abs(y0));
}

}  // namespace
}  // namespace gleb::reference
