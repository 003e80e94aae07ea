// Timoshenko beam elements (interdependent interpolation, Friedman & Kosmatka 1993) against
// quadrature of their shape functions and closed-form Timoshenko solutions (issue 4).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <vector>

#include "fem_node/beam.hpp"

namespace gleb::fem {
namespace {

constexpr double kPi = std::numbers::pi;

// Rotation (psi) shape functions of the element, Friedman & Kosmatka (1993) eq. 12, written
// out independently of the library, and their derivatives d/ds.
void PsiShape(double s, double l, double phi, double P[4], double dP[4]) {
  const double xi = s / l, c = 1.0 / (1.0 + phi);
  P[0] = 6 * c * (xi * xi - xi) / l;
  P[1] = c * (3 * xi * xi - (4 + phi) * xi + 1 + phi);
  P[2] = -P[0];
  P[3] = c * (3 * xi * xi - (2 - phi) * xi);
  dP[0] = 6 * c * (2 * xi - 1) / (l * l);
  dP[1] = c * (6 * xi - (4 + phi)) / l;
  dP[2] = -dP[0];
  dP[3] = c * (6 * xi - (2 - phi)) / l;
}

// K = int EI psi'^T psi' + kGA (w' - psi)^T (w' - psi), M = int rhoA N^T N + rhoI P^T P, by
// 4-point Gauss–Legendre (exact for the degree <= 6 integrands).
void Quadrature(double EI, double kGA, double rhoA, double rhoI, double l, Eigen::Matrix4d* K,
                Eigen::Matrix4d* M) {
  const double phi = 12 * EI / (kGA * l * l);
  const double g[4] = {-0.861136311594052575, -0.339981043584856265, 0.339981043584856265,
                       0.861136311594052575};
  const double w[4] = {0.347854845137453857, 0.652145154862546143, 0.652145154862546143,
                       0.347854845137453857};
  K->setZero();
  M->setZero();
  for (int q = 0; q < 4; ++q) {
    const double s = 0.5 * l * (g[q] + 1), wq = 0.5 * l * w[q];
    double N[4], dN[4], P[4], dP[4];
    TimoshenkoShape(s, l, phi, N, dN);
    PsiShape(s, l, phi, P, dP);
    const Eigen::Vector4d n(N[0], N[1], N[2], N[3]), p(P[0], P[1], P[2], P[3]);
    const Eigen::Vector4d dp(dP[0], dP[1], dP[2], dP[3]);
    const Eigen::Vector4d gamma = Eigen::Vector4d(dN[0], dN[1], dN[2], dN[3]) - p;
    *K += wq * EI * dp * dp.transpose();
    if (phi > 0) *K += wq * kGA * gamma * gamma.transpose();  // gamma = 0 for phi = 0
    *M += wq * (rhoA * n * n.transpose() + rhoI * p * p.transpose());
  }
}

TEST(FemTimoshenko, ElementMatricesMatchQuadratureOfShapeFunctions) {
  // The closed-form element matrices (Przemieniecki; Friedman–Kosmatka) must equal the
  // Galerkin integrals of the interdependent shape functions: round-off (measured ~1e-15),
  // asserted 1e-12 relative, for slender to very thick elements.
  for (double phi : {0.0, 0.01, 0.3, 1.0, 4.0}) {
    const double l = 0.02, EI = 3.0;
    const double kGA = phi > 0 ? 12 * EI / (phi * l * l) : std::numeric_limits<double>::infinity();
    const double rhoA = 2.0, rhoI = 1e-4;
    Eigen::Matrix4d Kq, Mq;
    Quadrature(EI, kGA, rhoA, rhoI, l, &Kq, &Mq);
    const Eigen::Matrix4d K = TimoshenkoElementStiffness(EI, kGA, l);
    const Eigen::Matrix4d M = TimoshenkoElementMass(rhoA, rhoI, phi, l);
    const double ek = (K - Kq).norm() / Kq.norm(), em = (M - Mq).norm() / Mq.norm();
    std::printf("phi %.2f: stiffness rel diff %.2e, mass rel diff %.2e\n", phi, ek, em);
    EXPECT_LT(ek, 1e-12) << phi;
    EXPECT_LT(em, 1e-12) << phi;
    // Shape functions interpolate the nodal values.
    double N[4], dN[4];
    TimoshenkoShape(0, l, phi, N, dN);
    EXPECT_NEAR(N[0], 1, 1e-15);
    TimoshenkoShape(l, l, phi, N, dN);
    EXPECT_NEAR(N[2], 1, 1e-15);
  }
  // phi = 0 and rhoI = 0: the Euler–Bernoulli matrices of SPEC §3.
  EXPECT_LT(
      (TimoshenkoElementMass(2.0, 0.0, 0.0, 0.02) - EulerBernoulliElementMass(2.0, 0.02)).norm(),
      1e-15);
}

// Timoshenko pinned-pinned beam, mode n, k = n pi / L, w = W sin kx, psi = Psi cos kx in
//   kGA (w'' - psi') = rhoA w_tt,  EI psi'' + kGA (w' - psi) = rhoI psi_tt
// gives rhoA rhoI w^4 - [rhoA (EI k^2 + kGA) + rhoI kGA k^2] w^2 + EI kGA k^4 = 0; the lower
// root is the bending frequency (e.g. Han, Benaroya & Wei, J. Sound Vib. 225 (1999) 935).
double PinnedTimoshenko(const BeamModel& b, int n) {
  const double k = n * kPi / b.params().length;
  const double rA = b.mass_per_length(), rI = b.rotary_inertia_per_length();
  const double EI = b.EI(), kGA = b.shear_stiffness();
  const double A = rA * rI, B = rA * (EI * k * k + kGA) + rI * kGA * k * k;
  const double C = EI * kGA * k * k * k * k;
  const double w2 = 2 * C / (B + std::sqrt(B * B - 4 * A * C));  // stable smaller root
  return std::sqrt(w2) / (2 * kPi);
}

BeamParams Thick(int elements) {
  BeamParams p;  // Table 1 material, L/h = 5
  p.thickness = 0.02;
  p.depth = 0.01;
  p.elements = elements;
  p.boundary = "pinned-pinned";
  p.theory = "timoshenko";
  return p;
}

TEST(FemTimoshenko, ThickPinnedBeamAgainstClosedForm) {
  // Convergence is O(h^2) here, not O(h^4) as for Hermite Euler–Bernoulli elements: the
  // interdependent interpolation makes the shear strain w' - psi constant in each element, so
  // its energy-norm error is O(h) and the frequency error O(h^2) (asserted below: ratio in
  // [3.5, 4.5] per halving of h). Extrapolating the 16-element error (6.2e-3) by (16/50)^2
  // gives 6.3e-4 at 50 elements, as measured for mode 3 (modes 1, 2: 1.5e-5, 1.8e-4).
  // Tolerance 0.1 % at 50 elements (1.6x margin on mode 3), while Euler–Bernoulli is off by
  // 6.6 % to 45 % on this beam.
  const BeamModel b(Thick(50));
  const auto f = b.Frequencies(3);
  BeamParams eb = Thick(50);
  eb.theory = "euler-bernoulli";
  const auto feb = BeamModel(eb).Frequencies(3);
  for (int n = 0; n < 3; ++n) {
    const double fc = PinnedTimoshenko(b, n + 1);
    const double rel = std::abs(f[n] - fc) / fc;
    std::printf(
        "L/h=5 pinned mode %d: FEM %.6f Hz, Timoshenko closed form %.6f Hz (rel %.2e);"
        " Euler-Bernoulli %.6f Hz (%.2f %% higher)\n",
        n + 1, f[n], fc, rel, feb[n], 100 * (feb[n] / fc - 1));
    EXPECT_LT(rel, 1e-3);
    EXPECT_GT(feb[n] / fc - 1, 0.02);  // shear matters here: EB is off by > 2 %
  }
  double prev = 0;
  for (int ne : {4, 8, 16, 32}) {
    const BeamModel c(Thick(ne));
    const auto g = c.Frequencies(3);
    double worst = 0;
    for (int n = 0; n < 3; ++n) {
      const double fc = PinnedTimoshenko(c, n + 1);
      worst = std::max(worst, std::abs(g[n] - fc) / fc);
    }
    std::printf("elements %2d: worst rel err %.3e", ne, worst);
    if (prev > 0) {
      std::printf(" (ratio %.2f)", prev / worst);
      EXPECT_GT(prev / worst, 3.5);
      EXPECT_LT(prev / worst, 4.5);
    }
    std::printf("\n");
    prev = worst;
  }
}

TEST(FemTimoshenko, SlenderTable1BeamCloseToEulerBernoulli) {
  // Table 1 beam, L/h = 400: shear and rotary inertia lower f_n by O((beta_n r / L)^2 (1 +
  // E/(kappa G))) ~ 1e-4 (r^2 = I/A): Timoshenko within 0.1 % of Euler–Bernoulli, and lower.
  BeamParams p;
  const auto feb = BeamModel(p).Frequencies(3);
  p.theory = "timoshenko";
  const BeamModel b(p);
  const auto ft = b.Frequencies(3);
  for (int n = 0; n < 3; ++n) {
    const double d = 1 - ft[n] / feb[n];
    std::printf("Table 1 mode %d: EB %.6f Hz, Timoshenko %.6f Hz, relative drop %.3e\n", n + 1,
                feb[n], ft[n], d);
    EXPECT_GT(d, 0.0);
    EXPECT_LT(d, 1e-3);
  }
}

TEST(FemTimoshenko, StaticDeflectionsIncludeShear) {
  // The interdependent element is nodally exact in statics (its shape functions solve the
  // homogeneous equations): round-off only (measured <~1e-10), asserted 1e-8.
  // Cantilever tip load: P L^3 / (3 EI) + P L / (kGA); clamped midspan load:
  // P L^3 / (192 EI) + P L / (4 kGA); pinned uniform: 5 q L^4/(384 EI) + q L^2 / (8 kGA).
  BeamParams p = Thick(20);
  const double L = p.length, P = 10.0, q = 100.0;
  p.boundary = "cantilever";
  {
    const BeamModel b(p);
    const double w = b.StaticSolve(b.PointLoad(L, P))(2 * 20);
    const double exact = P * L * L * L / (3 * b.EI()) + P * L / b.shear_stiffness();
    std::printf("cantilever tip %.12e vs %.12e (shear part %.2f %%)\n", w, exact,
                100 * P * L / b.shear_stiffness() / exact);
    EXPECT_NEAR(w / exact, 1.0, 1e-8);
  }
  p.boundary = "clamped-clamped";
  {
    const BeamModel b(p);
    const double w = b.StaticSolve(b.PointLoad(L / 2, P))(2 * 10);
    const double exact = P * L * L * L / (192 * b.EI()) + P * L / (4 * b.shear_stiffness());
    std::printf("clamped midspan %.12e vs %.12e\n", w, exact);
    EXPECT_NEAR(w / exact, 1.0, 1e-8);
  }
  p.boundary = "pinned-pinned";
  {
    const BeamModel b(p);
    const double w = b.StaticSolve(b.UniformLoad(q))(2 * 10);
    const double exact =
        5 * q * L * L * L * L / (384 * b.EI()) + q * L * L / (8 * b.shear_stiffness());
    std::printf("pinned uniform %.12e vs %.12e\n", w, exact);
    EXPECT_NEAR(w / exact, 1.0, 1e-8);
  }
}

TEST(FemTimoshenko, PointLoadBalance) {
  // Consistent loads with the Timoshenko shape functions keep force and moment balance
  // (the shape functions reproduce rigid-body motions): round-off, 1e-12.
  const BeamModel b(Thick(10));
  for (double x : {0.0, 0.0123, 0.05, 0.0871, 0.1}) {
    const Eigen::VectorXd f = b.PointLoad(x, 2.0);
    double F = 0, Mo = 0;
    for (int i = 0; i < b.num_nodes(); ++i) {
      F += f(2 * i);
      Mo += b.node_x(i) * f(2 * i) + f(2 * i + 1);
    }
    EXPECT_NEAR(F, 2.0, 1e-12);
    EXPECT_NEAR(Mo, 2.0 * x, 1e-12);
  }
}

}  // namespace
}  // namespace gleb::fem
