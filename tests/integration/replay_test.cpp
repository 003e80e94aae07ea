// Replay (issue 5): a run recorded as an LCM log gives, offline, an HDF5 file identical in every
// dataset to the live logger's; replayed through the bus into a live logger, lost states are
// reported as gaps, not hidden.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "common/h5.hpp"
#include "common/scene.hpp"
#include "launch/inprocess.hpp"
#include "logger_node/logger.hpp"

namespace gleb {
namespace {

namespace fs = std::filesystem;

/// Every dataset of a file (doubles or ints read as doubles), by path, groups walked.
void Walk(hid_t f, const std::string& g, std::map<std::string, std::vector<double>>* out) {
  H5G_info_t info;
  if (H5Gget_info_by_name(f, g.c_str(), &info, H5P_DEFAULT) < 0) return;
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    char name[256];
    H5Lget_name_by_idx(f, g.c_str(), H5_INDEX_NAME, H5_ITER_INC, i, name, sizeof name, H5P_DEFAULT);
    const std::string p = (g == "/" ? "" : g) + "/" + name;
    H5O_info_t oi;
    H5Oget_info_by_name(f, p.c_str(), &oi, H5P_DEFAULT);
    if (oi.type == H5O_TYPE_GROUP) {
      Walk(f, p, out);
    } else {
      hid_t ds = H5Dopen2(f, p.c_str(), H5P_DEFAULT);
      hid_t sp = H5Dget_space(ds);
      std::vector<double> v(static_cast<size_t>(H5Sget_simple_extent_npoints(sp)));
      if (!v.empty()) H5Dread(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
      H5Sclose(sp);
      H5Dclose(ds);
      (*out)[p] = std::move(v);
    }
  }
}

std::map<std::string, std::vector<double>> All(const std::string& path) {
  auto f = h5::File::Open(path);
  std::map<std::string, std::vector<double>> m;
  Walk(f.id(), "/", &m);
  return m;
}

struct Paths {
  std::string dir, scene, h5, log;
};

Paths Recorded() {
  Paths p;
  p.dir = (fs::temp_directory_path() / ("gleb_replay_" + std::to_string(getpid()))).string();
  fs::create_directories(p.dir);
  p.h5 = p.dir + "/live.h5";
  p.log = p.dir + "/run.lcmlog";
  std::string t = ReadTextFile(std::string(GLEB_SOURCE_DIR) + "/scenes/layer_159.toml");
  t.replace(t.find("duration = 0.02"), 15, "duration = 0.004");
  t.replace(t.find("file = \"out/layer_159.h5\""), 25,
            "file = \"" + p.h5 + "\"\nlcm_log = \"" + p.log +
                "\"\nsnapshot_times = [0.0, 0.002, 0.004]\nsnapshot_interval = 1e-3");
  p.scene = p.dir + "/scene.toml";
  std::ofstream(p.scene) << t;
  Bus bus("memq://");
  EXPECT_EQ(RunInProcess(&bus, LoadScene(p.scene), false), 0);
  return p;
}

TEST(Replay, OfflineReplayOfTheLogIsIdenticalToTheLiveFile) {
  const Paths p = Recorded();
  Scene s = LoadScene(p.scene);
  s.output_file = p.dir + "/replayed.h5";
  s.lcm_log.clear();
  ASSERT_EQ(logger::ReplayLog(p.log, s), 0);
  const auto a = All(p.h5), b = All(s.output_file);
  int chains = 0;
  for (const auto& [k, v] : a) chains += k.rfind("/chains/", 0) == 0;
  std::printf("%zu datasets (%d in force-chain snapshots) compared\n", a.size(), chains);
  EXPECT_GT(chains, 40);  // 5 snapshots x 10 datasets
  ASSERT_EQ(a.size(), b.size());
  for (const auto& [k, v] : a) {
    ASSERT_TRUE(b.count(k)) << k;
    EXPECT_TRUE(v == b.at(k)) << k << " differs";
  }
}

TEST(Replay, ThroughTheBusIntoALiveLoggerReportsGapsInsteadOfHidingThem) {
  const Paths p = Recorded();
  std::string t = ReadTextFile(p.scene);
  t.replace(t.find("timeout_ms = 2000"), 17, "timeout_ms = 100");  // short heartbeat
  t.replace(t.find("lcm_log = \"" + p.log + "\"\n"), p.log.size() + 12, "");
  const auto live = All(p.h5);
  // lcm-logplayer into a live logger_node over udpm in a private network namespace (the
  // logger starts first: the player does not wait), at recorded speed and unpaced (-s 0,
  // which loses messages: LCM_NOTES).
  for (const char* speed : {"1", "0"}) {
    const std::string bus_h5 = p.dir + "/bus_" + speed + ".h5";
    std::string ts = t;
    ts.replace(ts.find(p.h5), p.h5.size(), bus_h5);
    const std::string sc = p.dir + "/bus_" + speed + ".toml";
    std::ofstream(sc) << ts;
    const std::string url = "udpm://239.255.76.67:7667?ttl=0";
    const std::string cmd =
        "unshare -n bash -c 'ip link set lo up && ip route add 224.0.0.0/4 dev lo && (" +
        std::string(GLEB_BUILD_DIR) + "/logger_node/logger_node --scene " + sc + " --url \"" + url +
        "\" & sleep 1; lcm-logplayer -s " + speed + " -l \"" + url + "\" " + p.log +
        " >/dev/null; wait)' 2>&1";
    FILE* f = popen(cmd.c_str(), "r");
    char buf[4096];
    std::string out;
    while (size_t n = fread(buf, 1, sizeof buf, f)) out.append(buf, n);
    pclose(f);
    // A replay that lost the STOP ends by the heartbeat: its file stays under the partial
    // name (docs/hdf5_layout.md), marked incomplete.
    if (!fs::exists(bus_h5) && fs::exists(PartialOutputPath(bus_h5)))
      fs::rename(PartialOutputPath(bus_h5), bus_h5);
    const auto bus = All(bus_h5);
    const std::vector<double> gaps =
        bus.count("/gaps/step") ? bus.at("/gaps/step") : std::vector<double>{};
    auto fh = h5::File::Open(bus_h5);
    const double complete = h5::ReadAttrDouble(fh.id(), "/", "complete");
    const size_t rows_live = live.at("/beam/time").size(), rows_bus = bus.at("/beam/time").size();
    std::printf("bus replay at speed %s: %zu of %zu states, %zu gaps, complete = %g\n", speed,
                rows_bus, rows_live, gaps.size(), complete);
    if (complete == 1.0) {  // nothing lost: the same file
      EXPECT_TRUE(gaps.empty());
      for (const auto& [k, v] : live) EXPECT_TRUE(v == bus.at(k)) << k;
    } else if (out.find("vanished") == std::string::npos) {
      // STOP arrived: every state of the run is in the file or listed as a gap.
      EXPECT_EQ(rows_bus + gaps.size(), rows_live) << out;
    } else {  // STOP lost: the states up to the last one that arrived
      EXPECT_LE(rows_bus + gaps.size(), rows_live) << out;
      EXPECT_GT(rows_bus, 0u);
    }
  }
}

TEST(Replay, RecordedContactLoadsDriveAnotherFemImplementationOffline) {
  // The soft validation disk for 0.1 s, recorded with the logger's own LCM log; the log then
  // stands in for the DEM node (tools/fem_replay.cpp). The same implementation reproduces the
  // live beam bitwise; newmark-average on the same loads differs by its integration error
  // (first- against second-order scheme at window 2e-5 s: measured 0.13 % of the midspan's
  // peak-to-peak; asserted 1 %).
  const fs::path dir = fs::temp_directory_path() / ("gleb_femreplay_" + std::to_string(getpid()));
  fs::create_directories(dir);
  std::string t = ReadTextFile(std::string(GLEB_SOURCE_DIR) + "/scenes/validation_soft.toml");
  t.replace(t.find("duration = 1.0"), 14, "duration = 0.1");
  const std::string live = (dir / "live.h5").string(), log = (dir / "run.lcmlog").string();
  t.replace(t.find("file = \"out/validation_soft.h5\""), 31,
            "file = \"" + live + "\"\nlcm_log = \"" + log + "\"");
  const std::string sc = (dir / "soft.toml").string();
  std::ofstream(sc) << t;
  {
    Bus bus("memq://");
    ASSERT_EQ(RunInProcess(&bus, LoadScene(sc), false), 0);
  }
  const std::string tool = std::string(GLEB_BUILD_DIR) + "/tools/gleb_fem_replay";
  const std::string same = (dir / "same.h5").string(), na = (dir / "na.h5").string();
  ASSERT_EQ(std::system(
                (tool + " " + log + " --scene " + sc + " --out " + same + " 2>/dev/null").c_str()),
            0);
  ASSERT_EQ(std::system((tool + " " + log + " --scene " + sc +
                         " --implementation newmark-average --out " + na + " 2>/dev/null")
                            .c_str()),
            0);
  const auto a = All(live), b = All(same), c = All(na);
  for (const char* k : {"/beam/w", "/beam/theta", "/beam/w_dot", "/dem/y"})
    EXPECT_TRUE(a.at(k) == b.at(k)) << k;
  double lo = 1e9, hi = -1e9, err = 0;
  const auto& w = a.at("/beam/w");
  const auto& wn = c.at("/beam/w");
  for (size_t i = 25; i < w.size(); i += 51) {
    lo = std::min(lo, w[i]);
    hi = std::max(hi, w[i]);
    err = std::max(err, std::fabs(w[i] - wn[i]));
  }
  std::printf("newmark-average on the recorded loads: %.3f %% of the midspan peak-to-peak\n",
              100 * err / (hi - lo));
  EXPECT_LT(err, 0.01 * (hi - lo));
  EXPECT_GT(err, 0.0);  // a different scheme: not the same numbers
}

}  // namespace
}  // namespace gleb
