// CompliantContactSolver: disk–beam contacts solved against the FEM step's compliance
// (docs/coupling.md), against closed forms of the linear law and the Hertz law's own equation.
#include "dem_node/compliant_contact_solver.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace gleb::dem {
namespace {

/// The linear law with contact time tc and restitution e (e = 1: no dashpot).
ModelConst Linear(double e, double tc = 1e-5) {
  ModelConst mc;
  mc.tc = tc;
  mc.ln_e = std::log(e);
  return mc;
}

/// A point on element 0 of a two-node beam at s / l = x (l = 1 m), normal (nx, ny).
SurfacePoint Point(double x, double ny) {
  SurfacePoint sp;
  sp.element = 0;
  HermiteN(x, 1.0, 1.0, sp.N);
  sp.ny = ny;
  sp.nx = std::sqrt(1 - ny * ny);
  return sp;
}

TEST(CompliantContactSolver, OneLinearContactMatchesTheClosedForm) {
  // F = kn (xi - g F): F = kn xi / (1 + kn g), g = N^T G N n_y^2; the beam takes g F off xi.
  const ModelConst mc = Linear(1.0);
  const double m = 1e-6, kn = m * M_PI * M_PI / (mc.tc * mc.tc), xi = 1e-6;
  const SurfacePoint sp = Point(0.3, 0.8);
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(4, 4);
  G(0, 0) = 2e-5, G(2, 2) = 1e-5, G(0, 2) = G(2, 0) = 0.5e-5;
  Eigen::Vector4d N(sp.N[0], sp.N[1], sp.N[2], sp.N[3]);
  const double g = N.dot(G * N) * sp.ny * sp.ny;
  const CompliantSolution s = CompliantContactSolver::Solve(
      {{&sp, xi, 0.0, PairConst{0, 1e-3, m, 1}}}, G, 0.0, &LinearNormal::Eval, mc, 0.0);
  const double F = kn * xi / (1 + kn * g);
  ASSERT_EQ(s.normal.size(), 1u);
  EXPECT_NEAR(s.normal[0].fn, F, 1e-13 * F);
  EXPECT_NEAR(s.dxi[0], g * F, 1e-13 * g * F);
  EXPECT_NEAR(s.normal[0].kn, kn, 1e-13 * kn);
}

TEST(CompliantContactSolver, DashpotAndVelocityFactorEnterTheClosedForm) {
  // F = kn (xi - g F) + cn (xi_dot - cv g F): F = (kn xi + cn xi_dot) / (1 + g (kn + cv cn)).
  const ModelConst mc = Linear(0.5);
  const double m = 1e-6, kn = m * (M_PI * M_PI + mc.ln_e * mc.ln_e) / (mc.tc * mc.tc);
  const double cn = -2 * m * mc.ln_e / mc.tc, xi = 1e-6, xd = 1e-3, cv = 2000;
  const SurfacePoint sp = Point(0.0, 1.0);  // at node 0: N = (1, 0, 0, 0)
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(4, 4);
  G(0, 0) = 1e-5;
  const CompliantSolution s = CompliantContactSolver::Solve(
      {{&sp, xi, xd, PairConst{0, 1e-3, m, 1}}}, G, cv, &LinearNormal::Eval, mc, 0.0);
  const double F = (kn * xi + cn * xd) / (1 + 1e-5 * (kn + cv * cn));
  EXPECT_NEAR(s.normal[0].fn, F, 1e-13 * F);
  EXPECT_NEAR(s.dxi[0], 1e-5 * F, 1e-13 * 1e-5 * F);
}

/// Two linear contacts on one element, masses 1 and 2 mg, G scaled by `scale`, and their
/// coupling g_ab = n_a n_b N_a^T G N_b and stiffnesses.
struct TwoContacts {
  SurfacePoint p[2] = {Point(0.25, 0.9), Point(0.7, 0.95)};
  Eigen::MatrixXd G{4, 4};
  Eigen::Matrix2d g;
  Eigen::Vector2d kn, xi{1e-6, 2e-6};
  CompliantSolution s;
  explicit TwoContacts(double scale) {
    const ModelConst mc = Linear(1.0);
    G << 3, 1, 1, 0.5, 1, 2, 0.5, 0.2, 1, 0.5, 3, 1, 0.5, 0.2, 1, 2;
    G *= scale;
    const double m[2] = {1e-6, 2e-6};
    std::vector<CompliantContact> cs;
    for (int a = 0; a < 2; ++a) {
      cs.push_back({&p[a], xi[a], 0.0, PairConst{0, 1e-3, m[a], 1}});
      kn[a] = m[a] * M_PI * M_PI / (mc.tc * mc.tc);
      const Eigen::Vector4d Na(p[a].N[0], p[a].N[1], p[a].N[2], p[a].N[3]);
      for (int c = 0; c < 2; ++c) {
        const Eigen::Vector4d Nc(p[c].N[0], p[c].N[1], p[c].N[2], p[c].N[3]);
        g(a, c) = Na.dot(G * Nc) * p[a].ny * p[c].ny;
      }
    }
    s = CompliantContactSolver::Solve(cs, G, 0.0, &LinearNormal::Eval, mc, 0.0);
  }
};

TEST(CompliantContactSolver, CoupledLinearContactsSolveTheLinearSystem) {
  // Both in contact: (I + K g) F = K xi.
  const TwoContacts c(2e-6);
  const Eigen::Matrix2d A = Eigen::Matrix2d::Identity() + c.kn.asDiagonal() * c.g;
  const Eigen::Vector2d F = A.partialPivLu().solve(c.kn.cwiseProduct(c.xi)), d = c.g * F;
  for (int a = 0; a < 2; ++a) {
    ASSERT_GT(F[a], 0);
    EXPECT_NEAR(c.s.normal[a].fn, F[a], 1e-10 * F[a]) << a;
    EXPECT_NEAR(c.s.dxi[a], d[a], 1e-10 * d[a]) << a;
  }
}

TEST(CompliantContactSolver, AContactTheOtherLiftsOffCarriesNoForce) {
  // A stiffer beam answer: contact 1's force lifts contact 0 off (the linear system would
  // pull on it); contact 1 then carries F = kn xi / (1 + kn g_11) alone.
  const TwoContacts c(1e-5);
  const double F1 = c.kn[1] * c.xi[1] / (1 + c.kn[1] * c.g(1, 1));
  EXPECT_EQ(c.s.normal[0].fn, 0.0);
  EXPECT_NEAR(c.s.normal[1].fn, F1, 1e-10 * F1);
  EXPECT_NEAR(c.s.dxi[0], c.g(0, 1) * F1, 1e-10 * c.g(0, 1) * F1);
  EXPECT_LT(c.xi[0] - c.s.dxi[0], 0);  // open
}

TEST(CompliantContactSolver, HertzForcesEqualTheLawAtTheSolvedOverlaps) {
  // Three coupled Hertz contacts with damping: F_c = Fn(xi_c - d_c, xi_dot_c - cv d_c).
  ModelConst mc;
  mc.zeta = 0.16;
  const SurfacePoint p[3] = {Point(0.1, 1.0), Point(0.5, 0.97), Point(0.8, 0.99)};
  Eigen::MatrixXd G = Eigen::MatrixXd::Constant(4, 4, 0.5e-6);
  G.diagonal().setConstant(1e-6);
  const double R = 0.625e-3, h = 2.5e-4, m = 2600 * M_PI * R * R * h;
  const PairConst pc{M_PI * h / (0.91 / 1e9), R, m, 1.0};
  std::vector<CompliantContact> cs;
  for (int a = 0; a < 3; ++a) cs.push_back({&p[a], 2e-6 * (a + 1), 1e-3 * a, pc});
  const double cv = 1500;
  const CompliantSolution s = CompliantContactSolver::Solve(cs, G, cv, &HertzNormal::Eval, mc, 0.0);
  for (int a = 0; a < 3; ++a) {
    double d = 0;
    for (int c = 0; c < 3; ++c) {
      double gac = 0;
      for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) gac += p[a].N[i] * p[c].N[j] * G(i, j);
      d += gac * p[a].ny * p[c].ny * s.normal[c].fn;
    }
    const double law = HertzNormal::Eval(pc, mc, cs[a].xi - d, cs[a].xi_dot - cv * d).fn;
    EXPECT_GT(s.normal[a].fn, 0) << a;
    EXPECT_NEAR(s.normal[a].fn, law, 1e-10 * law) << a;
    EXPECT_NEAR(s.dxi[a], d, 1e-10 * d) << a;
  }
}

TEST(CompliantContactSolver, NoContactsGiveAnEmptySolution) {
  const CompliantSolution s = CompliantContactSolver::Solve({}, Eigen::MatrixXd(), 0.0,
                                                            &HertzNormal::Eval, ModelConst{}, 0.0);
  EXPECT_TRUE(s.normal.empty());
  EXPECT_TRUE(s.dxi.empty());
}

/// The step compliance of a clamped-clamped Hermite beam (the layer scenes' beam, `ne`
/// elements) under the average-acceleration Newmark step dt: G = (M / (beta dt^2) + K)^-1 on
/// the free DOFs, zero on the clamped ones (as the FEM node sends it).
Eigen::MatrixXd BeamCompliance(int ne, double dt) {
  const double L = 0.1, l = L / ne, E = 103e9, b = 2.5e-4, h = 2.5e-4, I = b * h * h * h / 12;
  const double rhoA = 8575 * b * h;
  const int n = 2 * (ne + 1);
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n, n), M = K;
  const double k[4][4] = {{12, 6 * l, -12, 6 * l},
                          {6 * l, 4 * l * l, -6 * l, 2 * l * l},
                          {-12, -6 * l, 12, -6 * l},
                          {6 * l, 2 * l * l, -6 * l, 4 * l * l}};
  const double mm[4][4] = {{156, 22 * l, 54, -13 * l},
                           {22 * l, 4 * l * l, 13 * l, -3 * l * l},
                           {54, 13 * l, 156, -22 * l},
                           {-13 * l, -3 * l * l, -22 * l, 4 * l * l}};
  for (int e = 0; e < ne; ++e)
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) {
        K(2 * e + i, 2 * e + j) += E * I / (l * l * l) * k[i][j];
        M(2 * e + i, 2 * e + j) += rhoA * l / 420 * mm[i][j];
      }
  Eigen::MatrixXd Ke = M / (0.25 * dt * dt) + K;
  const int fixed[4] = {0, 1, n - 2, n - 1};
  for (const int d : fixed) Ke.row(d).setZero(), Ke.col(d).setZero(), Ke(d, d) = 1;
  Eigen::MatrixXd G = Ke.inverse();
  for (const int d : fixed) G(d, d) = 0;
  return G;
}

TEST(BandedCompliantSolver, RecognisesTheBandedStepAndRefusesDenseOrSingularOnes) {
  const BandedCompliantSolver beam(BeamCompliance(50, 2e-5));
  EXPECT_TRUE(beam.ok());
  EXPECT_EQ(beam.bandwidth(), 3);  // the Hermite element couples DOFs 3 apart
  Eigen::MatrixXd dense = Eigen::MatrixXd::Constant(20, 20, 0.5);  // SPD, inverse not banded
  dense.diagonal().setConstant(1.0);
  EXPECT_FALSE(BandedCompliantSolver(dense).ok());
  const Eigen::VectorXd phi = Eigen::VectorXd::LinSpaced(8, 1, 2);  // one mode: rank 1
  EXPECT_FALSE(BandedCompliantSolver(phi * phi.transpose()).ok());
}

/// Contacts on every other element of the 50-element beam: disks of the Table-1 layer, free
/// overlaps and approach rates spread so that some contacts close fast (the 2D Hertz dashpot
/// jumps at zero overlap), some open under the others' load and some carry weight.
struct LayerOnBeam {
  std::vector<SurfacePoint> p;
  std::vector<CompliantContact> cs;
  ModelConst mc;
  explicit LayerOnBeam(int m, double seed) {
    mc.zeta = 0.16;
    const double R = 0.625e-3, h = 2.5e-4, mass = 2600 * M_PI * R * R * h;
    const PairConst pc{M_PI * h / (0.91 / 1e9), R, mass, 1.0};
    p.resize(m);
    for (int a = 0; a < m; ++a) {
      p[a].element = 2 + (48 * a) / m;
      HermiteN((0.3 + 0.4 * std::fabs(std::sin(seed * (a + 1)))) * 2e-3, 2e-3, 500, p[a].N);
      p[a].ny = 1.0, p[a].nx = 0.0;
    }
    for (int a = 0; a < m; ++a) {
      const double u = std::sin(seed * 7.1 * (a + 3)), v = std::cos(seed * 3.3 * (a + 1));
      cs.push_back({&p[a], 2e-7 * (1.2 + u), 2e-5 * v, pc});
    }
  }
};

TEST(BandedCompliantSolver, MatchesTheDenseSolveOnALayerOfContacts) {
  // The dense m x m solve (projected Newton and Gauss–Seidel on the forces) is the independent
  // computation: the same problem, other unknowns. Both converge to ~1e-12 of the largest
  // force, so 1e-9 leaves room for the conditioning (g_aa kn ~ 10) and fails on any real
  // difference (a contact given the wrong force is off by O(1)).
  int solved = 0, fell_back = 0;
  for (const double dt : {4e-7, 2e-5}) {
    const Eigen::MatrixXd G = BeamCompliance(50, dt);
    const double cv = 2 / dt;  // average acceleration: v = 2 du / dt
    BandedCompliantSolver banded(G);
    ASSERT_TRUE(banded.ok());
    for (int trial = 0; trial < 20; ++trial) {
      const LayerOnBeam layer(8 + 2 * trial, 0.37 + 0.11 * trial);
      for (const double su : {1.0, 0.4}) {
        const double sv = su == 1.0 ? cv : 0.4 * cv;
        const CompliantSolution d =
            CompliantContactSolver::Solve(layer.cs, G, sv, &HertzNormal::Eval, layer.mc, 0.0, su);
        CompliantSolution b;
        Eigen::VectorXd warm;
        if (!banded.Solve(layer.cs, sv, &HertzNormal::Eval, layer.mc, su, &b, &warm)) {
          ++fell_back;
          EXPECT_EQ(warm.size(), static_cast<Eigen::Index>(layer.cs.size()));
          continue;
        }
        ++solved;
        double fmax = 0;
        for (const auto& o : d.normal) fmax = std::max(fmax, o.fn);
        ASSERT_GT(fmax, 0);
        for (size_t a = 0; a < layer.cs.size(); ++a) {
          EXPECT_NEAR(b.normal[a].fn, d.normal[a].fn, 1e-9 * fmax)
              << dt << " " << trial << " " << a;
          EXPECT_NEAR(b.dxi[a], d.dxi[a], 1e-9 * layer.cs[a].xi) << dt << " " << trial << " " << a;
        }
      }
    }
  }
  // The banded solve is the fast path: it must settle on most of these (it falls back only
  // where a contact rests at the dashpot's jump and its pin cycles).
  EXPECT_GE(solved, 60) << fell_back << " fell back";
}

}  // namespace
}  // namespace gleb::dem
