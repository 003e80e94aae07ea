// Exact restart (docs/checkpoint.md) as a user meets it: a run over udpm (launch/run_scene.sh)
// is killed between two checkpoints, `run_scene.sh --resume` continues it, and its HDF5 file
// is bitwise the uninterrupted run's: every dataset and every attribute but run_id (one per
// launch) and resumed_at_step. The uninterrupted run is of the same scene file in another
// directory (so scene_text, scene_path and scene_hash agree too).
#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <thread>

#include "common/h5.hpp"
#include "common/scene.hpp"
#include "tests/faults/fault_util.hpp"

namespace gleb {
namespace {

using namespace faults;  // NOLINT
using Clock = std::chrono::steady_clock;

struct Case {
  std::string shipped, victim, signal;
  std::vector<std::pair<std::string, std::string>> edits;
  int64_t kill_after;  ///< kill once this checkpoint is complete
};

void RunCase(const Case& c) {
  static int count = 0;
  const std::string name = "rs" + std::to_string(++count) + "_" + std::to_string(getpid());
  const fs::path root = fs::temp_directory_path() / name;
  fs::remove_all(root);
  const fs::path ref = root / "ref", run = root / "run";
  WriteScene(ref, c.shipped, name, c.edits);
  WriteScene(run, c.shipped, name, c.edits);
  const ShellRun r0 = Shell(Launch(ref, "", name));
  ASSERT_EQ(r0.rc, 0) << r0.out;
  EXPECT_FALSE(fs::exists(ref / "out" / (name + ".ckpt"))) << "a complete run keeps none";

  // The run, killed once checkpoint kill_after is complete.
  ShellRun r1{};
  std::thread t([&] { r1 = Shell(Launch(run, "", name)); });
  const fs::path ck = run / "out" / (name + ".ckpt") / ("step_" + std::to_string(c.kill_after));
  const auto deadline = Clock::now() + std::chrono::seconds(60);
  while (Clock::now() < deadline &&
         !(fs::exists(ck / "dem_node.ckpt") && fs::exists(ck / "fem_node.ckpt") &&
           fs::exists(ck / "logger_node.ckpt")))
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  // (The launcher: bash running run_scene.sh, not the shell popen started it from.)
  const std::string who =
      c.victim == "launcher" ? "^bash .*/run_scene.sh .*" : "[/]" + c.victim + " --scene ";
  const auto t_kill = Clock::now();
  Shell("pkill -" + c.signal + " -f '" + who + name + ".toml'");
  t.join();
  const double exit_s = std::chrono::duration<double>(Clock::now() - t_kill).count();
  std::printf("%s: %s sent SIG%s after checkpoint %lld: the run ended in %.2f s, exit %d\n",
              c.shipped.c_str(), c.victim.c_str(), c.signal.c_str(),
              static_cast<long long>(c.kill_after), exit_s, r1.rc);
  // The launcher names a killed node and exits 1; interrupted itself, 130.
  ASSERT_EQ(r1.rc, c.victim == "launcher" ? 130 : 1) << r1.out;
  if (c.victim != "launcher") {
    EXPECT_NE(r1.out.find("FAILED: " + c.victim), std::string::npos) << r1.out;
  }
  EXPECT_LT(exit_s, 2.0);
  EXPECT_FALSE(fs::exists(run / "out" / (name + ".h5")));
  const std::string partial = (run / "out" / (name + ".partial.h5")).string();
  ASSERT_TRUE(fs::exists(partial));
  {
    auto f = h5::File::Open(partial);
    EXPECT_EQ(h5::ReadAttrDouble(f.id(), "/", "complete"), 0.0);
  }

  const ShellRun r2 = Shell(Launch(run, "--resume", name));
  ASSERT_EQ(r2.rc, 0) << r2.out;
  const size_t at = r2.out.find("resuming at step ");
  ASSERT_NE(at, std::string::npos) << r2.out;
  EXPECT_GE(std::stoll(r2.out.substr(at + 17)), c.kill_after);
  EXPECT_FALSE(fs::exists(run / "out" / (name + ".ckpt")));

  auto a = Contents((ref / "out" / (name + ".h5")).string());
  auto b = Contents((run / "out" / (name + ".h5")).string());
  EXPECT_NE(a["/@run_id"], b["/@run_id"]);
  EXPECT_EQ(b.count("/@resumed_at_step"), 1u);
  for (auto* m : {&a, &b}) m->erase("/@run_id"), m->erase("/@resumed_at_step");
  EXPECT_GT(a.size(), 40u);
  EXPECT_GT(a["/beam/w"].size(), 80000u);
  for (const auto& [k, v] : a) {
    ASSERT_TRUE(b.count(k)) << k << " missing from the resumed run's file";
    EXPECT_TRUE(v == b[k]) << k << " differs";
  }
  EXPECT_EQ(a.size(), b.size());
  fs::remove_all(root);
}

TEST(Restart, ValidationSceneKilledDemNodeResumesBitwise) {
  RunCase({"validation_balanced",
           "dem_node",
           "KILL",
           {{"interval = 2e-4", "interval = 2e-4\ncheckpoint_interval = 0.1"}},
           3000});
}

TEST(Restart, LayerOnTwoThreadsWithSnapshotsKilledLoggerResumesBitwise) {
  RunCase({"layer_159",
           "logger_node",
           "KILL",
           {{"interval = 1e-4",
             "interval = 1e-4\ncheckpoint_interval = 0.003\nsnapshot_interval = 0.002\n"
             "disk_interval = 5e-4"},
            {"dt = 4e-7", "dt = 4e-7\nthreads = 2"}},
           3000});
}

TEST(Restart, ValidationSceneStoppedByCtrlCResumesBitwise) {
  RunCase({"validation_balanced",
           "launcher",
           "INT",
           {{"interval = 2e-4", "interval = 2e-4\ncheckpoint_interval = 0.1"}},
           5000});
}

}  // namespace
}  // namespace gleb
