// Boundary conditions of the beam model against closed-form Euler–Bernoulli frequencies
// (SPEC §3, §7; issue 4).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "fem_node/beam.hpp"

namespace gleb::fem {
namespace {

constexpr double kPi = std::numbers::pi;
// Roots beta_n L of the characteristic equations (Blevins, Formulas for Natural Frequency and
// Mode Shape, Table 8-1): clamped-clamped cos cosh = 1; cantilever cos cosh = -1.
constexpr double kClamped[3] = {4.730040745, 7.853204624, 10.99560784};
constexpr double kPinned[3] = {kPi, 2 * kPi, 3 * kPi};
constexpr double kCantilever[3] = {1.875104069, 4.694091133, 7.854757438};

// f_n = (beta_n L)^2 / (2 pi L^2) sqrt(EI / (rho A)) (SPEC §7).
double Closed(const BeamModel& b, double betaL) {
  const double L = b.params().length;
  return betaL * betaL / (2 * kPi * L * L) * std::sqrt(b.EI() / b.mass_per_length());
}

double MaxRelError(const BeamModel& b, const double (&betaL)[3], const char* label) {
  const auto f = b.Frequencies(3);
  double worst = 0;
  std::printf("%-34s", label);
  for (int n = 0; n < 3; ++n) {
    const double fc = Closed(b, betaL[n]);
    const double rel = std::abs(f[n] - fc) / fc;
    std::printf("  f%d %.6f Hz (rel %.2e)", n + 1, f[n], rel);
    worst = std::max(worst, rel);
  }
  std::printf("\n");
  return worst;
}

BeamParams WithBoundary(const std::string& bc, int elements = 50) {
  BeamParams p;  // Table 1 beam
  p.boundary = bc;
  p.elements = elements;
  return p;
}

TEST(FemBoundary, FreeDofLayout) {
  const int nfull = 2 * 51;
  EXPECT_EQ(BeamModel(WithBoundary("clamped-clamped")).num_free_dof(), nfull - 4);
  const BeamModel pp(WithBoundary("pinned-pinned"));
  ASSERT_EQ(pp.num_free_dof(), nfull - 2);
  EXPECT_EQ(pp.free_dofs().front(), 1);         // theta_0 free
  EXPECT_EQ(pp.free_dofs().back(), nfull - 1);  // theta_N free
  const BeamModel cl(WithBoundary("cantilever"));
  ASSERT_EQ(cl.num_free_dof(), nfull - 2);
  EXPECT_EQ(cl.free_dofs().front(), 2);
  EXPECT_EQ(cl.free_dofs().back(), nfull - 1);
  EXPECT_EQ(BeamModel(WithBoundary("springs")).num_free_dof(), nfull);
}

// Tolerance 0.01 % (issue 4). Measured worst errors at 50 elements are <= ~2e-6 (table
// printed) and fall ~16x per halving of h (FrequencyConvergenceAllBoundaries), so 1e-4 has a
// 50x margin while a wrong boundary (e.g. pinned for clamped: 56 % off) fails it.
TEST(FemBoundary, FrequenciesAgainstClosedForms) {
  EXPECT_LT(MaxRelError(BeamModel(WithBoundary("clamped-clamped")), kClamped, "clamped-clamped"),
            1e-4);
  EXPECT_LT(MaxRelError(BeamModel(WithBoundary("pinned-pinned")), kPinned, "pinned-pinned"), 1e-4);
  EXPECT_LT(MaxRelError(BeamModel(WithBoundary("cantilever")), kCantilever, "cantilever"), 1e-4);
}

TEST(FemBoundary, FrequencyConvergenceAllBoundaries) {
  // Justifies the tolerance above: O(h^4) convergence of the frequency error (Hermite cubics),
  // ratio 16 per halving; asserted in [14, 18] for the worst of the first three modes.
  struct Case {
    const char* bc;
    const double* betaL;
  };
  for (const Case& c : {Case{"clamped-clamped", kClamped}, Case{"pinned-pinned", kPinned},
                        Case{"cantilever", kCantilever}}) {
    double prev = 0;
    for (int ne : {5, 10, 20}) {
      const BeamModel b(WithBoundary(c.bc, ne));
      const auto f = b.Frequencies(3);
      double worst = 0;
      for (int n = 0; n < 3; ++n) {
        const double fc = Closed(b, c.betaL[n]);
        worst = std::max(worst, std::abs(f[n] - fc) / fc);
      }
      std::printf("%-16s elements %2d worst rel err %.3e", c.bc, ne, worst);
      if (prev > 0) {
        std::printf(" (ratio %.2f)", prev / worst);
        EXPECT_GT(prev / worst, 14.0) << c.bc << " " << ne;
        EXPECT_LT(prev / worst, 18.0) << c.bc << " " << ne;
      }
      std::printf("\n");
      prev = worst;
    }
  }
}

// Springs: k_trans = s * 12 EI / l^3 and k_rot = s * 4 EI / l (s times the element's own end
// stiffnesses). The shift from the FEM clamped values falls like 1/s (printed table: ratio
// 10.0 per decade, asserted > 5), 2e-8 at s = 1e6. Asserted there: within 1e-5 of the FEM
// clamped-clamped model and within 0.01 % of the closed form (issue 4).
TEST(FemBoundary, StiffSpringsApproachClamped) {
  const BeamModel ref(WithBoundary("clamped-clamped"));
  const auto fref = ref.Frequencies(3);
  const double l = ref.element_length(), EI = ref.EI();
  double prev = 0;
  for (double s : {1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6}) {
    BeamParams p = WithBoundary("springs");
    p.k_trans_left = p.k_trans_right = s * 12 * EI / (l * l * l);
    p.k_rot_left = p.k_rot_right = s * 4 * EI / l;
    const BeamModel b(p);
    const auto f = b.Frequencies(3);
    double shift = 0;
    for (int n = 0; n < 3; ++n) shift = std::max(shift, std::abs(f[n] - fref[n]) / fref[n]);
    std::printf("spring scale %.0e: max rel shift from FEM clamped %.3e", s, shift);
    if (prev > 0) std::printf(" (ratio %.2f)", prev / shift);
    std::printf("\n");
    if (prev > 0 && s <= 1e4) {
      EXPECT_GT(prev / shift, 5.0) << s;
    }
    prev = shift;
    if (s == 1e6) {
      EXPECT_LT(shift, 1e-5);
      EXPECT_LT(MaxRelError(b, kClamped, "springs (stiff) vs clamped"), 1e-4);
    }
  }
}

TEST(FemBoundary, TranslationalSpringsOnlyApproachPinned) {
  const BeamModel ref(WithBoundary("pinned-pinned"));
  const auto fref = ref.Frequencies(3);
  const double l = ref.element_length(), EI = ref.EI();
  BeamParams p = WithBoundary("springs");
  p.k_trans_left = p.k_trans_right = 1e6 * 12 * EI / (l * l * l);
  const BeamModel b(p);
  const auto f = b.Frequencies(3);
  double shift = 0;
  for (int n = 0; n < 3; ++n) shift = std::max(shift, std::abs(f[n] - fref[n]) / fref[n]);
  std::printf("stiff translational springs: max rel shift from FEM pinned %.3e\n", shift);
  // Same argument as StiffSpringsApproachClamped: the shift ~ 1/s.
  EXPECT_LT(shift, 1e-5);
  EXPECT_LT(MaxRelError(b, kPinned, "springs (k_rot = 0) vs pinned"), 1e-4);
}

TEST(FemBoundary, StaticLoadsEveryBoundary) {
  // Nodally exact static deflections (Hermite elements): round-off only (measured <= 3e-10,
  // K's condition number is ~1e10), asserted 1e-8. Point load P at the tip of a cantilever: P L^3 /
  // (3 EI); uniform q on a pinned beam at midspan: 5 q L^4 / (384 EI).
  {
    const BeamModel b(WithBoundary("cantilever"));
    const double L = b.params().length, P = 1e-3;
    const double w = b.StaticSolve(b.PointLoad(L, P))(2 * 50);
    const double exact = P * L * L * L / (3 * b.EI());
    std::printf("cantilever tip: %.12e vs %.12e\n", w, exact);
    EXPECT_NEAR(w / exact, 1.0, 1e-8);
  }
  {
    const BeamModel b(WithBoundary("pinned-pinned"));
    const double L = b.params().length, q = 2.0;
    const double w = b.StaticSolve(b.UniformLoad(q))(2 * 25);
    const double exact = 5 * q * L * L * L * L / (384 * b.EI());
    std::printf("pinned midspan: %.12e vs %.12e\n", w, exact);
    EXPECT_NEAR(w / exact, 1.0, 1e-8);
  }
  {
    // Translational springs k only, uniform q: the pinned deflection plus the rigid sinking
    // (q L / 2) / k of the ends.
    BeamParams p = WithBoundary("springs");
    const double k = 50.0, q = 2.0;
    p.k_trans_left = p.k_trans_right = k;
    const BeamModel b(p);
    const double L = b.params().length;
    const double w = b.StaticSolve(b.UniformLoad(q))(2 * 25);
    const double exact = 5 * q * L * L * L * L / (384 * b.EI()) + q * L / 2 / k;
    std::printf("springs midspan: %.12e vs %.12e\n", w, exact);
    EXPECT_NEAR(w / exact, 1.0, 1e-8);
  }
  {
    // Springs with no stiffness: rigid-body modes, StaticSolve refuses; Frequencies still work
    // (two zero frequencies, then the free-free beam's beta L = 4.730040745).
    const BeamModel b(WithBoundary("springs"));
    EXPECT_THROW(b.StaticSolve(b.UniformLoad(1.0)), std::runtime_error);
    const auto f = b.Frequencies(3);
    const double f1 = Closed(b, kClamped[0]);
    std::printf("free-free: %.3e %.3e %.6f (closed %.6f)\n", f[0], f[1], f[2], f1);
    EXPECT_LT(f[1], 1e-3 * f1);  // rigid modes: round-off
    EXPECT_NEAR(f[2] / f1, 1.0, 1e-4);
  }
}

TEST(FemBoundary, RayleighDampingMatrix) {
  BeamParams p;
  p.rayleigh_alpha = 3.0;
  p.rayleigh_beta = 2e-6;
  const BeamModel b(p);
  EXPECT_LT((b.C() - 3.0 * b.M() - 2e-6 * b.K()).norm(), 1e-14 * b.C().norm());
  EXPECT_EQ(BeamModel(BeamParams{}).C().norm(), 0.0);
}

}  // namespace
}  // namespace gleb::fem
