// The settled 2385-disk layer on the beam through the co-simulation (issue 3): momentum balance
// of the layer (beam and wall reactions against its weight) and the midspan deflection beside
// the closed form for the layer's weight as a uniform load.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/h5.hpp"
#include "common/scene.hpp"
#include "launch/inprocess.hpp"

namespace gleb {
namespace {

TEST(GranularLayer, Settled2385LayerOnTheBeamCarriesItsWeight) {
  std::string t = ReadTextFile(std::string(GLEB_SOURCE_DIR) + "/scenes/layer_2385_settle.toml");
  const std::string out =
      (std::filesystem::temp_directory_path() / ("gleb_layer_" + std::to_string(getpid()) + ".h5"))
          .string();
  t.replace(t.find("out/layer_2385_settle.h5"), 24, out);
  const Scene s = ParseScene(t, "layer_2385_settle.toml");
  {
    Bus bus("memq://");
    ASSERT_EQ(RunInProcess(&bus, s, false), 0);
  }
  auto f = h5::File::Open(out);
  std::vector<int64_t> d;
  const auto time = h5::Read(f.id(), "/dem/time");
  const auto imp = h5::Read(f.id(), "/dem/impulses", &d);
  const auto vy = h5::Read(f.id(), "/dem/vy");
  const auto w = h5::Read(f.id(), "/beam/w");
  const int n = static_cast<int>(s.dem.disks.size()), rows = static_cast<int>(time.size());
  double mass = 0;
  for (const auto& k : s.dem.disks) mass += k.density * M_PI * k.radius * k.radius * k.thickness;
  const double W = mass * s.gravity;
  // Averages over the last 20 ms from the impulses (exact time integrals, no sampling).
  const int a = rows - 1 - 100, b = rows - 1;
  const double T = time[b] - time[a];
  auto avg = [&](int col) { return -(imp[b * 7 + col] - imp[a * 7 + col]) / T; };
  const double beam = avg(6), walls = avg(1) + avg(3);
  double pa = 0, pb = 0;
  for (int i = 0; i < n; ++i) {
    const double m = s.dem.disks[i].density * M_PI * std::pow(s.dem.disks[i].radius, 2) *
                     s.dem.disks[i].thickness;
    pa += m * vy[a * n + i];
    pb += m * vy[b * n + i];
  }
  const double dpdt = (pb - pa) / T;
  std::printf(
      "layer weight %.6e N; over the last %.0f ms: beam %.6e N, walls %.6e N, "
      "(beam + walls) / W - 1 = %.3e, dP/dt / W = %.2e\n",
      W, 1e3 * T, beam, walls, (beam + walls) / W - 1, dpdt / W);
  // Issue 3: the sum of beam and wall reactions equals the layer's weight within 0.5 % once
  // settled (the remaining dP/dt is reported beside it).
  EXPECT_NEAR((beam + walls) / W, 1.0, 5e-3);
  // Midspan deflection beside the closed form q L^4 / (384 EI) for the layer's weight plus the
  // beam's own weight as uniform loads (arching moves load to the walls and the supports).
  const double L = s.beam.length,
               EI = s.beam.youngs_modulus * s.beam.depth * std::pow(s.beam.thickness, 3) / 12;
  const double qb = s.beam.density * s.beam.depth * s.beam.thickness * s.gravity;
  const double closed = (W / L + qb) * std::pow(L, 4) / (384 * EI);
  const int nodes = static_cast<int>(w.size() / rows);
  const double mid = -w[b * nodes + nodes / 2];
  std::printf(
      "midspan deflection %.4e m; uniform-load closed form %.4e m; ratio %.4f; walls "
      "carry %.2f %% of the weight\n",
      mid, closed, mid / closed, 100 * walls / W);
  EXPECT_GT(mid, 0.5 * closed);
  EXPECT_LT(mid, 1.2 * closed);
}

}  // namespace
}  // namespace gleb
