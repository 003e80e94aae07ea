// gleb_analyze on small HDF5 files written here: a synthetic beam motion of known frequency under
// the 159-disk Table 1 layer (mu = 2.37, SPEC §5), in text and JSON, and its one-line errors.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <string>
#include <vector>

#include "common/h5.hpp"

namespace {

// A copy of scenes/layer_159.toml (the test must not change when that scene is tuned).
const char* const kScene =
    R"(# Table 1 granular layer: 159 disks, hexagonal, on the clamped-clamped beam.
[run]
name = "layer_159"
duration = 1.5

[coupling]
scheme = "serial"
window = 2e-6
timeout_ms = 2000

[output]
file = "out/layer_159.h5"
interval = 1e-4

[beam]
length = 0.1
thickness = 2.5e-4
depth = 2.5e-4
elements = 50
density = 8575
youngs_modulus = 103e9
poisson_ratio = 0.34
gravity = true

[dem]
integrator = "gear5"
dt = 4e-7

[dem.contact]
normal = "hertz2d"
tangential = "mindlin"
rolling = "constant"
restitution = 0.6
friction = 0.3
rolling_friction = 0.03

[dem.walls]
left = true
right = true

[dem.layer]
packing = "hexagonal"
count = 159
radius = 0.625e-3
thickness = 2.5e-4
density = 2600
youngs_modulus = 1e9
poisson_ratio = 0.3
)";

constexpr int kNodes = 51;
constexpr double kDt = 1e-4, kL = 0.1;
constexpr double kF = 45.0;          // Hz: the synthetic resonance (not f0 / sqrt(1 + mu) = 48.53)
constexpr double kSag = -0.5e-3;     // m, static midspan deflection
constexpr double kAmp = 0.1e-3;      // m, midspan vibration amplitude at kF
constexpr double kTransient = 2e-3;  // m, a 20 Hz motion for t < 0.5 s only
constexpr double kTEnd = 1.5;

/// w(x, t) = phi(x) (kSag + kAmp sin(2 pi kF t) + [t < 0.5] kTransient sin(2 pi 20 t)),
/// phi = (1 - cos(2 pi x / L)) / 2, rows every kDt to kTEnd and, like the logger, one last state
/// off the output grid. `rows` < 0: all.
std::string WriteRun(const std::string& name, bool with_w = true, int rows = -1,
                     const char* scene = kScene) {
  const std::string path = ::testing::TempDir() + "gleb_analyze_" + name + ".h5";
  auto f = gleb::h5::File::Create(path);
  const hid_t id = f.id();
  gleb::h5::WriteAttr(id, "/", "scene_text", scene);
  gleb::h5::WriteAttr(id, "/", "scene_path", "scenes/layer_159.toml");
  gleb::h5::WriteAttr(id, "/", "run_id", "synthetic");
  gleb::h5::MakeGroups(id, "/beam");
  std::vector<double> x(kNodes), phi(kNodes), row(kNodes);
  for (int j = 0; j < kNodes; ++j) {
    x[j] = kL * j / (kNodes - 1);
    phi[j] = 0.5 * (1 - std::cos(2 * std::numbers::pi * x[j] / kL));
  }
  gleb::h5::WriteVector(id, "/beam/x", x);
  gleb::h5::Series time(id, "/beam/time", 0, "s");
  std::vector<gleb::h5::Series> w;
  if (with_w) w.emplace_back(id, "/beam/w", kNodes, "m");
  std::vector<double> ts;
  const int n = static_cast<int>(std::lround(kTEnd / kDt));
  for (int i = 0; i <= n; ++i) ts.push_back(i * kDt);
  ts.push_back(kTEnd + 0.4 * kDt);
  if (rows >= 0) ts.resize(rows);
  for (const double t : ts) {
    const double a = kSag + kAmp * std::sin(2 * std::numbers::pi * kF * t) +
                     (t < 0.5 ? kTransient * std::sin(2 * std::numbers::pi * 20 * t) : 0.0);
    for (int j = 0; j < kNodes; ++j) row[j] = phi[j] * a;
    time.Append(&t);
    if (with_w) w[0].Append(row.data());
  }
  return path;
}

struct Outcome {
  int rc;
  std::string out;
};

Outcome Analyze(const std::string& args) {
  const std::string cmd = std::string(GLEB_ANALYZE) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return {-1, "popen failed"};
  std::string out;
  char buf[4096];
  size_t k;
  while ((k = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, k);
  const int status = pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

/// The number after `key` in `text`; NaN if absent.
double After(const std::string& text, const std::string& key) {
  const auto pos = text.find(key);
  if (pos == std::string::npos) return std::nan("");
  return std::strtod(text.c_str() + pos + key.size(), nullptr);
}

// Bounds: over the analysed 1 s (t >= 0.5) the resolution is 1 / T = 1 Hz; the Hann/log-parabola
// bias at zero padding 8 is <= 2e-5 / T (spectrum_test), so the stated 0.02 / T = 0.02 Hz is ample.
// The mass ratio of Table 1 (SPEC §5) is given to 3 significant figures.
constexpr double kFreqBound = 0.02;
constexpr double kMuBound = 0.005;

TEST(GlebAnalyze, ReportsTheResonanceAndTheMassRatio) {
  const std::string path = WriteRun("ok");
  const Outcome r = Analyze(path + " --from 0.5");
  ASSERT_EQ(r.rc, 0) << r.out;
  std::printf("%s", r.out.c_str());
  EXPECT_NEAR(After(r.out, "mass ratio mu = "), 2.37, kMuBound) << r.out;
  EXPECT_NEAR(After(r.out, "f0 (beam alone, clamped-clamped closed form) = "), 89.06, 0.005);
  const double f_loaded = After(r.out, "f0 / sqrt(1 + mu) = ");
  EXPECT_NEAR(f_loaded, 48.5, 0.05);  // SPEC §7
  const double fp = After(r.out, "resonant (peak) frequency = ");
  EXPECT_NEAR(fp, kF, kFreqBound) << r.out;
  EXPECT_NEAR(After(r.out, "difference from f0 / sqrt(1 + mu): "), fp - f_loaded, 1e-3);
  EXPECT_NE(r.out.find("analysed interval: t in [0.5, 1.5] s, 10001 samples"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("left out"), std::string::npos) << r.out;  // the off-grid last state
  EXPECT_NE(r.out.find("hann window, zero padding 8 (n_fft 131072)"), std::string::npos);
  // Midspan (phi = 1): kSag -/+ kAmp, mean kSag, final sin(2 pi 45 1.5) = 0; printed to 1e-6 mm.
  EXPECT_NEAR(After(r.out, "interval: min "), 1e3 * (kSag - kAmp), 1e-4);
  EXPECT_NEAR(After(r.out, "mm, max "), 1e3 * (kSag + kAmp), 1e-4);
  EXPECT_NEAR(After(r.out, "mm, mean "), 1e3 * kSag, 1e-4);
  EXPECT_NEAR(After(r.out, "mm, final "), 1e3 * kSag, 1e-4);
}

TEST(GlebAnalyze, FitsADampedSineWhereTheSignalRings) {
  // From 0.5 s the synthetic motion is a steady 45 Hz sine: the fit finds it with no decay
  // (within 5 standard errors; the signal has no noise, so the errors are round-off small and
  // the absolute floors are the fit's own tolerance, damped_sine_test).
  const Outcome r = Analyze(WriteRun("fit") + " --from 0.5 --json");
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_NE(r.out.find("\"rings\": true"), std::string::npos) << r.out;
  EXPECT_NEAR(After(r.out, "\"damped_sine\": {\"rings\": true, \"frequency_hz\": "), kF, 1e-6);
  EXPECT_NEAR(After(r.out, "\"decay_rate\": "), 0.0, 1e-6);
  EXPECT_NEAR(After(r.out, "\"explained\": "), 1.0, 1e-9);
  // (Signals that do not ring, a chattering disk and creep: ringing_test.)
}

/// The one-disk validation scene's disk and beam (scenes/validation_balanced.toml, a copy).
const char* const kOneDisk = R"([run]
name = "one_disk"
duration = 1.5
[coupling]
scheme = "serial-compliant"
window = 2e-5
[output]
file = "out/one.h5"
interval = 1e-4
[beam]
length = 0.1
thickness = 2.5e-4
depth = 2.5e-4
elements = 50
density = 8575
youngs_modulus = 103e9
poisson_ratio = 0.34
gravity = true
[dem]
integrator = "gear5"
dt = 2e-5
[dem.contact]
normal = "hertz2d"
restitution = 0.6
[[dem.disks]]
x = 0.05
rest_on_beam = true
radius = 0.02
thickness = 2.5e-4
density = 1600
youngs_modulus = 70e9
poisson_ratio = 0.3
)";

TEST(GlebAnalyze, OneDiskIsComparedWithThePointMassNotTheMassLoadedBeam) {
  // Rayleigh's point mass at midspan: f = sqrt(192 E I / L^3 / (M + 13/35 m_beam)) / 2 pi with
  // M = 1600 pi 0.02^2 2.5e-4 = 5.0265e-4 kg, m_beam = 5.3594e-5 kg, I = 2.5e-4^4 / 12:
  // 17.665 Hz (docs/coupling.md's closed form for the validation disk: 17.6649 Hz).
  const Outcome r = Analyze(WriteRun("one_disk", true, -1, kOneDisk) + " --from 0.5");
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_NE(r.out.find("one disk: a point mass"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("f0 / sqrt(1 + mu) ="), std::string::npos) << r.out;
  EXPECT_NEAR(After(r.out, "less for heavier ones) = "), 17.6649, 1e-3) << r.out;
  EXPECT_NE(r.out.find("difference from the point-mass frequency"), std::string::npos) << r.out;
  const Outcome j = Analyze(WriteRun("one_disk_json", true, -1, kOneDisk) + " --json");
  EXPECT_NEAR(After(j.out, "\"point_mass_frequency_hz\": "), 17.6649, 1e-3) << j.out;
}

TEST(GlebAnalyze, FromSelectsTheInterval) {
  // From t = 0 the 20 Hz transient (20x the amplitude, a third of the record) dominates.
  const std::string path = WriteRun("from");
  const Outcome r = Analyze(path);
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_NE(r.out.find("analysed interval: t in [0, 1.5] s, 15001 samples"), std::string::npos)
      << r.out;
  EXPECT_NEAR(After(r.out, "resonant (peak) frequency = "), 20.0, 0.5) << r.out;
}

TEST(GlebAnalyze, PrintsOneJsonObject) {
  const std::string path = WriteRun("json");
  const Outcome r = Analyze(path + " --from 0.5 --json");
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_EQ(r.out.front(), '{');
  EXPECT_EQ(r.out.substr(r.out.size() - 2), "}\n");
  EXPECT_EQ(r.out.find('\n'), r.out.size() - 1);  // one line
  EXPECT_NEAR(After(r.out, "\"mass_ratio\": "), 2.37, kMuBound);
  EXPECT_NEAR(After(r.out, "\"peak_frequency_hz\": "), kF, kFreqBound);
  EXPECT_NEAR(After(r.out, "\"f_mass_loaded_hz\": "), 48.5, 0.05);
  EXPECT_EQ(After(r.out, "\"disks\": "), 159);
  EXPECT_EQ(After(r.out, "\"samples\": "), 10001);
  EXPECT_EQ(After(r.out, "\"interval_s\": ["), 0.5);
  EXPECT_NE(r.out.find("\"window\": \"hann\""), std::string::npos);
  EXPECT_NEAR(After(r.out, "\"min_mm\": "), 1e3 * (kSag - kAmp), 1e-6);
  // The rectangular window finds the same resonance.
  const Outcome rect = Analyze(path + " --from 0.5 --json --window rect --zero-padding 4");
  ASSERT_EQ(rect.rc, 0) << rect.out;
  EXPECT_NE(rect.out.find("\"window\": \"rect\""), std::string::npos);
  EXPECT_EQ(After(rect.out, "\"zero_padding\": "), 4);
  EXPECT_NEAR(After(rect.out, "\"peak_frequency_hz\": "), kF, kFreqBound);
}

/// A failed run prints one line starting with the program's name and exits non-zero.
void ExpectOneLineError(const Outcome& r, const std::string& what) {
  EXPECT_NE(r.rc, 0) << r.out;
  EXPECT_EQ(r.out.rfind("gleb_analyze: ", 0), 0u) << r.out;
  EXPECT_EQ(r.out.find('\n'), r.out.size() - 1) << r.out;
  EXPECT_NE(r.out.find(what), std::string::npos) << r.out;
}

TEST(GlebAnalyze, FailsWithOneClearLine) {
  ExpectOneLineError(Analyze(::testing::TempDir() + "gleb_analyze_does_not_exist.h5"),
                     "cannot open");
  ExpectOneLineError(Analyze(WriteRun("no_w", false)), "missing dataset /beam/w");
  ExpectOneLineError(Analyze(WriteRun("short", true, 6)), "too few samples");
  ExpectOneLineError(Analyze(WriteRun("late", true) + " --from 1.4996"), "too few samples");
  const Outcome bad = Analyze(WriteRun("badwin") + " --window hamming");
  EXPECT_NE(bad.rc, 0) << bad.out;
}

}  // namespace
