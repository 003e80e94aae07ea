// Verification of the Hermite beam model against closed forms (SPEC §3, §7).
#include "fem_node/beam.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>
#include <string>

namespace gleb::fem {
namespace {

// Clamped–clamped roots of cos(bL) cosh(bL) = 1 (SPEC §7, more digits).
constexpr double kBetaL[3] = {4.730040745, 7.853204624, 10.99560784};

double ClosedFormFrequency(const BeamModel& b, int n) {
  const double L = b.params().length;
  return kBetaL[n] * kBetaL[n] / (2 * std::numbers::pi * L * L) *
         std::sqrt(b.EI() / b.mass_per_length());
}

TEST(FemBeam, Table1PropertiesAndFrequencies) {
  BeamParams p;  // Table 1 defaults: L=0.1, t=depth=2.5e-4, rho=8575, E=103e9, 50 elements
  BeamModel b(p);
  // SPEC §7 quotes 4-digit values: compare to 4 significant digits (5e-5 relative).
  EXPECT_NEAR(b.EI() / 3.3529e-5, 1.0, 5e-5);
  EXPECT_NEAR(b.mass() / 5.359e-5, 1.0, 1e-4);
  EXPECT_EQ(b.num_free_dof(), 2 * 51 - 4);

  const auto f = b.Frequencies(3);
  ASSERT_EQ(f.size(), 3u);
  const double expected_rounded[3] = {89.06, 245.5, 481.3};
  for (int n = 0; n < 3; ++n) {
    const double fc = ClosedFormFrequency(b, n);
    const double rel = std::abs(f[n] - fc) / fc;
    std::printf("mode %d: FEM %.8f Hz, closed form %.8f Hz, rel err %.3e\n", n + 1, f[n], fc, rel);
    // Tolerance 0.01 %: the measured errors at 50 elements are 5.6e-8, 4.2e-7, 1.6e-6 and
    // converge at h^4 (see FrequencyConvergence), so 1e-4 is a loose bound.
    EXPECT_LT(rel, 1e-4);
    // SPEC §7's rounded values (3–4 digits).
    EXPECT_NEAR(f[n], expected_rounded[n], 0.0051 * (n == 0 ? 1 : 10));
  }
}

TEST(FemBeam, FrequencyConvergence) {
  // Justifies the 0.01 % tolerance above: the error of the first three modes falls ~16x per
  // halving of h (Hermite cubics: frequency error O(h^4)); at 50 elements it is <= 1.7e-6.
  // Stops at 40 elements. (Frequencies now solves the inverted problem M phi = mu K phi, whose
  // low modes carry ~eps relative round-off: the ratio stays 16 down to 80 elements; at 160 the
  // mode-1 error, 4e-10, meets the 10-digit precision of the beta L constants.)
  double prev[3] = {0, 0, 0};
  for (int ne : {10, 20, 40}) {
    BeamParams p;
    p.elements = ne;
    BeamModel b(p);
    const auto f = b.Frequencies(3);
    std::printf("elements %2d:", ne);
    for (int n = 0; n < 3; ++n) {
      const double fc = ClosedFormFrequency(b, n);
      const double rel = std::abs(f[n] - fc) / fc;
      std::printf("  mode %d rel err %.3e", n + 1, rel);
      if (prev[n] > 0) {
        std::printf(" (ratio %.1f)", prev[n] / rel);
        EXPECT_GT(prev[n] / rel, 14.0);  // 2^4 = 16 in the asymptotic range
        EXPECT_LT(prev[n] / rel, 18.0);
      }
      prev[n] = rel;
    }
    std::printf("\n");
  }
}

TEST(FemBeam, StaticMidspanDeflection) {
  BeamModel b(BeamParams{});
  const double L = b.params().length, EI = b.EI();
  const int mid = b.params().elements / 2;
  ASSERT_NEAR(b.node_x(mid), L / 2, 1e-15);
  // Hermite elements are nodally exact for these loads: the error is round-off (the measured
  // values are ~1e-12), so 1e-6 is a safe assertion.
  {
    const double q = 3.0;
    const double w = b.StaticSolve(b.UniformLoad(q))(2 * mid);
    const double exact = q * L * L * L * L / (384 * EI);
    const double rel = std::abs(w - exact) / exact;
    std::printf("uniform q: w_mid %.12e, exact %.12e, rel err %.3e\n", w, exact, rel);
    EXPECT_LT(rel, 1e-6);
  }
  {
    const double P = 1e-3;
    const double w = b.StaticSolve(b.PointLoad(L / 2, P))(2 * mid);
    const double exact = P * L * L * L / (192 * EI);
    const double rel = std::abs(w - exact) / exact;
    std::printf("point P:   w_mid %.12e, exact %.12e, rel err %.3e\n", w, exact, rel);
    EXPECT_LT(rel, 1e-6);
  }
}

TEST(FemBeam, PointLoadAtNodeContinuityAndBalance) {
  BeamModel b(BeamParams{});
  const double P = 2.5;
  for (int i : {1, 17, 25, 49}) {
    const double x = b.node_x(i);
    const Eigen::VectorXd f = b.PointLoad(x, P);
    // At a node the load is exactly P on w_i; either adjacent element gives this.
    EXPECT_NEAR(f(2 * i), P, 1e-12 * P);
    for (double dx : {-1e-12, 1e-12}) {
      const Eigen::VectorXd g = b.PointLoad(x + dx, P);
      // Shape functions are smooth with O(1) slopes in s (dN ~ 1/l = 500 /m for w, 1 for
      // theta), so a 1e-12 m shift changes the load by <~1e-9 relative.
      EXPECT_LT((g - f).norm() / f.norm(), 1e-9) << "node " << i << " dx " << dx;
    }
  }
  // Force balance and moment about x = 0 at arbitrary positions (Hermite cubics interpolate
  // constants and linear functions exactly): sum F = P, sum (x_i F_i + M_i) = x P.
  for (double x : {0.0, 0.0123456, 0.05, 0.0777, 0.1}) {
    const Eigen::VectorXd f = b.PointLoad(x, P);
    double F = 0, Mo = 0;
    for (int i = 0; i < b.num_nodes(); ++i) {
      F += f(2 * i);
      Mo += b.node_x(i) * f(2 * i) + f(2 * i + 1);
    }
    EXPECT_NEAR(F, P, 1e-12 * P) << "x " << x;
    EXPECT_NEAR(Mo, x * P, 1e-12 * P * b.params().length) << "x " << x;
  }
  EXPECT_THROW(b.PointLoad(-1e-6, P), std::invalid_argument);
  EXPECT_THROW(b.PointLoad(0.1 + 1e-6, P), std::invalid_argument);
}

TEST(FemBeam, UniformLoadBalance) {
  BeamModel b(BeamParams{});
  const double q = 4.0;
  const Eigen::VectorXd f = b.UniformLoad(q);
  double F = 0, Mo = 0;
  for (int i = 0; i < b.num_nodes(); ++i) {
    F += f(2 * i);
    Mo += b.node_x(i) * f(2 * i) + f(2 * i + 1);
  }
  const double L = b.params().length;
  EXPECT_NEAR(F, q * L, 1e-12 * q * L);
  EXPECT_NEAR(Mo, q * L * L / 2, 1e-12 * q * L * L);
}

TEST(FemBeam, FreeDofsAndMaps) {
  BeamParams p;
  p.elements = 4;
  BeamModel b(p);
  const std::vector<int> expected = {2, 3, 4, 5, 6, 7};
  EXPECT_EQ(b.free_dofs(), expected);
  Eigen::VectorXd full = Eigen::VectorXd::LinSpaced(b.num_full_dof(), 1, b.num_full_dof());
  Eigen::VectorXd back = b.ToFull(b.ToFree(full));
  for (int i = 0; i < b.num_full_dof(); ++i) {
    const bool fixed = i < 2 || i >= b.num_full_dof() - 2;
    EXPECT_EQ(back(i), fixed ? 0.0 : full(i));
  }
  EXPECT_EQ(b.M().rows(), 6);
  EXPECT_EQ(b.K().rows(), 6);
  // Assembled matrices are symmetric (exactly for M, to round-off for K).
  EXPECT_LT((b.M() - b.M().transpose()).norm(), 1e-20);
  EXPECT_LT((b.K() - b.K().transpose()).norm(), 1e-12 * b.K().norm());
}

TEST(FemBeam, RejectsUnknownBoundaryAndTheory) {
  {
    BeamParams p;
    p.boundary = "free-free";
    try {
      BeamModel b(p);
      FAIL() << "expected std::invalid_argument";
    } catch (const std::invalid_argument& e) {
      for (const char* a : {"clamped-clamped", "pinned-pinned", "cantilever", "springs"}) {
        EXPECT_NE(std::string(e.what()).find(a), std::string::npos) << e.what();
      }
    }
  }
  {
    BeamParams p;
    p.theory = "reddy";
    try {
      BeamModel b(p);
      FAIL() << "expected std::invalid_argument";
    } catch (const std::invalid_argument& e) {
      for (const char* a : {"euler-bernoulli", "timoshenko"}) {
        EXPECT_NE(std::string(e.what()).find(a), std::string::npos) << e.what();
      }
    }
  }
  {
    BeamParams p;  // springs only with boundary "springs"
    p.k_rot_left = 1.0;
    EXPECT_THROW(BeamModel b(p), std::invalid_argument);
    p.boundary = "springs";
    p.k_rot_left = -1.0;
    EXPECT_THROW(BeamModel b(p), std::invalid_argument);
  }
  {
    BeamParams p;
    p.rayleigh_beta = -1e-6;
    EXPECT_THROW(BeamModel b(p), std::invalid_argument);
  }
}

TEST(FemBeam, LoadValue) {
  Load ld;
  EXPECT_EQ(ld.Value(1.0), 0.0);  // empty envelope, no offset
  ld.offset = 0.5;
  EXPECT_EQ(ld.Value(1.0), 0.5);
  ld.envelope = {{1.0, 0.0}, {2.0, 10.0}, {4.0, -2.0}};
  // Exact arithmetic on these values: tolerance 1e-12 (round-off).
  EXPECT_NEAR(ld.Value(0.0), 0.5, 1e-12);  // constant before the first point
  EXPECT_NEAR(ld.Value(1.0), 0.5, 1e-12);
  EXPECT_NEAR(ld.Value(1.5), 5.5, 1e-12);  // linear between points
  EXPECT_NEAR(ld.Value(2.0), 10.5, 1e-12);
  EXPECT_NEAR(ld.Value(3.0), 4.5, 1e-12);
  EXPECT_NEAR(ld.Value(4.0), -1.5, 1e-12);
  EXPECT_NEAR(ld.Value(100.0), -1.5, 1e-12);  // constant after the last point
  // Sine term: value = offset + envelope * sin(2 pi f t + phase).
  ld.frequency = 3.0;
  ld.phase = 0.25;
  for (double t : {0.0, 1.25, 1.7, 2.0, 3.3, 5.0}) {
    const double env = t <= 1 ? 0 : t <= 2 ? 10 * (t - 1) : t <= 4 ? 10 - 6 * (t - 2) : -2;
    EXPECT_NEAR(ld.Value(t), 0.5 + env * std::sin(2 * std::numbers::pi * 3.0 * t + 0.25), 1e-12)
        << "t " << t;
  }
  // Single-point envelope: constant everywhere.
  Load c;
  c.envelope = {{2.0, 3.0}};
  EXPECT_EQ(c.Value(0.0), 3.0);
  EXPECT_EQ(c.Value(5.0), 3.0);
}

TEST(FemBeam, LoadVectorSums) {
  BeamModel b(BeamParams{});
  Load a;
  a.kind = Load::Kind::kPoint;
  a.x = 0.03;
  a.offset = 1.0;
  Load u;
  u.kind = Load::Kind::kUniform;
  u.offset = 2.0;
  const Eigen::VectorXd f = b.LoadVector({a, u}, 0.0);
  EXPECT_LT((f - b.PointLoad(0.03, 1.0) - b.UniformLoad(2.0)).norm(), 1e-14);
}

}  // namespace
}  // namespace gleb::fem
