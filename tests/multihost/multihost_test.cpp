// Multi-host runs (issue 17, docs/multihost.md) on real network stacks: three network
// namespaces act as hosts on one LAN (tests/multihost/net.sh: one veth each, joined by a
// bridge in a fourth namespace, no default route, no other link), and ssh is stood in for by
// tests/multihost/fake_ssh.sh, which runs the launcher's remote commands by a shell in the
// host's namespace. The launcher (launch/run_scene.sh --hosts) runs the validation scene with
// the coordinator and logger on host a, dem_node on b and fem_node on c, over udpm ttl=1 out
// of each host's eth0. Checked: the HDF5 is bitwise the single-host run's; every packet the
// hosts sent reached the bridge and the bridge has no other port; a node killed on another
// host is named with its host within the heartbeat/retry budget, and nothing is left running
// on any host; Ctrl-C stops every host; bad hosts files and hosts are refused before the
// first step, naming the host and the difference.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <regex>
#include <thread>

#include "tests/faults/fault_util.hpp"

namespace gleb {
namespace {

using namespace faults;  // NOLINT
using Clock = std::chrono::steady_clock;

const std::string kNet = kSrc + "/tests/multihost/net.sh";
const std::string kSsh = "export GLEB_SSH=" + kSrc + "/tests/multihost/fake_ssh.sh; ";
// 1000 windows of the validation scene, short timeouts (50 ms x 10 tries).
const std::vector<std::pair<std::string, std::string>> kEdits = {
    {"duration = 1.0", "duration = 0.02"},
    {"window = 1e-4", "window = 2e-5"},
    {"timeout_ms = 1000", "timeout_ms = 50"},
    {"max_tries = 8", "max_tries = 10"},
    {"interval = 2e-4", "interval = 2e-5"}};

std::string& Prefix() {
  static std::string p;
  return p;
}
std::string Host(int i) { return Prefix() + "-h" + std::to_string(i); }

/// The test hosts, up for the whole binary; removed at its end.
class HostsEnv : public ::testing::Environment {
 public:
  void SetUp() override {
    // Hosts left by a test binary that was killed (ctest's timeout skips TearDown).
    Shell(
        "for n in $(ip netns list 2>/dev/null | grep -o '^glebmh[0-9]*-[a-z0-9]*'); do "
        "p=${n#glebmh}; p=${p%%-*}; kill -0 $p 2>/dev/null || ip netns del $n; done");
    Prefix() = "glebmh" + std::to_string(getpid());
    const auto r = Shell("bash " + kNet + " up " + Prefix() + " 3");
    if (r.rc != 0) {
      why_ = "cannot make test hosts (network namespaces need root): " + r.out;
      Shell("bash " + kNet + " down " + Prefix() + " 3");
    }
  }
  void TearDown() override {
    Shell("bash " + kNet + " down " + Prefix() + " 3");
    if (!rows_.empty()) {
      std::printf("\nExchange cost, the validation scene (1000 windows), one host vs three:\n");
      for (const auto& r : rows_) std::printf("  %s\n", r.c_str());
    }
  }
  static std::string why_;
  static std::vector<std::string> rows_;
};
std::string HostsEnv::why_;
std::vector<std::string> HostsEnv::rows_;
const auto* const kHostsEnv = ::testing::AddGlobalTestEnvironment(new HostsEnv);

#define NEED_HOSTS() \
  if (!HostsEnv::why_.empty()) GTEST_SKIP() << HostsEnv::why_

struct HostSpec {
  std::string name, ssh, iface = "eth0", build;
};

/// A hosts file: a (coordinator, logger), b (dem), c (fem) on the test hosts 1, 2, 3.
std::string HostsFile(const std::vector<HostSpec>& hs, const std::string& nodes) {
  std::string t;
  for (const auto& h : hs) {
    t += "[hosts." + h.name + "]\nssh = \"" + h.ssh + "\"\ninterface = \"" + h.iface + "\"\n";
    if (!h.build.empty()) t += "build = \"" + h.build + "\"\n";
  }
  return t + "[nodes]\n" + nodes;
}
std::vector<HostSpec> Three() {
  return {{"a", Host(1), "eth0", ""}, {"b", Host(2), "eth0", ""}, {"c", Host(3), "eth0", ""}};
}
const std::string kNodes =
    "coordinator = \"a\"\nlogger_node = \"a\"\ndem_node = \"b\"\nfem_node = \"c\"\n";

fs::path Dir(const std::string& tag) {
  const fs::path d =
      fs::temp_directory_path() / ("gleb_mh_" + std::to_string(getpid()) + "_" + tag);
  fs::remove_all(d);
  WriteScene(d, "validation_balanced", "v", kEdits);
  return d;
}

double PerWindow(const std::string& out) {
  std::smatch m;
  return std::regex_search(out, m, std::regex(R"(([0-9.]+) us per coupling step)"))
             ? std::stod(m[1])
             : -1;
}

/// Processes of ours still running anywhere (every test host shares this PID namespace).
std::string Leftovers() {
  return Shell(
             "pgrep -af '^[^ ]*/(coordinator|dem_node|fem_node|logger_node) --scene v.toml|"
             "remote_node.sh [^ ]* --scene v.toml' | grep '" +
             kBuild + "' || true")
      .out;
}

/// Leftovers() once none is left, or after `bound` (a loaded host ends its processes later).
std::string LeftoversAfter(std::chrono::milliseconds bound) {
  const auto end = Clock::now() + bound;
  std::string left = Leftovers();
  while (!left.empty() && Clock::now() < end) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    left = Leftovers();
  }
  return left;
}

TEST(MultiHost, ThreeHostsGiveBitwiseTheSingleHostRunAndNothingLeavesTheBridge) {
  NEED_HOSTS();
  const fs::path one = Dir("one"), three = Dir("three");
  const auto a = Shell(Launch(one, "", "v"));
  ASSERT_EQ(a.rc, 0) << a.out;
  std::ofstream(three / "hosts.toml") << HostsFile(Three(), kNodes);
  const auto before = Shell("bash " + kNet + " counters " + Prefix() + " 3").out;
  const auto b = Shell(kSsh + Launch(three, "--hosts hosts.toml", "v"));
  ASSERT_EQ(b.rc, 0) << b.out;

  auto x = Contents((one / "out/v.h5").string()), y = Contents((three / "out/v.h5").string());
  ASSERT_FALSE(x.empty());
  x.erase("/@run_id");
  y.erase("/@run_id");
  size_t same = 0;
  for (const auto& [k, v] : x) same += y.count(k) && y[k] == v;
  EXPECT_EQ(same, x.size()) << "datasets and attributes bitwise equal: " << same << "/" << x.size();
  EXPECT_EQ(x.size(), y.size());

  // Every packet the hosts sent went into the bridge, whose only ports are the hosts'.
  const auto after = Shell("bash " + kNet + " counters " + Prefix() + " 3").out;
  long tx0 = 0, rx0 = 0, tx1 = 0, rx1 = 0;
  std::sscanf(before.c_str(), "%ld %ld", &tx0, &rx0);
  std::sscanf(after.c_str(), "%ld %ld", &tx1, &rx1);
  EXPECT_GT(tx1 - tx0, 1000) << after;  // at least a message per window crossed hosts
  EXPECT_EQ(tx1 - tx0, rx1 - rx0) << before << after;
  EXPECT_NE(after.find("v1 v2 v3 \n"), std::string::npos) << after;
  for (int i = 1; i <= 3; ++i) {
    const auto links = Shell("ip -n " + Host(i) + " -o link | awk -F': ' '{print $2}'").out;
    EXPECT_EQ(links, "lo\neth0@if" + links.substr(links.find("@if") + 3)) << links;
    const auto routes = Shell("ip -n " + Host(i) + " route").out;
    EXPECT_EQ(routes.find("default"), std::string::npos) << routes;
  }
  char row[160];
  std::snprintf(row, sizeof row,
                "one host (loopback, ttl=0): %.0f us per window; three hosts "
                "(veth + bridge, ttl=1): %.0f us per window (x%.2f)",
                PerWindow(a.out), PerWindow(b.out), PerWindow(b.out) / PerWindow(a.out));
  HostsEnv::rows_.push_back(row);
  EXPECT_EQ(Leftovers(), "");
}

TEST(MultiHost, ANodeKilledOnAnotherHostIsNamedWithItsHostAndEveryHostStops) {
  NEED_HOSTS();
  const fs::path d = Dir("kill");
  std::ofstream(d / "hosts.toml") << HostsFile(Three(), kNodes);
  // Long enough to be killed in the middle (about 10 s of windows).
  std::string t = ReadTextFile((d / "v.toml").string());
  t = ReplaceLine(t, "duration = 0.02", "duration = 0.2");
  std::ofstream(d / "v.toml") << t;
  for (const std::string node : {"dem_node", "fem_node"}) {
    const std::string at = (d / ("kill_" + node)).string();
    const auto t0 = Clock::now();
    const auto r =
        Shell("{ ( sleep 2; ip netns exec " + Host(node == "dem_node" ? 2 : 3) +
              " pkill -KILL -f '^[^ ]*/" + node + "/" + node + " --scene v.toml'; date +%s.%N > " +
              at + " ) & " + kSsh + Launch(d, "--hosts hosts.toml --overwrite", "v") +
              "; echo launcher-exit=$?; date +%s.%N > " + at + ".end; wait; }");
    const double killed = std::stod(ReadTextFile(at)), ended = std::stod(ReadTextFile(at + ".end"));
    EXPECT_NE(r.out.find("launcher-exit=1\n"), std::string::npos) << r.out;
    const std::string who = node + (node == "dem_node" ? " on b" : " on c");
    EXPECT_NE(r.out.find("FAILED: " + who + "(killed by signal 9)"), std::string::npos) << r.out;
    // Named by the launcher's watch within 0.1 s; the exit then waits for the coordinator's
    // STOP (its DONE wait) and the others' SIGTERM (1 s at most, then SIGKILL).
    EXPECT_LT(ended - killed, 2.0) << r.out;
    EXPECT_GT(ended - killed, 0.0);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    EXPECT_EQ(LeftoversAfter(std::chrono::milliseconds(1000)), "")
        << "processes left on the hosts after " << node << " was killed";
    std::printf("%s killed on its host: launcher exited %.2f s later (whole run %.1f s)\n",
                node.c_str(), ended - killed,
                std::chrono::duration<double>(Clock::now() - t0).count());
  }
}

TEST(MultiHost, CtrlCToTheLauncherStopsEveryNodeOnEveryHost) {
  NEED_HOSTS();
  const fs::path d = Dir("int");
  std::ofstream(d / "hosts.toml") << HostsFile(Three(), kNodes);
  std::string t = ReadTextFile((d / "v.toml").string());
  std::ofstream(d / "v.toml") << ReplaceLine(t, "duration = 0.02", "duration = 0.2");
  const auto r = Shell("{ cd " + d.string() + " && " + kSsh + "setsid " + kSrc +
                       "/launch/run_scene.sh --quiet --build " + kBuild +
                       " --hosts hosts.toml v.toml & p=$!; sleep 2; kill -INT $p; wait $p; "
                       "echo launcher-exit=$?; }");
  EXPECT_NE(r.out.find("launcher-exit=130"), std::string::npos) << r.out;
  EXPECT_EQ(LeftoversAfter(std::chrono::milliseconds(1000)), "") << r.out;
  EXPECT_FALSE(fs::exists(d / "out/v.h5"));  // not complete: never renamed
}

TEST(MultiHost, BadHostsAreRefusedBeforeTheFirstStepNamingTheHostAndTheDifference) {
  NEED_HOSTS();
  const fs::path d = Dir("bad");
  const std::string hash = Shell(kBuild + "/coordinator/coordinator --scene " +
                                 (d / "v.toml").string() + " --check | sed -n 's/^hash: //p'")
                               .out;
  const std::string proto =
      Shell(kBuild + "/coordinator/coordinator --version | sed 's/.*protocol //'").out;
  // Two builds of "fem_node" that are not this one: another protocol, another scene.
  for (const auto& [dir, p, h] : std::vector<std::tuple<std::string, std::string, std::string>>{
           {"other_protocol", "0.0.9+deadbeefdeadbeef\n", hash},
           {"other_scene", proto, "0123456789abcdef\n"}}) {
    fs::create_directories(d / dir / "fem_node");
    std::ofstream(d / dir / "fem_node/fem_node")
        << "#!/bin/sh\nprintf 'hash: " << h << "protocol: " << p << "'\n";
    fs::permissions(d / dir / "fem_node/fem_node", fs::perms::owner_all);
  }
  fs::create_directories(d / "empty_build");
  struct Case {
    std::string what;
    std::vector<HostSpec> hosts;
    std::string nodes, expect;
  };
  auto with = [](int i, auto f) {
    auto h = Three();
    f(h[i]);
    return h;
  };
  const std::vector<Case> cases = {
      {"unreachable host", with(1, [](HostSpec& h) { h.ssh = Prefix() + "-h9"; }), kNodes,
       "host b (ssh " + Prefix() + "-h9) cannot be reached: ssh: connect to host"},
      {"node not built on its host",
       with(2, [&](HostSpec& h) { h.build = (d / "empty_build").string(); }), kNodes,
       "host c (ssh " + Prefix() + "-h3): fem_node is not built there"},
      {"another protocol", with(2, [&](HostSpec& h) { h.build = (d / "other_protocol").string(); }),
       kNodes,
       "host c (ssh " + Prefix() +
           "-h3): fem_node's build speaks protocol "
           "0.0.9+deadbeefdeadbeef, this launcher's " +
           proto.substr(0, proto.size() - 1)},
      {"another scene", with(2, [&](HostSpec& h) { h.build = (d / "other_scene").string(); }),
       kNodes, "the scene v.toml there differs from this one (hash 0123456789abcdef, here"},
      {"multicast not out of the named interface", with(1, [](HostSpec& h) { h.iface = "eth1"; }),
       kNodes, "leaves this host by eth0 (the kernel's route for it), not iface=eth1"},
      {"ttl = 0 across hosts", Three(), kNodes + "[bus]\nttl = 0\n",
       "bus.ttl = 0 keeps the traffic on one host, but the nodes run on 3 hosts"},
      {"a node on no host", Three(), "coordinator = \"a\"\nlogger_node = \"a\"\ndem_node = \"b\"\n",
       "nodes.fem_node is missing"},
      {"a host that is not defined", Three(),
       "coordinator = \"a\"\nlogger_node = \"a\"\ndem_node = \"b\"\nfem_node = \"d\"\n",
       "nodes.fem_node = 'd': no [hosts.d] (hosts: a, b, c)"},
  };
  for (const auto& c : cases) {
    std::ofstream(d / "hosts.toml") << HostsFile(c.hosts, c.nodes);
    const auto t0 = Clock::now();
    const auto r = Shell(kSsh + Launch(d, "--hosts hosts.toml", "v"));
    const double s = std::chrono::duration<double>(Clock::now() - t0).count();
    EXPECT_EQ(r.rc, 2) << c.what << ": " << r.out;
    EXPECT_NE(r.out.find(c.expect), std::string::npos) << c.what << ": " << r.out;
    EXPECT_EQ(r.out.find("all nodes ready"), std::string::npos) << c.what << ": " << r.out;
    EXPECT_FALSE(fs::exists(d / "out/v.h5.partial.h5") || fs::exists(d / "out/v.h5"));
    EXPECT_LT(s, 10.0) << c.what;
    std::printf("refused (%s) in %.2f s: %s", c.what.c_str(), s,
                r.out.substr(r.out.find("refused") == std::string::npos ? 0 : r.out.find("refused"))
                    .c_str());
  }
  EXPECT_EQ(Leftovers(), "");
}

TEST(MultiHost, PrintCommandsGivesEachHostsCommandsAndStartsNothing) {
  NEED_HOSTS();
  const fs::path d = Dir("print");
  std::ofstream(d / "hosts.toml") << HostsFile(Three(), kNodes);
  const auto r = Shell(kSsh + Launch(d, "--hosts hosts.toml --print-commands", "v"));
  EXPECT_EQ(r.rc, 0) << r.out;
  for (const std::string& s : std::vector<std::string>{
           "# on host b (ssh " + Prefix() + "-h2):", "/dem_node/dem_node --scene v.toml --url",
           "/coordinator/coordinator --scene v.toml", "iface=eth0", "--host c --run-id",
           "# The run's key is "})
    EXPECT_NE(r.out.find(s), std::string::npos) << s << "\n" << r.out;
  EXPECT_FALSE(fs::exists(d / "out"));
  EXPECT_EQ(Leftovers(), "");
}

}  // namespace
}  // namespace gleb
