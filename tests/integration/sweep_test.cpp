// A stepped-sine sweep end to end (scenes/sweep_beam.toml, docs/forced.md): the bare clamped
// beam driven at midspan through its first mode by fem_node (phase-continuous dwells, each
// from the last one's state), recorded by the logger, analysed by gleb_sweep; each dwell's
// steady amplitude and phase against the frequency response of the same FEM. The time-stepped
// (average-acceleration) beam answers a sampled harmonic load exactly as the continuous FEM
// answers at the warped frequency W = (2 / dt) tan(w dt / 2), so that is the reference (to the
// detector's tolerance, 1e-4: stated 1e-3); the warping itself is printed.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Dense>
#include <complex>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>

#include "common/h5.hpp"
#include "common/scene.hpp"
#include "fem_node/beam.hpp"
#include "launch/inprocess.hpp"
#include "tests/reference/point_mass_modal.hpp"

namespace gleb {
namespace {

const std::string kSrc = GLEB_SOURCE_DIR;

TEST(Sweep, EachDwellsSteadyResponseIsTheFemsFrequencyResponse) {
  const std::string dir =
      (std::filesystem::temp_directory_path() / ("gleb_sweep_" + std::to_string(getpid())))
          .string();
  std::filesystem::create_directories(dir);
  const std::string h5 = dir + "/sweep.h5", js = dir + "/sweep.json";
  const Scene s = LoadScene(kSrc + "/scenes/sweep_beam.toml", {"output.file=\"" + h5 + "\""});
  {
    Bus bus("memq://");
    ASSERT_EQ(RunInProcess(&bus, s, false), 0);
  }
  const std::string cmd = std::string(GLEB_SWEEP) + " " + h5 +
                          " --signal midspan --tolerance 1e-4 --json " + js + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  ASSERT_EQ(pclose(p), 0) << out;
  std::printf("%s", out.c_str());
  // The JSON rows: frequency, amplitude, phase_lag, steady.
  std::ifstream in(js);
  const std::string j((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::regex row(
      "\"frequency\": ([-0-9.e+]+), \"amplitude\": ([-0-9.e+]+), \"phase_lag\": ([-0-9.e+]+), "
      "\"steady\": (true|false)");
  // The same FEM: the scene's beam.
  fem::BeamParams bp;
  bp.length = s.beam.length, bp.thickness = s.beam.thickness, bp.depth = s.beam.depth;
  bp.density = s.beam.density, bp.youngs_modulus = s.beam.youngs_modulus;
  bp.poisson_ratio = s.beam.poisson_ratio, bp.elements = s.beam.elements;
  bp.rayleigh_alpha = s.beam.rayleigh_alpha, bp.rayleigh_beta = s.beam.rayleigh_beta;
  const fem::BeamModel b(bp);
  const Eigen::VectorXd F = b.ToFree(b.PointLoad(s.beam.loads[0].x, 1e-3));
  int mid = -1;
  for (size_t i = 0; i < b.free_dofs().size(); ++i)
    if (b.free_dofs()[i] == 2 * (bp.elements / 2)) mid = static_cast<int>(i);
  ASSERT_GE(mid, 0);
  const auto H = [&](double w) {
    using C = std::complex<double>;
    const Eigen::MatrixXcd D =
        b.K().cast<C>() - w * w * b.M().cast<C>() + C(0, w) * b.C().cast<C>();
    return D.partialPivLu().solve(F.cast<C>())[mid];
  };
  int rows = 0;
  double peak_f = 0, peak_a = 0;
  for (std::sregex_iterator it(j.begin(), j.end(), row), end; it != end; ++it, ++rows) {
    const double f = std::stod((*it)[1]), a = std::stod((*it)[2]), lag = std::stod((*it)[3]);
    EXPECT_EQ((*it)[4], "true") << f << " Hz not steady";
    const double w = 2 * M_PI * f, W = 2 / s.window * std::tan(w * s.window / 2);
    const std::complex<double> h = H(W), hc = H(w);
    const double ea = std::fabs(a / std::abs(h) - 1);
    const double ep = std::fabs(std::remainder(lag + std::arg(h), 2 * M_PI));
    std::printf(
        "%6.1f Hz: amplitude %.6e m, FEM %.6e (error %.1e; at w itself %.6e, %+.1e), "
        "lag %.5f rad, FEM %.5f (error %.1e)\n",
        f, a, std::abs(h), ea, std::abs(hc), std::abs(hc) / std::abs(h) - 1, lag, -std::arg(h), ep);
    EXPECT_LT(ea, 1e-3) << f;
    EXPECT_LT(ep, 1e-3) << f;
    if (a > peak_a) peak_a = a, peak_f = f;
  }
  EXPECT_EQ(rows, 7);
  // The peak at the dwell nearest the first natural frequency (89.0 Hz).
  EXPECT_EQ(peak_f, 90.0);
  std::filesystem::remove_all(dir);
}

TEST(Sweep, ADriveTheWindowCannotResolveIsRefusedNamingBoth) {
  try {
    LoadScene(kSrc + "/scenes/sweep_beam.toml",
              {"coupling.window=5e-4", "output.interval=5e-4", "run.duration=4.73"});
    FAIL() << "accepted";
  } catch (const SceneError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("sweep_frequencies' holds 105 Hz"), std::string::npos) << m;
    EXPECT_NE(m.find("coupling.window = 0.0005 s"), std::string::npos) << m;
  }
  try {
    LoadScene(kSrc + "/scenes/sweep_beam.toml", {"run.duration=4"});
    FAIL() << "accepted";
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("longer than run.duration"), std::string::npos)
        << e.what();
  }
}

// Support motion (docs/forced.md, "Support motion"): the stiff validation disk on the clamped
// beam, the midspan force replaced by the supports' vertical acceleration a(t) = A(t)
// sin(2 pi 10 t), A ramping 0 -> 3 m/s^2 over 0.1 s (below g: the disk stays on the beam). In
// the supports' frame the beam and the disk feel gravity g + a(t): the independent point-mass
// modal solution under that gravity and the scene's constant midspan force W (the weight, so
// that the system starts at rest) is the reference (tests/reference). Measured: 0.029 % of
// the peak-to-peak at n = 1 DEM step per window (bound 0.05 %), then first order in n in the
// multi-rate compliant window: 0.27 / 0.97 / 2.1 % at n = 2 / 5 / 10.
double SupportDriveError(int n_steps_per_window) {
  std::string t = ReadTextFile(kSrc + "/scenes/validation_balanced.toml");
  // The midspan force keeps only its constant part, the system's weight W (the start at rest
  // on the straight beam); the supports' acceleration is the drive.
  const size_t a = t.find("envelope = [[0.0, 0.0], [0.5, 0.02465]]");
  t.replace(a, t.find("frequency = 5.0") + 15 - a,
            "\n[[beam.loads]]\ntype = \"support\"\nenvelope = [[0.0, 0.0], [0.1, 3.0]]\n"
            "frequency = 10.0");
  t = ReplaceLine(t, "duration = 1.0", "duration = 0.3");
  t = ReplaceLine(t, "window = 1e-4", "window = " + std::to_string(2e-5 * n_steps_per_window));
  const std::string h5 =
      (std::filesystem::temp_directory_path() / ("gleb_support_" + std::to_string(getpid()) + "_" +
                                                 std::to_string(n_steps_per_window) + ".h5"))
          .string();
  t = ReplaceLine(t, "file = \"out/validation_balanced.h5\"", "file = \"" + h5 + "\"");
  const Scene s = ParseScene(t, "support_drive.toml");
  EXPECT_NE(s.beam.support(), nullptr);
  {
    Bus bus("memq://");
    EXPECT_EQ(RunInProcess(&bus, s, false), 0);
  }
  auto f = h5::File::Open(h5);
  const std::vector<double> tt = h5::Read(f.id(), "/dem/time");
  const std::vector<double> y = h5::Read(f.id(), "/dem/y");
  reference::PointMassBeamParams p;
  p.point_mass = 1600 * M_PI * 0.02 * 0.02 * 2.5e-4;
  p.modes = 16;
  const auto g = [](double x) {
    return 9.81 + 3.0 * std::min(x / 0.1, 1.0) * std::sin(2 * M_PI * 10 * x);
  };
  const std::vector<double> ref = reference::SimulateMidspan(
      p, [](double) { return 5.4568e-3; }, tt.back(), 1e-5, tt, std::nullopt, g);
  double lo = 1e300, hi = -1e300, err = 0;
  for (size_t i = 0; i < tt.size(); ++i) {
    lo = std::min(lo, ref[i]);
    hi = std::max(hi, ref[i]);
    err = std::max(err, std::fabs((y[i] - y[0]) - ref[i]));
  }
  std::filesystem::remove(h5);
  return err / (hi - lo);
}

TEST(SupportMotion, TheDiskOnTheBeamFollowsThePointMassSolutionInTheSupportsFrame) {
  const double e1 = SupportDriveError(1), e2 = SupportDriveError(2), e5 = SupportDriveError(5);
  std::printf(
      "support drive vs the point-mass solution, %% of the peak-to-peak: %.4f (n = 1), "
      "%.4f (n = 2), %.4f (n = 5)\n",
      100 * e1, 100 * e2, 100 * e5);
  EXPECT_LT(e1, 5e-4);
  // The multi-rate compliant window (n > 1) is first order in n (docs/forced.md, "Support
  // motion": 0.27 / 0.97 / 2.1 % at n = 2 / 5 / 10).
  EXPECT_LT(e1, e2);
  EXPECT_LT(e2, e5);
  EXPECT_LT(e5, 1.5e-2);
}

TEST(SupportMotion, IsADriveNotAnInitialLoadAndComesOnce) {
  std::string t = ReadTextFile(kSrc + "/scenes/sweep_beam.toml");
  const std::string drive =
      "[[beam.loads]]\ntype = \"support\"\nenvelope = [[0.0, 1.0]]\nfrequency = 50.0\n";
  for (const auto& [text, expect] : std::vector<std::pair<std::string, std::string>>{
           {t + drive + drive, "a second type = \"support\" load"},
           {t + "[[beam.initial_loads]]\ntype = \"support\"\noffset = 1.0\n",
            "is a drive, not an initial load"}}) {
    try {
      ParseScene(text, "bad.toml");
      ADD_FAILURE() << "accepted: " << expect;
    } catch (const SceneError& e) {
      EXPECT_NE(std::string(e.what()).find(expect), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("bad.toml:"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace gleb
