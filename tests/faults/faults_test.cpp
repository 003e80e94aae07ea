// The fault-injection suite (issue 15): a run over udpm (launch/run_scene.sh, its own network
// namespace) meets a network that loses, duplicates and reorders 1 % of the messages (injected
// by every node's bus: URL options fault_*, common/bus.hpp), a node or the coordinator killed
// (SIGKILL) or stopped (SIGSTOP) at a random time, and Ctrl-C to the launcher. Each case
// asserts its outcome (the run completes with bitwise the clean run's datasets, or fails
// naming only the node at fault), the time from the fault to the launcher's exit, and the
// state the output is left in; the table is printed at the end.
// Also here: a forger without the run's key (replays, altered and untagged messages) and two
// launches of one scene on one bus. Elsewhere: malformed datagrams (every field, every message
// type: tests/unit/wire_test.cpp, fuzz/, and a live node fed random bytes in
// tests/conformance), forged steps the logger must not write (tests/integration/cosim_test.cpp),
// kill, Ctrl-C and resume (restart_test.cpp).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <cstdlib>
#include <random>
#include <thread>

#include "tests/faults/fault_util.hpp"

namespace gleb {
namespace {

using namespace faults;  // NOLINT
using Clock = std::chrono::steady_clock;

const std::string kUrl = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=8388608";
// 1000 windows of the validation scene with short timeouts: 50 ms x 10 tries before a silent
// node is named.
const std::vector<std::pair<std::string, std::string>> kEdits = {
    {"duration = 1.0", "duration = 0.02"},
    {"window = 1e-4", "window = 2e-5"},
    {"timeout_ms = 1000", "timeout_ms = 50"},
    {"max_tries = 8", "max_tries = 10"},
    {"interval = 2e-4", "interval = 2e-5"}};
constexpr double kBudget = 0.05 * 10;  // s: the coordinator's retries of one step

struct Row {
  std::string fault, outcome, exit_s, file;
};
std::vector<Row>& Table() {
  static std::vector<Row> t;
  return t;
}

std::string Fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f", v);
  return b;
}

struct Dirs {
  std::string name;
  fs::path root;
};

Dirs Make(std::string tag) {
  for (char& c : tag)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  const std::string name = "ft_" + tag + "_" + std::to_string(getpid());
  const fs::path root = fs::temp_directory_path() / name;
  fs::remove_all(root);
  WriteScene(root, "validation_balanced", name, kEdits);
  return {name, root};
}

/// The clean run's datasets (once).
const std::map<std::string, std::string>& Reference() {
  static std::map<std::string, std::string> ref;
  if (ref.empty()) {
    const Dirs d = Make("clean");
    const ShellRun r = Shell(Launch(d.root, "", d.name));
    EXPECT_EQ(r.rc, 0) << r.out;
    for (auto& [k, v] : Contents((d.root / "out" / (d.name + ".h5")).string()))
      if (k.find('@') == std::string::npos) ref[k] = v;
    fs::remove_all(d.root);
  }
  return ref;
}

/// A lossy network: the run completes, its datasets bitwise the clean run's.
void Network(const std::string& tag, const std::string& opts) {
  const auto& ref = Reference();
  const Dirs d = Make(tag);
  const auto t0 = Clock::now();
  const ShellRun r = Shell(Launch(d.root, "--url '" + kUrl + opts + "'", d.name));
  const double s = std::chrono::duration<double>(Clock::now() - t0).count();
  ASSERT_EQ(r.rc, 0) << r.out;
  auto got = Contents((d.root / "out" / (d.name + ".h5")).string());
  EXPECT_EQ(got["/@complete"], "1");
  size_t same = 0;
  for (const auto& [k, v] : ref) {
    EXPECT_TRUE(got.count(k) && got[k] == v) << k << " differs under " << tag;
    same += got.count(k) && got[k] == v;
  }
  const size_t at = r.out.find("re-sent STEPs");
  std::string resent = "?";
  if (at != std::string::npos) {
    const size_t b = r.out.rfind(", ", at - 2);
    resent = r.out.substr(b + 2, at - b - 3);
  }
  Table().push_back({tag,
                     "completes, " + std::to_string(same) + "/" + std::to_string(ref.size()) +
                         " datasets bitwise the clean run's, " + resent + " STEPs re-sent",
                     Fmt(s) + " (whole run)", "complete = " + got["/@complete"]});
  fs::remove_all(d.root);
}

TEST(Faults, OnePercentLoss) { Network("1 % loss", "&fault_loss=0.01&fault_seed=1"); }
TEST(Faults, OnePercentDuplication) { Network("1 % duplication", "&fault_dup=0.01&fault_seed=2"); }
TEST(Faults, OnePercentReordering) {
  Network("1 % reordering", "&fault_reorder=0.01&fault_seed=3");
}
TEST(Faults, OnePercentOfEach) {
  Network("1 % loss + dup + reorder",
          "&fault_loss=0.01&fault_dup=0.01&fault_reorder=0.01&fault_seed=4");
}

/// Process `who` (a node, "coordinator" or "launcher") gets signal `sig` at a random time in
/// the run; the launcher must exit `rc` within `limit` s naming `named` (if not empty).
void Signal(const std::string& who, const std::string& sig, int rc, const std::string& named,
            double limit) {
  const Dirs d = Make(who + "_" + sig);
  const std::string partial = (d.root / "out" / (d.name + ".partial.h5")).string();
  std::mt19937 rng(static_cast<unsigned>(std::hash<std::string>()(who + sig)));
  const int delay_ms = std::uniform_int_distribution<int>(50, 400)(rng);
  ShellRun r{};
  std::thread t([&] { r = Shell(Launch(d.root, "", d.name)); });
  // The run has started once the logger's file is there; then a random delay.
  const auto deadline = Clock::now() + std::chrono::seconds(30);
  while (!fs::exists(partial) && Clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
  const std::string pat =
      who == "launcher" ? "^bash .*/run_scene.sh .*" : "[/]" + who + " --scene ";
  const auto t0 = Clock::now();
  Shell("pkill -" + sig + " -f '" + pat + d.name + ".toml'");
  t.join();
  const double s = std::chrono::duration<double>(Clock::now() - t0).count();
  Shell("pkill -KILL -f '[f]" + d.name.substr(1) + ".toml'");  // (nothing should be left)
  EXPECT_EQ(r.rc, rc) << r.out;
  EXPECT_LT(s, limit) << r.out;
  // Who the launcher's and the coordinator's messages name: a node "FAILED: n(...)" or in the
  // coordinator's error; the coordinator as "coordinator(...)" or killed ("exit 13x").
  std::string blamed;
  for (const std::string n : {"dem_node", "fem_node", "logger_node", "coordinator"}) {
    const bool in = r.out.find(" " + n + "(") != std::string::npos ||
                    r.out.find("error: " + n + " ") != std::string::npos ||
                    r.out.find(", " + n + " did not report") != std::string::npos ||
                    (n == "coordinator" && r.out.find("coordinator exit 13") != std::string::npos);
    if (in) blamed += (blamed.empty() ? "" : ", ") + n;
  }
  if (!named.empty()) {
    EXPECT_EQ(blamed, named) << r.out;
  }
  std::string file = "no partial file";
  if (fs::exists(partial)) {
    try {
      auto c = Contents(partial);
      file = "partial readable, complete = " + c["/@complete"] + ", " +
             std::to_string(c["/beam/step"].size() / 8) + " beam rows";
      EXPECT_EQ(c["/@complete"], "0");
    } catch (const std::exception& e) {
      file = std::string("partial unreadable (") + e.what() + ")";
    }
  }
  EXPECT_FALSE(fs::exists(d.root / "out" / (d.name + ".h5"))) << "a failed run left a result";
  Table().push_back({"SIG" + sig + " " + who + " after " + std::to_string(delay_ms) + " ms",
                     "exit " + std::to_string(r.rc) + (blamed.empty() ? "" : ", names " + blamed),
                     Fmt(s), file});
  fs::remove_all(d.root);
}

// A killed process is seen by the launcher at once (it watches every node).
TEST(Faults, KilledDemNode) { Signal("dem_node", "KILL", 1, "dem_node", 2.0); }
TEST(Faults, KilledFemNode) { Signal("fem_node", "KILL", 1, "fem_node", 2.0); }
TEST(Faults, KilledLogger) { Signal("logger_node", "KILL", 1, "logger_node", 2.0); }
TEST(Faults, KilledCoordinator) { Signal("coordinator", "KILL", 1, "", 2.0); }
// A stopped process is alive: the coordinator names the silent node after its retries of
// one step (timeout_ms x max_tries), the launcher stops everything within 1 s after.
TEST(Faults, StoppedDemNode) { Signal("dem_node", "STOP", 1, "dem_node", kBudget + 2.5); }
TEST(Faults, StoppedFemNode) { Signal("fem_node", "STOP", 1, "fem_node", kBudget + 2.5); }
TEST(Faults, StoppedLogger) { Signal("logger_node", "STOP", 1, "logger_node", kBudget + 2.5); }
// A stopped coordinator: the nodes' heartbeat runs out (timeout_ms x (max_tries + 4) + 2 s).
TEST(Faults, StoppedCoordinator) { Signal("coordinator", "STOP", 1, "", 0.05 * 14 + 2.0 + 2.5); }
TEST(Faults, CtrlCToTheLauncher) { Signal("launcher", "INT", 130, "", 1.0); }
TEST(Faults, SigtermToTheLauncher) { Signal("launcher", "TERM", 130, "", 1.0); }

/// The datasets of a finished run against the clean run's: how many agree bitwise.
size_t SameAsClean(const std::string& h5) {
  const auto& ref = Reference();
  auto got = Contents(h5);
  size_t same = 0;
  for (const auto& [k, v] : ref) {
    EXPECT_TRUE(got.count(k) && got[k] == v) << k << " differs in " << h5;
    same += got.count(k) && got[k] == v;
  }
  EXPECT_EQ(got["/@complete"], "1") << h5;
  return same;
}

const std::string kNetns =
    "unshare -n bash -c 'ip link set lo up && ip route add 224.0.0.0/4 dev lo && ";

/// A run over udpm in a namespace of its own with gleb_test_forger on its bus for 4 s, sending
/// at most `max` messages (with `key`: as an insider, under the run's key); what came of it.
struct ForgedRun {
  ShellRun r;
  double seconds = 0;
  long sent = 0, coordinator_dropped = 0;
  size_t same = 0;             ///< datasets bitwise the clean run's
  std::string logger_dropped;  ///< the file's messages_dropped
};

ForgedRun RunWithForger(const Dirs& d, int max, const std::string& key) {
  ForgedRun f;
  const std::string env = key.empty() ? "" : "export GLEB_RUN_KEY_FILE=" + key + " && ";
  const auto t0 = Clock::now();
  f.r = Shell(kNetns + "{ " + std::string(GLEB_FORGER) + " \"" + kUrl + "\" 4 " +
              std::to_string(max) + (key.empty() ? "" : " " + key) + " & } && " + env +
              Launch(d.root, "--no-netns --url \"" + kUrl + "\"", d.name) +
              "; rc=$?; wait; exit $rc'");
  f.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  EXPECT_EQ(f.r.rc, 0) << f.r.out;
  const size_t at = f.r.out.find("forger: sent ");
  EXPECT_NE(at, std::string::npos) << f.r.out;
  if (f.r.rc != 0 || at == std::string::npos) return f;
  f.sent = std::atol(f.r.out.c_str() + at + 13);
  const std::string h5 = (d.root / "out" / (d.name + ".h5")).string();
  f.same = SameAsClean(h5);
  f.logger_dropped = Contents(h5)["/@messages_dropped"];
  const size_t c = f.r.out.find(" re-sent STEPs, ");
  f.coordinator_dropped = c == std::string::npos ? 0 : std::atol(f.r.out.c_str() + c + 16);
  return f;
}

void AddForgerRow(const std::string& what, const ForgedRun& f) {
  Table().push_back({what + " (" + std::to_string(f.sent) + " messages)",
                     "completes, " + std::to_string(f.same) + "/" +
                         std::to_string(Reference().size()) +
                         " datasets bitwise the clean run's; dropped: logger " + f.logger_dropped +
                         ", coordinator " + std::to_string(f.coordinator_dropped),
                     Fmt(f.seconds) + " (whole run)", "complete = 1"});
}

// An adversary on the bus without the run's key: replays of what it hears (valid tags, old
// steps), the same with a byte changed, and untagged copies advanced by one step
// (tests/integration/forger.cpp), 3000 over 4 s while the run goes on.
TEST(Faults, AForgerWithoutTheKey) {
  const Dirs d = Make("forger");
  const ForgedRun f = RunWithForger(d, 3000, "");
  ASSERT_EQ(f.r.rc, 0);
  EXPECT_GT(f.sent, 30);
  EXPECT_GT(std::atof(f.logger_dropped.c_str()) + static_cast<double>(f.coordinator_dropped), 0.0);
  AddForgerRow("forger without the key", f);
  fs::remove_all(d.root);
}

// An insider with the run's key (a node with a bug): every malformed variant of every HEADER,
// STATUS, BEAM_STATE, CONTACT_LOAD and DEM_STATE it hears, validly tagged, reaches the nodes'
// decoders (string lengths -1 and 0, array sizes -1 and 2^31-1, a NaN, cut in half, 8 bytes
// too many; tests/integration/forger.cpp): each is dropped and counted, and the run goes on.
TEST(Faults, MalformedMessagesUnderTheRunsKey) {
  const Dirs d = Make("malformed");
  const std::string key = (d.root / "key").string();
  Shell("head -c 32 /dev/urandom > " + key);
  const ForgedRun f = RunWithForger(d, 20000, key);
  ASSERT_EQ(f.r.rc, 0);
  EXPECT_GT(f.sent, 300);
  EXPECT_GT(std::atof(f.logger_dropped.c_str()), 0.0);
  EXPECT_GT(f.coordinator_dropped, 0);
  // Dropped for what they are (the logs name the reasons), none thrown out of a node.
  EXPECT_NE(f.r.out.find("dropped a message"), std::string::npos) << f.r.out;
  AddForgerRow("malformed messages under the run's key", f);
  fs::remove_all(d.root);
}

// Two launches of the same scene file at once on one bus: each draws its run id and key.
TEST(Faults, TwoLaunchesOfOneSceneOnOneBus) {
  const Dirs a = Make("twin_a"), b = Make("twin_b");
  // The same scene text in both directories (same name and hash).
  fs::copy_file(a.root / (a.name + ".toml"), b.root / (a.name + ".toml"));
  const auto t0 = Clock::now();
  const std::string la = Launch(a.root, "--no-netns", a.name),
                    lb = Launch(b.root, "--no-netns", a.name);
  const ShellRun r =
      Shell(kNetns + "{ " + la + " > " + (a.root / "out.txt").string() + " 2>&1; echo $? > " +
            (a.root / "rc").string() + "; } & { " + lb + " > " + (b.root / "out.txt").string() +
            " 2>&1; echo $? > " + (b.root / "rc").string() + "; } & wait'");
  const double s = std::chrono::duration<double>(Clock::now() - t0).count();
  ASSERT_EQ(r.rc, 0) << r.out;
  size_t same = 0;
  for (const fs::path& root : {a.root, b.root}) {
    EXPECT_EQ(ReadTextFile((root / "rc").string()), "0\n")
        << ReadTextFile((root / "out.txt").string());
    same += SameAsClean((root / "out" / (a.name + ".h5")).string());
  }
  Table().push_back({"two launches of one scene at once, one bus",
                     "both complete, " + std::to_string(same) + "/" +
                         std::to_string(2 * Reference().size()) +
                         " datasets bitwise the clean run's",
                     Fmt(s) + " (both runs)", "complete = 1, both"});
  fs::remove_all(a.root);
  fs::remove_all(b.root);
}

// The output's filesystem fills up (a 64 kB tmpfs in a private mount namespace; root only):
// the logger fails naming the cause, the run stops.
TEST(Faults, TheOutputFilesystemFillsUp) {
  const Dirs d = Make("disk_full");
  fs::create_directories(d.root / "out");
  if (Shell("unshare -m true").rc != 0) GTEST_SKIP() << "no mount namespace here (not root?)";
  const auto t0 = Clock::now();
  const ShellRun r = Shell("unshare -m bash -c 'mount -t tmpfs -o size=64k none " +
                           (d.root / "out").string() + " && " + Launch(d.root, "", d.name) + "'");
  const double s = std::chrono::duration<double>(Clock::now() - t0).count();
  EXPECT_EQ(r.rc, 1) << r.out;
  EXPECT_NE(r.out.find("no space left on the device"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("error: logger_node failed"), std::string::npos) << r.out;
  EXPECT_LT(s, 10.0);
  Table().push_back(
      {"output filesystem full (64 kB)",
       "exit " + std::to_string(r.rc) + ", names logger_node: \"no space left on the device\"",
       Fmt(s) + " (whole run)", "partial file on the full filesystem"});
  fs::remove_all(d.root);
}

/// Prints the table once every test of the binary has run (build/tests/faults/faults_test
/// run whole; ctest runs one test per process and prints none).
class PrintTable : public ::testing::Environment {
 public:
  void TearDown() override {
    if (Table().empty()) return;
    std::printf("\n| fault | outcome | time to exit (s) | file |\n|---|---|---|---|\n");
    for (const Row& r : Table())
      std::printf("| %s | %s | %s | %s |\n", r.fault.c_str(), r.outcome.c_str(), r.exit_s.c_str(),
                  r.file.c_str());
  }
};
const auto* const kPrintTable = ::testing::AddGlobalTestEnvironment(new PrintTable);

}  // namespace
}  // namespace gleb
