// Verification of the FEM time integrators (SPEC §3).
#include "fem_node/integrator.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "fem_node/beam.hpp"

namespace gleb::fem {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

MatrixXd Scalar(double x) { return MatrixXd::Constant(1, 1, x); }
VectorXd Vec(double x) { return VectorXd::Constant(1, x); }

// m u'' + k u = F sin(W t), u(0) = u'(0) = 0: max |error| on t in [0, T] at step dt.
double ForcedSdofMaxError(double dt) {
  const double m = 1.0, k = 4 * std::numbers::pi * std::numbers::pi;  // w = 2 pi (1 Hz)
  const double w = std::sqrt(k / m), W = 2 * std::numbers::pi * 0.37, F = 3.0, T = 4.0;
  auto exact = [&](double t) {
    return F / (k - m * W * W) * (std::sin(W * t) - W / w * std::sin(w * t));
  };
  GalerkinNewmark gn;
  gn.Init(Scalar(m), Scalar(0), Scalar(k), dt, Vec(0), Vec(0), Vec(0));
  const int steps = static_cast<int>(std::lround(T / dt));
  double err = 0;
  for (int s = 1; s <= steps; ++s) {
    const double t = s * dt;
    gn.Step(Vec(F * std::sin(W * t)));
    err = std::max(err, std::abs(gn.u()(0) - exact(t)));
  }
  return err;
}

TEST(FemIntegrator, GalerkinNewmarkFirstOrder) {
  // dt from T_natural/200 to T_natural/6400 (5 halvings); coarser steps are pre-asymptotic
  // (orders 0.55, 0.75 from dt = T/50).
  std::vector<double> dts = {0.005, 0.0025, 0.00125, 0.000625, 0.0003125, 0.00015625};
  std::vector<double> errs;
  for (double dt : dts) errs.push_back(ForcedSdofMaxError(dt));
  for (size_t i = 0; i < dts.size(); ++i) {
    std::printf("dt %.5f: max err %.4e", dts[i], errs[i]);
    if (i > 0) std::printf("  observed order %.4f", std::log2(errs[i - 1] / errs[i]));
    std::printf("\n");
  }
  // SPEC §3: the scheme is first order (gamma_N = 1.5 != 1/2). Tolerance [0.9, 1.1] on the
  // order of the finest pair: in the asymptotic range the measured orders approach 1.
  const double order = std::log2(errs[errs.size() - 2] / errs.back());
  EXPECT_GE(order, 0.9);
  EXPECT_LE(order, 1.1);
}

TEST(FemIntegrator, GalerkinNewmarkDampsFreeVibration) {
  const double m = 2.0, k = 8 * std::numbers::pi * std::numbers::pi;  // 1 Hz
  const double dt = 0.05;                                             // T/20
  GalerkinNewmark gn;
  gn.Init(Scalar(m), Scalar(0), Scalar(k), dt, Vec(1.0), Vec(0), Vec(0));
  const int per_period = 20, periods = 10;
  double last_amp = 0;
  for (int s = 1; s <= per_period * periods; ++s) {
    gn.Step(Vec(0));
    if (s > per_period * (periods - 1)) last_amp = std::max(last_amp, std::abs(gn.u()(0)));
  }
  std::printf("amplitude after %d periods (dt = T/20): %.4e (initial 1)\n", periods, last_amp);
  // Dissipative scheme: strictly smaller than the initial amplitude (measured well below).
  EXPECT_LT(last_amp, 1.0);
  EXPECT_GT(last_amp, 0.0);
}

TEST(FemIntegrator, CompliancePredictsStep) {
  BeamModel b(BeamParams{});
  const int n = b.num_free_dof();
  const double dt = 1e-5;
  auto integ = MakeIntegrator("galerkin-newmark");
  const VectorXd f_shape = b.ToFree(b.PointLoad(0.037, 1e-3) + b.UniformLoad(0.02));
  integ->Init(b.M(), b.C(), b.K(), dt, VectorXd::Zero(n), VectorXd::Zero(n), VectorXd::Zero(n));
  for (int s = 1; s <= 200; ++s) integ->Step(std::sin(s * 0.05) * f_shape);  // nontrivial state
  ASSERT_EQ(integ->Compliance().rows(), n);

  const VectorXd f0 = 0.3 * f_shape;
  const VectorXd f1 = f0 + b.ToFree(b.PointLoad(0.061, 4e-4));
  VectorXd u_pred, v_pred;
  integ->Predict(f0, &u_pred, &v_pred);
  const VectorXd u_before = integ->u();
  integ->Step(f1);
  // Predict does not mutate: Step started from the same state.
  const VectorXd u_lin = u_pred + integ->Compliance() * (f1 - f0);
  const VectorXd v_lin = v_pred + integ->VelocityFactor() * (integ->u() - u_pred);
  const double eu = (u_lin - integ->u()).norm() / integ->u().norm();
  const double ev = (v_lin - integ->v()).norm() / integ->v().norm();
  std::printf("compliance rel err u %.3e, velocity-factor rel err v %.3e\n", eu, ev);
  // The scheme is linear in f_{n+1}, so the identities are exact up to round-off.
  EXPECT_LT(eu, 1e-12);
  EXPECT_LT(ev, 1e-10);
  EXPECT_GT((integ->u() - u_before).norm(), 0.0);
}

TEST(FemIntegrator, PredictMatchesStepWithoutMutation) {
  BeamModel b(BeamParams{});
  const int n = b.num_free_dof();
  GalerkinNewmark gn;
  const VectorXd f = b.ToFree(b.UniformLoad(0.01));
  gn.Init(b.M(), b.C(), b.K(), 1e-5, VectorXd::Zero(n), VectorXd::Zero(n), f);
  VectorXd u1, v1;
  gn.Predict(f, &u1, &v1);
  gn.Predict(f, &u1, &v1);  // twice: no state change
  gn.Step(f);
  EXPECT_LT((u1 - gn.u()).norm(), 1e-14 * gn.u().norm());
  EXPECT_LT((v1 - gn.v()).norm(), 1e-14 * gn.v().norm());
}

TEST(FemIntegrator, InitialAccelerationAndStaticEquilibrium) {
  // a0 = M^-1 (f0 - K u0); starting at static equilibrium under constant load it stays there.
  const MatrixXd M = (MatrixXd(2, 2) << 2, 0.5, 0.5, 1).finished();
  const MatrixXd K = (MatrixXd(2, 2) << 30, -10, -10, 20).finished();
  const VectorXd f = (VectorXd(2) << 1, 2).finished();
  const VectorXd u0 = K.ldlt().solve(f);
  GalerkinNewmark gn;
  gn.Init(M, MatrixXd::Zero(2, 2), K, 0.01, u0, VectorXd::Zero(2), f);
  EXPECT_LT(gn.a().norm(), 1e-14);
  for (int s = 0; s < 100; ++s) gn.Step(f);
  EXPECT_LT((gn.u() - u0).norm(), 1e-12 * u0.norm());
  const VectorXd u1 = (VectorXd(2) << 0.1, -0.2).finished();
  gn.Init(M, MatrixXd::Zero(2, 2), K, 0.01, u1, VectorXd::Zero(2), f);
  EXPECT_LT((M * gn.a() - (f - K * u1)).norm(), 1e-12);
}

TEST(FemIntegrator, RegistryAndUnknownName) {
  const auto& reg = IntegratorRegistry();
  const std::vector<std::string> expected = {"galerkin-newmark", "newmark-average",
                                             "generalized-alpha", "central-difference", "modal"};
  ASSERT_EQ(reg.size(), expected.size());
  for (size_t i = 0; i < reg.size(); ++i) {
    EXPECT_EQ(std::string(reg[i].name), expected[i]);
    EXPECT_GT(std::string(reg[i].description).size(), 10u);
    EXPECT_NE(MakeIntegrator(expected[i]), nullptr);
    EXPECT_NE(MakeIntegrator(expected[i], IntegratorOptions{}), nullptr);
  }
  try {
    MakeIntegrator("leapfrog");
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    for (const auto& n : expected) {
      EXPECT_NE(std::string(e.what()).find(n), std::string::npos) << e.what();
    }
  }
  IntegratorOptions bad;
  bad.rho_infinity = 1.5;
  EXPECT_THROW(MakeIntegrator("generalized-alpha", bad), std::invalid_argument);
  bad = IntegratorOptions{};
  bad.modes = 0;
  EXPECT_THROW(MakeIntegrator("modal", bad), std::invalid_argument);
  // Unconditionally stable schemes report an infinite critical step.
  for (const char* n : {"galerkin-newmark", "newmark-average", "generalized-alpha", "modal"}) {
    EXPECT_TRUE(std::isinf(MakeIntegrator(n)->CriticalStep())) << n;
  }
}

}  // namespace
}  // namespace gleb::fem
