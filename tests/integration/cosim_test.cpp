// The co-simulation end to end: the validation scenes as separate processes over udpm in a
// private network namespace (launch/run_scene.sh) and in one process over memq://, against an
// independent reference (tests/reference: rigid point mass at midspan, modal superposition).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <gleb/beam_state_t.hpp>
#include <gleb/step_cmd_t.hpp>
#include <map>
#include <sstream>
#include <thread>

#include "common/h5.hpp"
#include "common/scene.hpp"
#include "launch/inprocess.hpp"
#include "tests/reference/point_mass_modal.hpp"

namespace gleb {
namespace {

namespace fs = std::filesystem;
const std::string kSrc = GLEB_SOURCE_DIR, kBuild = GLEB_BUILD_DIR;

std::string Replace(std::string s, const std::string& a, const std::string& b) {
  const size_t p = s.find(a);
  if (p == std::string::npos) throw std::runtime_error("no '" + a + "' in scene");
  return s.replace(p, a.size(), b);
}

/// A copy of a shipped scene writing to a fresh file under the test's temp dir.
std::string SceneCopy(const std::string& name, const std::string& tag,
                      const std::vector<std::pair<std::string, std::string>>& edits = {}) {
  const fs::path dir = fs::temp_directory_path() / ("gleb_test_" + std::to_string(getpid()));
  fs::create_directories(dir);
  std::string t = ReadTextFile(kSrc + "/scenes/" + name + ".toml");
  t = Replace(t, "file = \"out/" + name + ".h5\"",
              "file = \"" + (dir / (tag + ".h5")).string() + "\"");
  t = Replace(t, "name = \"" + name + "\"", "name = \"" + tag + "\"");
  for (const auto& [a, b] : edits) t = Replace(t, a, b);
  const std::string p = (dir / (tag + ".toml")).string();
  std::ofstream(p) << t;
  return p;
}

struct ShellRun {
  int rc;
  std::string out;  // stdout + stderr
  double seconds;
};

ShellRun Shell(const std::string& cmd) {
  const auto t0 = std::chrono::steady_clock::now();
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  std::string out;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  const int st = pclose(p);
  return {WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st), out,
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()};
}

std::string Launch() { return kSrc + "/launch/run_scene.sh --quiet --build " + kBuild + " "; }

/// All datasets of a file, by path.
std::map<std::string, std::vector<double>> Datasets(const std::string& path) {
  auto f = h5::File::Open(path);
  std::map<std::string, std::vector<double>> out;
  for (const char* d : {"/beam/time",       "/beam/step",   "/beam/w",
                        "/beam/theta",      "/beam/w_dot",  "/beam/theta_dot",
                        "/beam/x",          "/dem/time",    "/dem/x",
                        "/dem/y",           "/dem/phi",     "/dem/vx",
                        "/dem/vy",          "/dem/omega",   "/dem/num_beam_contacts",
                        "/dem/max_overlap", "/events/time", "/events/kind",
                        "/events/disk",     "/gaps/step"})
    if (h5::Exists(f.id(), d)) out[d] = h5::Read(f.id(), d);
  for (const char* d : {"/beam/kinetic_energy", "/beam/potential_energy", "/beam/load_work"})
    if (h5::Exists(f.id(), d)) out[d] = h5::Read(f.id(), d);
  return out;
}

std::vector<double> DiskY(const std::string& path, std::vector<double>* t) {
  auto f = h5::File::Open(path);
  *t = h5::Read(f.id(), "/dem/time");
  return h5::Read(f.id(), "/dem/y");  // one disk: one column
}

double Attr(const std::string& path, const char* name) {
  auto f = h5::File::Open(path);
  return h5::ReadAttrDouble(f.id(), "/", name);
}

/// Frequency from upward mean crossings (linear interpolation between samples).
double CrossingFrequency(const std::vector<double>& t, const std::vector<double>& y) {
  double mean = 0;
  for (double v : y) mean += v;
  mean /= y.size();
  double first = -1, last = -1;
  int cycles = 0;
  for (size_t i = 1; i < y.size(); ++i) {
    const double a = y[i - 1] - mean, b = y[i] - mean;
    if (a < 0 && b >= 0) {
      const double tc = t[i - 1] + (t[i] - t[i - 1]) * (-a) / (b - a);
      if (first < 0)
        first = tc;
      else
        ++cycles;
      last = tc;
    }
  }
  return cycles / (last - first);
}

TEST(CoSimulation, BalancedSceneMultiProcessMatchesPointMassReferenceAndInProcessBitwise) {
  const std::string mp = SceneCopy("validation_balanced", "balanced_mp");
  ShellRun r = Shell(Launch() + mp);
  ASSERT_EQ(r.rc, 0) << r.out;
  std::printf("multi-process (udpm, netns) wall time %.2f s\n", r.seconds);
  const std::string h5mp = LoadScene(mp).output_file;
  EXPECT_EQ(Attr(h5mp, "complete"), 1.0);

  // Independent reference: rigid point mass at midspan, 16 symmetric modes (the modal series
  // is converged to ~1e-5 of the peak-to-peak there, tests/reference).
  const Scene s = LoadScene(mp);
  std::vector<double> t, y;
  y = DiskY(h5mp, &t);
  reference::PointMassBeamParams p;
  p.point_mass = 1600 * M_PI * 0.02 * 0.02 * 2.5e-4;
  p.modes = 16;
  const double W = s.beam.loads[0].offset;
  auto F = [W](double tt) {
    const double A = 0.02465 * std::min(tt / 0.5, 1.0);
    return W + A * std::sin(2 * M_PI * 5 * tt);
  };
  const std::vector<double> ref = reference::SimulateMidspan(p, F, 1.0, 1e-5, t);
  double lo = 1e9, hi = -1e9, err = 0;
  for (size_t i = 0; i < t.size(); ++i) {
    lo = std::min(lo, ref[i]);
    hi = std::max(hi, ref[i]);
    err = std::max(err, std::fabs((y[i] - y[0]) - ref[i]));
  }
  std::printf("balanced: reference peak-to-peak %.4e m, max |disk - reference| %.3e m = %.4f %%\n",
              hi - lo, err, 100 * err / (hi - lo));
  // Issue 2: within 1 % of the peak-to-peak. Measured ~0.03 % with window 2e-5 s; the error
  // is first order in the window (Galerkin–Newmark), see tests/fem.
  EXPECT_LT(err, 0.01 * (hi - lo));

  // The same scene in one process on memq:// gives bitwise the same file contents.
  const std::string ip = SceneCopy("validation_balanced", "balanced_ip");
  {
    Bus bus("memq://");
    const auto t0 = std::chrono::steady_clock::now();
    ASSERT_EQ(RunInProcess(&bus, LoadScene(ip), false), 0);
    std::printf("in-process (memq) wall time %.2f s\n",
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  auto a = Datasets(h5mp), b = Datasets(LoadScene(ip).output_file);
  ASSERT_EQ(a.size(), b.size());
  for (const auto& [k, v] : a) EXPECT_TRUE(v == b[k]) << k << " differs";
}

TEST(CoSimulation, FreeVibrationOscillatesAtTheEffectiveMassFrequency) {
  const std::string sc = SceneCopy("free_vibration", "free_vib");
  Bus bus("memq://");
  ASSERT_EQ(RunInProcess(&bus, LoadScene(sc), false), 0);
  const std::string h5 = LoadScene(sc).output_file;
  std::vector<double> t, y = DiskY(h5, &t);
  const double f = CrossingFrequency(t, y);
  // Closed form: k = 192 EI / L^3 at midspan, mass = disk + 13/35 of the beam (SPEC §7 beam).
  const double EI = 103e9 * 2.5e-4 * std::pow(2.5e-4, 3) / 12;
  const double mb = 8575 * 0.1 * 2.5e-4 * 2.5e-4, md = 1600 * M_PI * 0.02 * 0.02 * 2.5e-4;
  const double f0 = std::sqrt(192 * EI / 1e-3 / (md + 13.0 / 35.0 * mb)) / (2 * M_PI);
  std::printf("free vibration: %.4f Hz, closed form %.4f Hz (%.3f %%)\n", f, f0,
              100 * (f / f0 - 1));
  EXPECT_NEAR(f / f0, 1.0, 0.005);  // issue 2: 0.5 %
  EXPECT_LT(Attr(h5, "first_liftoff_time"), 0.0) << "the contact must never open";
}

TEST(CoSimulation, StandardCaseLiftsOffAndRecontactsWithoutBlowUp) {
  const std::string sc = SceneCopy("validation_standard", "standard");
  Bus bus("memq://");
  ASSERT_EQ(RunInProcess(&bus, LoadScene(sc), false), 0);
  const std::string h5 = LoadScene(sc).output_file;
  const double lift = Attr(h5, "first_liftoff_time");
  std::printf("standard case: first lift-off at %.5f s\n", lift);
  EXPECT_GT(lift, 0.0);
  auto d = Datasets(h5);
  int lifts = 0, downs = 0;
  for (double k : d["/events/kind"]) (k == 1 ? lifts : downs)++;
  std::printf("standard case: %d lift-offs, %d touch-downs\n", lifts, downs);
  EXPECT_GE(downs, 1);
  EXPECT_GE(lifts, downs);
  double mo = 0;
  for (double v : d["/dem/max_overlap"]) mo = std::max(mo, v);
  // Bounded overlap: the weight's overlap is ~2.3e-9 m; impacts stay far below 1e-6 m.
  EXPECT_LT(mo, 1e-6);
  for (double v : d["/dem/y"]) ASSERT_TRUE(std::isfinite(v));
}

TEST(CoSimulation, LostMessagesAreReRequestedAndChangeNothing) {
  // Every 97th published message is lost; the run must complete, with the same results.
  const std::string clean =
      SceneCopy("validation_balanced", "lossy_ref",
                {{"duration = 1.0", "duration = 0.05"}, {"window = 1e-4", "window = 2e-5"}});
  const std::string lossy = SceneCopy("validation_balanced", "lossy",
                                      {{"duration = 1.0", "duration = 0.05"},
                                       {"window = 1e-4", "window = 2e-5"},
                                       {"timeout_ms = 1000", "timeout_ms = 20"}});
  {
    Bus bus("memq://");
    ASSERT_EQ(RunInProcess(&bus, LoadScene(clean), false), 0);
  }
  {
    Bus bus("memq://");
    int64_t lost = 0;
    bus.SetDropFilter(
        [&](const std::string&, int64_t n) { return n > 50 && n % 97 == 0 && ++lost; });
    ASSERT_EQ(RunInProcess(&bus, LoadScene(lossy), false), 0);
    std::printf("lost %lld messages\n", static_cast<long long>(lost));
    EXPECT_GT(lost, 50);
  }
  auto a = Datasets(LoadScene(clean).output_file), b = Datasets(LoadScene(lossy).output_file);
  for (const auto& [k, v] : a) EXPECT_TRUE(v == b[k]) << k << " differs";
}

/// The in-process run of a scene file (memq://), its exit code.
int InProcess(const std::string& scene) {
  Bus bus("memq://");
  return RunInProcess(&bus, LoadScene(scene), false);
}

void ExpectSameDatasets(const std::string& a_h5, const std::string& b_h5) {
  auto a = Datasets(a_h5), b = Datasets(b_h5);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GT(a["/beam/step"].size(), 10u);
  for (const auto& [k, v] : a) EXPECT_TRUE(v == b[k]) << k << " differs";
}

// docs/protocol.md, "Order": the grant of coupling.horizon windows changes when the nodes
// compute, never what.
TEST(CoSimulation, HorizonOneAndEightGiveBitwiseTheSameDatasets) {
  for (const char* name : {"validation_balanced", "layer_159"}) {
    const bool layer = std::string(name) == "layer_159";
    const std::pair<std::string, std::string> dur =
        layer ? std::pair<std::string, std::string>{"duration = 0.02", "duration = 0.002"}
              : std::pair<std::string, std::string>{"duration = 1.0", "duration = 0.05"};
    const std::string to = layer ? "timeout_ms = 2000" : "timeout_ms = 1000";
    std::string h5[2];
    int i = 0;
    for (const char* h : {"1", "8"}) {
      const std::string sc = SceneCopy(name, std::string(layer ? "layer" : "bal") + "h" + h,
                                       {dur, {to, to + "\nhorizon = " + h}});
      ASSERT_EQ(LoadScene(sc).horizon, std::stoi(h));
      ASSERT_EQ(InProcess(sc), 0) << name << " horizon " << h;
      h5[i++] = LoadScene(sc).output_file;
    }
    SCOPED_TRACE(name);
    ExpectSameDatasets(h5[0], h5[1]);
  }
}

TEST(CoSimulation, LostMessagesUnderHorizonEightAreReRequestedAndChangeNothing) {
  // Every window recorded: up to 8 recorded states in flight, so a lost one is re-sent after
  // later ones arrived (the logger must still write them in order).
  const std::string clean = SceneCopy("validation_balanced", "lossyh_ref",
                                      {{"duration = 1.0", "duration = 0.05"},
                                       {"window = 1e-4", "window = 2e-5"},
                                       {"timeout_ms = 1000", "horizon = 1"},
                                       {"interval = 2e-4", "interval = 2e-5"}});
  const std::string lossy = SceneCopy("validation_balanced", "lossyh",
                                      {{"duration = 1.0", "duration = 0.05"},
                                       {"window = 1e-4", "window = 2e-5"},
                                       {"timeout_ms = 1000", "timeout_ms = 20\nhorizon = 8"},
                                       {"interval = 2e-4", "interval = 2e-5"}});
  ASSERT_EQ(InProcess(clean), 0);
  {
    Bus bus("memq://");
    int64_t lost = 0;
    bus.SetDropFilter(
        [&](const std::string&, int64_t n) { return n > 50 && n % 97 == 0 && ++lost; });
    ASSERT_EQ(RunInProcess(&bus, LoadScene(lossy), false), 0);
    std::printf("lost %lld messages under horizon 8\n", static_cast<long long>(lost));
    EXPECT_GT(lost, 30);
  }
  ExpectSameDatasets(LoadScene(clean).output_file, LoadScene(lossy).output_file);
  EXPECT_EQ(Attr(LoadScene(lossy).output_file, "complete"), 1.0);
}

TEST(CoSimulation, MessagesOfAnotherRunAreIgnoredAndCounted) {
  const std::string sc =
      SceneCopy("validation_balanced", "otherrun", {{"duration = 1.0", "duration = 0.02"}});
  const Scene s = LoadScene(sc);
  Bus bus("memq://");
  std::atomic<bool> stop{false};
  std::thread rogue([&] {
    // Another run's messages on this run's channels (a misconfigured or replayed source).
    Bus other("memq://");
    for (int i = 0; i < 200 && !stop; ++i) {
      gleb::step_cmd_t c{};
      c.step = i;
      c.run_id = "someoneelse";
      c.action = step_cmd_t::ACTION_STOP;
      c.ok = 0;
      bus.Publish(Channel(s.run_id, "STEP"), c);
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  });
  const int rc = RunInProcess(&bus, s, false);
  stop = true;
  rogue.join();
  ASSERT_EQ(rc, 0);
  EXPECT_GT(Attr(s.output_file, "messages_dropped"), 0.0);
  EXPECT_EQ(Attr(s.output_file, "complete"), 1.0);
}

TEST(CoSimulation, MultiProcessUnderHorizonEightMatchesInProcessLockstepBitwise) {
  const std::string mp =
      SceneCopy("validation_balanced", "mph8",
                {{"duration = 1.0", "duration = 0.1"}, {"timeout_ms = 1000", "horizon = 8"}});
  const std::string ip =
      SceneCopy("validation_balanced", "iph1", {{"duration = 1.0", "duration = 0.1"}});
  ShellRun r = Shell(Launch() + mp);
  ASSERT_EQ(r.rc, 0) << r.out;
  ASSERT_EQ(InProcess(ip), 0);
  ExpectSameDatasets(LoadScene(mp).output_file, LoadScene(ip).output_file);
}

class KillUnderHorizon : public ::testing::TestWithParam<int> {};

TEST_P(KillUnderHorizon, KillingFemNodeFailsTheLaunchNamingIt) {
  const std::string h = std::to_string(GetParam());
  const std::string sc = SceneCopy("validation_balanced", "killfem" + h,
                                   {{"timeout_ms = 1000", "timeout_ms = 200\nhorizon = " + h},
                                    {"max_tries = 8", "max_tries = 5"},
                                    // one DEM step per window: the run lasts well beyond the kill
                                    {"window = 1e-4", "window = 2e-5"}});
  std::chrono::steady_clock::time_point killed;
  std::thread killer([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(2500));
    killed = std::chrono::steady_clock::now();
    Shell("pkill -9 -f 'fem_node --scene " + sc + "'");
  });
  ShellRun r = Shell(Launch() + sc);
  killer.join();
  const double el =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - killed).count();
  std::printf("launch returned %d %.2f s after the kill:\n%s\n", r.rc, el,
              r.out.substr(r.out.size() > 600 ? r.out.size() - 600 : 0).c_str());
  EXPECT_NE(r.rc, 0);
  // The launcher watches every node: the killed one is named, and only it (issue 15: within
  // 2 s; the coordinator's own verdict would take timeout x tries).
  const size_t at = r.out.find("run_scene: FAILED:");
  ASSERT_NE(at, std::string::npos) << r.out;
  const std::string verdict = r.out.substr(at, r.out.find('\n', at) - at);
  EXPECT_NE(verdict.find("fem_node(killed by signal 9)"), std::string::npos) << verdict;
  EXPECT_EQ(verdict.find("dem_node"), std::string::npos) << verdict;
  EXPECT_LT(el, 2.0);
  EXPECT_NE(Shell("pgrep -f '[s]cene " + sc + "'").rc, 0) << "orphan processes left";
}

INSTANTIATE_TEST_SUITE_P(CoSimulation, KillUnderHorizon, ::testing::Values(1, 8));

TEST(CoSimulation, NodesExitWhenTheCoordinatorVanishes) {
  const std::string sc = SceneCopy("validation_balanced", "killcoord",
                                   {{"timeout_ms = 1000", "timeout_ms = 200"},
                                    {"max_tries = 8", "max_tries = 5"},
                                    // one DEM step per window: the run lasts well beyond the kill
                                    {"window = 1e-4", "window = 2e-5"}});
  // The launcher and the coordinator die together (kill -9): nobody stops the nodes, they
  // must notice by the heartbeat and end by themselves. (With the launcher alive, it stops
  // them at once: KillingFemNodeFailsTheLaunchNamingIt.)
  std::thread killer([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(2500));
    Shell("pkill -9 -f '[r]un_scene.sh.* " + sc + "'; pkill -9 -f '[c]oordinator --scene " + sc +
          "'");
  });
  ShellRun r = Shell(Launch() + sc);  // returns when the last node has closed its output
  killer.join();
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.out.find("it has vanished"), std::string::npos) << r.out;
  EXPECT_NE(Shell("pgrep -f '[s]cene " + sc + "'").rc, 0) << "orphan processes left";
  // The logger closed its file: readable, marked incomplete, and left under its partial name
  // (only a normal end renames it to output.file).
  EXPECT_EQ(Attr(PartialOutputPath(LoadScene(sc).output_file), "complete"), 0.0);
  EXPECT_FALSE(fs::exists(LoadScene(sc).output_file));
}

// Issue 15: forged states of this very run (its run id, valid layout and sizes) at steps
// outside the run or beyond what the coordinator has issued add no row and change nothing:
// the file equals a clean run's bitwise, is complete, and counts them as dropped. (A forged
// state at the very next recorded step would still be taken: only authenticating the
// senders closes that.)
TEST(CoSimulation, ForgedStatesBeyondTheIssuedStepsAreDroppedNotRecorded) {
  // Without the logger's confirmations (output.confirm = false) the logger writes whatever
  // arrives complete and in order: the path a forged row could take.
  const std::vector<std::pair<std::string, std::string>> e = {
      {"duration = 1.0", "duration = 0.02"},
      {"interval = 2e-4", "interval = 2e-4\nconfirm = false"}};
  const std::string clean = SceneCopy("validation_soft", "forge_clean", e);
  const std::string forged = SceneCopy("validation_soft", "forge_clean2", e);
  const Scene a = LoadScene(clean);
  Scene b = LoadScene(forged);
  b.run_id = a.run_id;  // the same channels, as a forger would use
  {
    Bus bus("memq://");
    ASSERT_EQ(RunInProcess(&bus, a, false), 0);
  }
  Bus bus("memq://");
  std::atomic<bool> running{true};
  int sent = 0;
  std::thread forger([&] {
    beam_state_t f;
    f.run_id = b.run_id;
    f.num_nodes = b.beam.elements + 1;
    f.w.assign(f.num_nodes, 1.0);
    f.theta = f.w_dot = f.theta_dot = f.w;
    f.kinetic_energy = f.potential_energy = f.load_work = 0;
    f.num_pred = 0;
    const int64_t steps[] = {b.num_steps + 1000, b.num_steps + b.record_every, 1000000, -5,
                             b.num_steps * 10};
    for (int i = 0; i < 400 && running; ++i) {  // bounded: 400 messages, 1 ms apart
      f.step = steps[i % 5];
      bus.Publish(Channel(b.run_id, "BEAM_STATE"), f);
      ++sent;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  });
  const int rc = RunInProcess(&bus, b, false);
  running = false;
  forger.join();
  ASSERT_EQ(rc, 0);
  ASSERT_GT(sent, 10);
  const auto da = Datasets(a.output_file), db = Datasets(b.output_file);
  for (const auto& [k, v] : da) EXPECT_TRUE(db.count(k) && db.at(k) == v) << k;
  const auto& steps = db.at("/beam/step");
  for (size_t i = 1; i < steps.size(); ++i) ASSERT_LT(steps[i - 1], steps[i]);
  EXPECT_LE(steps.back(), static_cast<double>(b.num_steps));
  EXPECT_EQ(Attr(b.output_file, "complete"), 1.0);
  EXPECT_GT(Attr(b.output_file, "messages_dropped"), 0.0);
}

// Issue 15: two launches of the same scene name on one bus (one network namespace, both with
// --no-netns) used to share channels, and the second killed the first ("the coordinator runs
// scene ..., this node loaded ..."). With a run id per launch both finish, bitwise alike.
// Two launches of one scene on one bus, and a forger without the key: tests/faults/faults_test.

// Issue 15: an existing output file is never replaced silently: the launch is refused
// without --overwrite; with it, a run that fails (a node killed) leaves the previous file
// as it was and its own output under the partial name; a run that ends normally replaces it.
TEST(CoSimulation, AnExistingOutputIsRefusedAndOnlyANormalEndReplacesIt) {
  const std::string sc =
      SceneCopy("validation_balanced", "keep", {{"window = 1e-4", "window = 2e-5"}});
  const std::string out = LoadScene(sc).output_file;
  { std::ofstream(out) << "a previous result"; }
  ShellRun r = Shell(Launch() + sc);
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.out.find(out + " exists (a previous result)"), std::string::npos) << r.out;
  EXPECT_EQ(ReadTextFile(out), "a previous result");

  std::thread killer([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(2000));
    Shell("pkill -9 -f '[d]em_node --scene " + sc + "'");
  });
  r = Shell(Launch() + "--overwrite " + sc);
  killer.join();
  EXPECT_NE(r.rc, 0);
  EXPECT_EQ(ReadTextFile(out), "a previous result") << "a failed run replaced the result";
  EXPECT_EQ(Attr(PartialOutputPath(out), "complete"), 0.0);

  const std::string short_sc =
      SceneCopy("validation_balanced", "keep", {{"duration = 1.0", "duration = 0.05"}});
  r = Shell(Launch() + "--overwrite " + short_sc);
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_EQ(Attr(out, "complete"), 1.0);
  EXPECT_FALSE(fs::exists(PartialOutputPath(out)));
}

// Issue 15: an adversary on the run's bus who hears every message but lacks the launch's
// key: replays, altered copies and untagged next-step messages (tests/integration/forger.cpp,
// bounded to 3000 messages in 4 s, only into this test's own network namespace). The run
// ends normally, its file equals an undisturbed in-process run bitwise, and the forgeries
// are counted as dropped.
TEST(CoSimulation, WithoutLoggerConfirmationLostStatesAreRecordedAsGaps) {
  const std::string sc = SceneCopy("validation_balanced", "gaps",
                                   {{"duration = 1.0", "duration = 0.02"},
                                    {"interval = 2e-4", "interval = 2e-4\nconfirm = false"}});
  const Scene s = LoadScene(sc);
  Bus bus("memq://");
  int64_t dem_states = 0, lost = 0;
  bus.SetDropFilter([&](const std::string& ch, int64_t) {
    if (ch != Channel(s.run_id, "DEM_STATE")) return false;
    return ++dem_states > 20 && dem_states % 10 == 0 && ++lost;
  });
  ASSERT_EQ(RunInProcess(&bus, s, false), 0);
  auto d = Datasets(s.output_file);
  std::printf("lost %lld DEM_STATE messages, %zu gaps recorded\n", static_cast<long long>(lost),
              d["/gaps/step"].size());
  EXPECT_GT(lost, 0);
  EXPECT_EQ(static_cast<int64_t>(d["/gaps/step"].size()), lost);
  EXPECT_EQ(Attr(s.output_file, "complete"), 0.0);
}

TEST(CoSimulation, KilledLoggerLeavesAReadableFileAndFailsTheRun) {
  const std::string sc = SceneCopy("validation_balanced", "killlog",
                                   {{"timeout_ms = 1000", "timeout_ms = 200"},
                                    {"max_tries = 8", "max_tries = 5"},
                                    // one DEM step per window: the run lasts well beyond the kill
                                    {"window = 1e-4", "window = 2e-5"}});
  std::thread killer([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(3000));
    Shell("pkill -9 -f 'logger_node --scene " + sc + "'");
  });
  ShellRun r = Shell(Launch() + sc);
  killer.join();
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.out.find("FAILED: logger_node(killed by signal 9)"), std::string::npos) << r.out;
  // Flushed at least every 0.5 s: the file opens and holds the first second of wall time.
  auto f = h5::File::Open(PartialOutputPath(LoadScene(sc).output_file));
  std::vector<double> t = h5::Read(f.id(), "/beam/time");
  std::printf("killed logger's file: %zu rows readable, up to t = %g s\n", t.size(),
              t.empty() ? 0.0 : t.back());
  EXPECT_GT(t.size(), 10u);
}

TEST(CoSimulation, MalformedSceneIsRefusedWithFileAndLine) {
  const std::string sc =
      SceneCopy("validation_balanced", "malformed", {{"radius = 0.02", "radius = -0.02"}});
  ShellRun r = Shell(Launch() + sc);
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.out.find(sc + ":"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("dem.disks[0].radius"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace gleb
