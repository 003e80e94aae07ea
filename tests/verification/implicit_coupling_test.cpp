// coupling.scheme = "implicit" (launch/implicit.hpp, docs/coupling.md "Implicit windows"): the
// accelerations against the closed-form fixed point of a linear map; converged windows of n DEM
// steps reproduce serial-compliant at one DEM step per window (the equations they solve),
// closer as the tolerance falls, where the multi-rate compliant window of the same n does not;
// a window that does not converge stops the run naming it; a rollback is bitwise.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "common/bus.hpp"
#include "common/checkpoint.hpp"
#include "common/h5.hpp"
#include "common/scene.hpp"
#include "dem_node/dem.hpp"
#include "launch/implicit.hpp"
#include "launch/inprocess.hpp"

namespace gleb {
namespace {

namespace fs = std::filesystem;
const std::string kSrc = GLEB_SOURCE_DIR;

std::string Out(const std::string& tag) {
  const fs::path d = fs::temp_directory_path() / ("gleb_implicit_" + std::to_string(getpid()));
  fs::create_directories(d);
  return (d / (tag + ".h5")).string();
}

/// A linear fixed point x = A x + b of dimension m whose plain iteration diverges: A's
/// eigenvalues spread over [-3, 0.5] (a symmetric A = Q diag Q^T, Q a fixed rotation).
struct Linear {
  int m = 6;
  Eigen::MatrixXd A;
  Eigen::VectorXd b;
  Linear() {
    Eigen::VectorXd lambda(m);
    lambda << -3.0, -1.5, -0.7, 0.1, 0.3, 0.5;
    Eigen::MatrixXd R = Eigen::MatrixXd::Zero(m, m);
    for (int i = 0; i < m; ++i)
      for (int j = 0; j < m; ++j) R(i, j) = std::sin(1.0 + i * 1.7 + j * 0.9 + i * j * 0.3);
    const Eigen::MatrixXd Q = Eigen::HouseholderQR<Eigen::MatrixXd>(R).householderQ();
    A = Q * lambda.asDiagonal() * Q.transpose();
    b = Eigen::VectorXd::LinSpaced(m, 1.0, 2.0);
  }
  Eigen::VectorXd Solution() const {
    return (Eigen::MatrixXd::Identity(m, m) - A).partialPivLu().solve(b);
  }
  /// Iterations until |x - x*| < 1e-10 |x*| from x = 0 (limit + 1 if never).
  int Iterate(FixedPointAcceleration* acc, int limit, const Eigen::VectorXd& rhs) const {
    const Eigen::VectorXd xs = (Eigen::MatrixXd::Identity(m, m) - A).partialPivLu().solve(rhs);
    Eigen::VectorXd x = Eigen::VectorXd::Zero(m);
    acc->BeginWindow();
    for (int k = 1; k <= limit; ++k) {
      const Eigen::VectorXd h = A * x + rhs;
      if ((h - x).norm() < 1e-10 * xs.norm()) {
        acc->EndWindow(x, h);
        return k;
      }
      x = acc->Next(x, h);
      if (!x.allFinite()) break;
    }
    acc->EndWindow(x, A * x + rhs);
    return limit + 1;
  }
};

TEST(FixedPointAcceleration, IqnIlsSolvesALinearMapInItsDimensionPlusTwoIterations) {
  // IQN-ILS on a linear map is a Krylov method: m + 1 columns span the space, so it reaches the
  // closed-form fixed point after at most m + 2 evaluations (m = 6 here). The plain iteration
  // with relaxation 0.5 diverges (the eigenvalue -3 maps to 1 - 0.5 * 4 = -1: no contraction);
  // Aitken's scalar factor cannot damp the spread eigenvalues as fast.
  const Linear p;
  const Eigen::VectorXd w = Eigen::VectorXd::Ones(p.m);
  FixedPointAcceleration iqn("iqn-ils", 0.5, 0, w), aitken("aitken", 0.5, 0, w),
      constant("constant", 0.5, 0, w);
  EXPECT_LE(p.Iterate(&iqn, 100, p.b), p.m + 2);
  EXPECT_GT(p.Iterate(&constant, 100, p.b), 100);
  const int a = p.Iterate(&aitken, 100, p.b);
  EXPECT_GT(a, p.m + 2);
  // The answer itself: one more IQN-ILS run, its last iterate against the closed form.
  FixedPointAcceleration again("iqn-ils", 0.5, 0, w);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(p.m);
  again.BeginWindow();
  for (int k = 0; k < p.m + 2; ++k) x = again.Next(x, p.A * x + p.b);
  EXPECT_LT((x - p.Solution()).norm(), 1e-9 * p.Solution().norm());
}

TEST(FixedPointAcceleration, AitkenSolvesAScalarMapInTwoSteps) {
  // x = a x + b with a = -4: Aitken's secant factor is exact after one difference.
  FixedPointAcceleration acc("aitken", 0.1, 0, Eigen::VectorXd::Ones(1));
  Eigen::VectorXd x = Eigen::VectorXd::Zero(1);
  acc.BeginWindow();
  for (int k = 0; k < 2; ++k) x = acc.Next(x, Eigen::VectorXd::Constant(1, -4 * x[0] + 1));
  EXPECT_NEAR(x[0], 1.0 / 5.0, 1e-14);
}

TEST(FixedPointAcceleration, ColumnsOfEarlierWindowsSpeedUpTheNextOnes) {
  // The same map with a new right-hand side per window (as the coupled system's Jacobian
  // changes little from one window to the next): with the earlier windows' columns reused, a
  // window needs 2 evaluations once the space is spanned; without, m + 2 every time.
  const Linear p;
  const Eigen::VectorXd w = Eigen::VectorXd::Ones(p.m);
  FixedPointAcceleration reuse("iqn-ils", 0.5, 8, w), fresh("iqn-ils", 0.5, 0, w);
  int last_reuse = 0, last_fresh = 0;
  for (int win = 0; win < 5; ++win) {
    const Eigen::VectorXd rhs = p.b * (1.0 + 0.3 * win) + Eigen::VectorXd::Constant(p.m, win);
    last_reuse = p.Iterate(&reuse, 100, rhs);
    last_fresh = p.Iterate(&fresh, 100, rhs);
  }
  EXPECT_LE(last_reuse, 2);
  EXPECT_GE(last_fresh, p.m);
  EXPECT_EQ(fresh.columns(), 0);
  EXPECT_GT(reuse.columns(), 0);
}

std::vector<double> DiskY(const std::string& file) {
  auto f = h5::File::Open(file);
  std::vector<int64_t> d;
  std::vector<double> y = h5::Read(f.id(), "/dem/y", &d);
  return y;  // one disk: a column
}

double MaxDeviationPct(const std::vector<double>& y, const std::vector<double>& ref) {
  EXPECT_EQ(y.size(), ref.size());
  const auto [lo, hi] = std::minmax_element(ref.begin(), ref.end());
  double m = 0;
  for (size_t i = 0; i < std::min(y.size(), ref.size()); ++i)
    m = std::max(m, std::fabs(y[i] - ref[i]));
  return 100 * m / (*hi - *lo);
}

std::vector<std::string> Soft(const std::string& file, double window) {
  return {"run.duration=0.04", "output.interval=4e-4", "coupling.window=" + std::to_string(window),
          "output.file=\"" + file + "\""};
}

TEST(ImplicitCoupling, ConvergedWindowsReproduceTheOneStepCompliantScheme) {
  // validation_soft (E = 1 MPa disk on the beam, forced at 5 Hz), 0.04 s. The reference is
  // serial-compliant at one DEM step per window (2e-5 s) over the bus, in one process. Windows
  // of n = 20 DEM steps (4e-4 s), iterated to a relative load residual of 1e-4 and 1e-8:
  // measured 0.0011 % and 7.0e-7 % of the disk's peak-to-peak off the reference (the deviation
  // falls with the tolerance). The multi-rate compliant window of
  // the same n is 0.21 % off (first order in the window).
  const std::string ref = Out("soft_c1"), mr = Out("soft_c20");
  {
    Bus bus("memq://");
    ASSERT_EQ(RunInProcess(&bus, LoadScene(kSrc + "/scenes/validation_soft.toml", Soft(ref, 2e-5)),
                           false),
              0);
  }
  {
    Bus bus("memq://");
    ASSERT_EQ(
        RunInProcess(&bus, LoadScene(kSrc + "/scenes/validation_soft.toml", Soft(mr, 4e-4)), false),
        0);
  }
  const std::vector<double> yref = DiskY(ref);
  double dev[2];
  const char* tol[2] = {"1e-4", "1e-8"};
  for (int i = 0; i < 2; ++i) {
    const std::string f = Out(std::string("soft_imp_") + tol[i]);
    std::vector<std::string> ov = Soft(f, 4e-4);
    ov.push_back("coupling.scheme=\"implicit\"");
    ov.push_back(std::string("coupling.tolerance=") + tol[i]);
    const Scene s = LoadScene(kSrc + "/scenes/validation_soft.toml", ov);
    ASSERT_EQ(s.substeps, 20);
    const ImplicitStats st = RunImplicit(s, false);
    EXPECT_EQ(st.windows, 100);
    EXPECT_LE(st.worst_residual, std::stod(tol[i]));
    dev[i] = MaxDeviationPct(DiskY(f), yref);
  }
  const double dev_mr = MaxDeviationPct(DiskY(mr), yref);
  std::printf(
      "deviation from serial-compliant n = 1: implicit n = 20 %.3g %% (tol 1e-4), %.3g %% "
      "(tol 1e-8); serial-compliant n = 20 %.3g %%\n",
      dev[0], dev[1], dev_mr);
  EXPECT_LT(dev[1], 1e-5);
  EXPECT_LT(dev[1], dev[0] / 100);
  EXPECT_GT(dev_mr, 10 * dev[0]);
}

TEST(ImplicitCoupling, AWindowThatDoesNotConvergeStopsTheRunNamingIt) {
  // The stiff validation disk at windows of 100 DEM steps (2e-3 s) with 3 iterations allowed.
  const Scene s =
      LoadScene(kSrc + "/scenes/validation_balanced.toml",
                {"coupling.scheme=\"implicit\"", "coupling.window=2e-3", "output.interval=2e-3",
                 "coupling.max_iterations=3", "output.file=\"" + Out("stiff") + "\""});
  try {
    RunImplicit(s, false);
    FAIL() << "the run went on";
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("implicit coupling did not converge in window 0 (t = 0.000e+00 s)"),
              std::string::npos)
        << m;
    EXPECT_NE(m.find("after 3 iterations"), std::string::npos) << m;
  }
  EXPECT_FALSE(fs::exists(s.output_file));
}

TEST(ImplicitCoupling, TheEnergyGuardStopsAnUnstableImplementation) {
  // The stiff disk on newmark-average (not L-stable: docs/coupling.md, "FEM implementations
  // and the stiff contact") pumps energy in under the implicit scheme as under serial-compliant
  // (stopped there at t = 2.8 ms); measured: stopped at t = 6.4 ms. galerkin-newmark runs.
  const Scene s =
      LoadScene(kSrc + "/scenes/validation_balanced.toml",
                {"coupling.scheme=\"implicit\"", "beam.implementation=\"newmark-average\"",
                 "run.duration=0.05", "output.file=\"" + Out("na") + "\""});
  try {
    RunImplicit(s, false);
    FAIL() << "the run went on";
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("energy guard: the coupled system gained"), std::string::npos) << m;
    EXPECT_NE(m.find("keep coupling.scheme = \"implicit\""), std::string::npos) << m;
  }
  const Scene ok = LoadScene(
      kSrc + "/scenes/validation_balanced.toml",
      {"coupling.scheme=\"implicit\"", "run.duration=0.05", "output.file=\"" + Out("gn") + "\""});
  EXPECT_EQ(RunImplicit(ok, false).windows, 500);
}

TEST(ImplicitCoupling, TheBusRefusesTheSchemeNamingTheProgramThatRunsIt) {
  const Scene s = LoadScene(kSrc + "/scenes/validation_soft.toml",
                            {"coupling.scheme=\"implicit\"", "output.file=\"" + Out("bus") + "\""});
  Bus bus("memq://");
  try {
    RunInProcess(&bus, s, false);
    FAIL() << "the bus ran it";
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("runs in one process, not on the bus: "
                                         "build/launch/gleb_implicit"),
              std::string::npos)
        << e.what();
  }
}

TEST(ImplicitCoupling, AnImplicitLayerIsBitwiseTheSameOnOneAndTwoThreads) {
  // The DEM's thread blocks move between windows (Rebalance) and with every rollback (Load puts
  // the saved blocks back): the numbers must not notice. layer_159, 40 us (20 windows of 5 DEM
  // steps).
  std::vector<std::vector<double>> w, y;
  for (int threads : {1, 2}) {
    const std::string f = Out("threads_" + std::to_string(threads));
    const Scene s =
        LoadScene(kSrc + "/scenes/layer_159.toml",
                  {"coupling.scheme=\"implicit\"", "coupling.tolerance=1e-4", "run.duration=4e-4",
                   "output.interval=4e-5", "dem.threads=" + std::to_string(threads),
                   "output.file=\"" + f + "\""});
    RunImplicit(s, false);
    auto h = h5::File::Open(f);
    w.push_back(h5::Read(h.id(), "/beam/w"));
    y.push_back(h5::Read(h.id(), "/dem/y"));
  }
  EXPECT_EQ(w[0], w[1]);
  EXPECT_EQ(y[0], y[1]);
}

TEST(ImplicitCoupling, ARolledBackWindowIsBitwiseTheFirstAttempt) {
  // The DEM's in-memory checkpoint: a window of the 159-disk layer against a beam path, rolled
  // back and computed again, gives bitwise the same step loads and disks.
  const Scene s =
      LoadScene(kSrc + "/scenes/layer_159.toml",
                {"coupling.scheme=\"implicit\"", "coupling.window=4e-6", "output.enabled=false"});
  dem::BeamGeometry g = dem::UniformBeamGeometry(s);
  dem::DemSystem d(s, g);
  dem::BeamKinematics b0{Eigen::VectorXd::Zero(2 * g.num_nodes()),
                         Eigen::VectorXd::Zero(2 * g.num_nodes())};
  d.PlaceInitial(b0);
  dem::BeamWindow bw;
  for (int j = 0; j < s.substeps; ++j) {  // a beam rising into the disks, 1 um and on at 1 mm/s
    dem::BeamKinematics k = b0;
    for (int i = 2; i < 2 * g.num_nodes() - 2; i += 2) k.u[i] = 1e-6 + 1e-3 * (j + 1) * s.dem.dt;
    for (int i = 2; i < 2 * g.num_nodes() - 2; i += 2) k.v[i] = 1e-3;
    bw.path.push_back(k);
  }
  // Three windows on the beam at rest (the disks settle onto it), then the rising one.
  const std::vector<dem::BeamKinematics> rest(s.substeps, b0);
  for (int w = 0; w < 3; ++w) d.Window(s.time(w), dem::BeamWindow{b0, false, {}, false, rest});
  ckpt::Writer wr(ckpt::InMemory{}, s, 3, "dem_node");
  d.Save(wr);
  const std::vector<char> bytes = wr.Release();
  const dem::WindowResult a = d.Window(s.time(3), bw);
  const std::vector<double> ya(d.y().begin(), d.y().end());
  ckpt::Reader rd(ckpt::InMemory{}, s, 3, "dem_node", bytes);
  d.Load(rd);
  rd.Done();
  const dem::WindowResult b = d.Window(s.time(3), bw);
  ASSERT_EQ(a.step_loads.size(), static_cast<size_t>(s.substeps));
  for (int j = 0; j < s.substeps; ++j) EXPECT_EQ(a.step_loads[j], b.step_loads[j]) << j;
  EXPECT_GT(a.step_loads.back().norm(), 0);
  EXPECT_EQ(ya, std::vector<double>(d.y().begin(), d.y().end()));
}

}  // namespace
}  // namespace gleb
