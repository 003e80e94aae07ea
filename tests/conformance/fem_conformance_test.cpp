// Protocol conformance of a fem_node (docs/protocol.md, issue 4 item 3): a scripted
// coordinator and a DEM stand-in replaying the contact loads of a real coupled run drive the
// node under test, for every built-in implementation (beam.implementation). See README.md.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <gleb/run_header_t.hpp>
#include <gleb/step_cmd_t.hpp>
#include <limits>
#include <random>
#include <sstream>

#include "common/beam_interpolation.hpp"
#include "common/node_util.hpp"
#include "tests/conformance/harness.hpp"
#include "tests/reference/point_mass_modal.hpp"

namespace gleb::conformance {
namespace {

/// Process mode (GLEB_FEM_NODE set): re-run this test program inside a private network
/// namespace, loopback up and multicast routed to it, so udpm (ttl=0) stays private.
class NetnsEnvironment : public ::testing::Environment {
 public:
  void SetUp() override {
    if (!NodeUnderTest::ProcessMode() || std::getenv("GLEB_IN_NETNS")) return;
    std::ifstream f("/proc/self/cmdline", std::ios::binary);
    std::string all((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    std::vector<std::string> args;
    std::string cur;
    for (char c : all) {
      if (c == '\0') {
        args.push_back(cur);
        cur.clear();
      } else {
        cur += c;
      }
    }
    char exe[4096];
    const ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (n <= 0 || args.empty()) return;
    exe[n] = '\0';
    std::vector<std::string> cmd = {"unshare",
                                    geteuid() == 0 ? "-n" : "-rn",
                                    "env",
                                    "GLEB_IN_NETNS=1",
                                    "bash",
                                    "-c",
                                    "ip link set lo up && ip route add 224.0.0.0/4 dev lo && "
                                    "exec \"$0\" \"$@\"",
                                    exe};
    for (size_t i = 1; i < args.size(); ++i) cmd.push_back(args[i]);
    std::vector<char*> argv;
    for (auto& a : cmd) argv.push_back(a.data());
    argv.push_back(nullptr);
    std::fflush(stdout);
    std::fflush(stderr);
    execvp("unshare", argv.data());
    std::fprintf(stderr, "[conformance] could not re-run under unshare -n\n");
    std::_Exit(2);
  }
};
const auto* const kNetns = ::testing::AddGlobalTestEnvironment(new NetnsEnvironment);

const Millis kQuiet(300);    // "nothing more arrives": several times a step's wall time
const Millis kPrompt(2000);  // "promptly": the reference node needs a few ms
const Millis kReply(5000);   // an answer that must come (errors, DONE)

class FemConformance : public ::testing::TestWithParam<std::string> {
 protected:
  std::string impl() const { return GetParam(); }
  Config config() const { return ConfigFor(impl()); }
  bool compliant() const { return config() == Config::kImplicit; }
  const LoadRecord& rec() const { return RecordedLoads(config()); }

  Scene NewScene(const std::string& tag, int timeout_ms = 1000, int max_tries = 8) const {
    SceneOptions o;
    o.implementation = impl();
    o.config = config();
    o.tag = tag;
    o.timeout_ms = timeout_ms;
    o.max_tries = max_tries;
    return MakeScene(o);
  }

  /// A clean run of steps 0 .. n-1: the raw BEAM_STATE 1 .. n.
  std::vector<BusMessage> CleanRun(const Scene& s, int64_t n) const {
    NodeUnderTest node(s);
    Driver d(&node, s, rec());
    auto st = d.StartUp();
    if (!st.ready) throw std::runtime_error("clean run: " + st.error);
    auto out = d.Run(0, n);
    d.SendStop(true, "clean run done");
    node.WaitExit(kPrompt);
    return out;
  }

  static int64_t StepOf(const BusMessage& m) { return DecodeOrDie<beam_state_t>(m).step; }
};

std::string ParamName(const ::testing::TestParamInfo<std::string>& i) {
  std::string n = i.param;
  std::replace(n.begin(), n.end(), '-', '_');
  return n;
}

bool ContainsNoCase(std::string hay, std::string needle) {
  auto lower = [](std::string& x) {
    for (char& c : x) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  };
  lower(hay);
  lower(needle);
  return hay.find(needle) != std::string::npos;
}

/// The states in `rs` (BEAM_STATE only), by step.
std::vector<int64_t> StateSteps(const std::vector<Received>& rs) {
  std::vector<int64_t> out;
  for (const auto& r : rs)
    if (r.name == kBeamState) out.push_back(DecodeOrDie<beam_state_t>(r.raw).step);
  return out;
}

std::string ModelProblems(const beam_model_t& m, const Scene& s) {
  std::ostringstream e;
  if (m.step != 0) e << "step " << m.step << "; ";
  if (m.run_id != s.run_id) e << "run_id '" << m.run_id << "'; ";
  if (m.implementation != s.beam.implementation)
    e << "implementation '" << m.implementation << "'; ";
  const std::string interpolation =
      s.beam.theory == "timoshenko" ? kTimoshenkoInterdependentWPsi : kHermiteCubicWdWdx;
  if (m.interpolation != interpolation) e << "interpolation '" << m.interpolation << "'; ";
  if (m.num_nodes < 2 || static_cast<int>(m.x.size()) != m.num_nodes)
    e << "num_nodes " << m.num_nodes << " with " << m.x.size() << " x; ";
  for (size_t i = 1; i < m.x.size(); ++i)
    if (!(m.x[i] > m.x[i - 1])) {
      e << "x not increasing at " << i << "; ";
      break;
    }
  if (!m.x.empty() &&
      (std::fabs(m.x.front()) > 1e-12 || std::fabs(m.x.back() - s.beam.length) > 1e-12))
    e << "x spans [" << m.x.front() << ", " << m.x.back() << "], the beam [0, " << s.beam.length
      << "]; ";
  if (std::fabs(m.half_thickness - 0.5 * s.beam.thickness) > 1e-15)
    e << "half_thickness " << m.half_thickness << "; ";
  if (m.num_dof != 0 && m.num_dof != 2 * m.num_nodes) e << "num_dof " << m.num_dof << "; ";
  if (static_cast<int>(m.compliance.size()) != m.num_dof) e << "compliance rows; ";
  // velocity_factor belongs to the compliance: meaningful (and required finite) with it only.
  bool finite = m.num_dof == 0 || std::isfinite(m.velocity_factor);
  bool positive_diag = m.num_dof == 0;
  for (int i = 0; i < static_cast<int>(m.compliance.size()); ++i) {
    if (static_cast<int>(m.compliance[i].size()) != m.num_dof) e << "compliance row " << i << "; ";
    for (double g : m.compliance[i]) finite = finite && std::isfinite(g);
    if (i < static_cast<int>(m.compliance[i].size())) {
      if (m.compliance[i][i] < 0) e << "negative compliance diagonal at " << i << "; ";
      if (m.compliance[i][i] > 0) positive_diag = true;
    }
  }
  if (!finite) e << "non-finite compliance or velocity_factor; ";
  if (!positive_diag) e << "compliance without a positive diagonal entry; ";
  return e.str();
}

// ---------------------------------------------------------------------------------------------
// 1. Start-up

TEST_P(FemConformance, StartUpAnswersHeaderWithModelAndStateThenReadyAfterInitialLoad) {
  const Scene s = NewScene("confstartup");
  NodeUnderTest node(s);
  Driver d(&node, s, rec());
  auto r = d.StartUp();
  ASSERT_TRUE(r.ready) << r.error;
  EXPECT_FALSE(r.ready_before_load) << "READY before the initial CONTACT_LOAD -1 was sent";
  // What arrives just after READY still belongs to the answer to CONTACT_LOAD -1.
  for (const auto& m : d.Collect(Millis(200))) {
    if (m.name == kBeamModel) r.models_after_load.push_back(DecodeOrDie<beam_model_t>(m.raw));
    if (m.name == kBeamState) r.states_after_load.push_back(DecodeOrDie<beam_state_t>(m.raw));
  }
  ASSERT_FALSE(r.models_before_load.empty()) << "no BEAM_MODEL in answer to HEADER";
  ASSERT_FALSE(r.states_before_load.empty()) << "no BEAM_STATE 0 in answer to HEADER";
  ASSERT_FALSE(r.models_after_load.empty()) << "BEAM_MODEL not re-sent after CONTACT_LOAD -1";
  ASSERT_FALSE(r.states_after_load.empty()) << "BEAM_STATE 0 not re-sent after CONTACT_LOAD -1";

  const beam_model_t& m0 = r.models_before_load.front();
  for (const auto* list : {&r.models_before_load, &r.models_after_load})
    for (const auto& m : *list)
      if (!std::isfinite(m.velocity_factor))
        std::printf("[%s] note: BEAM_MODEL (num_dof %d) carries velocity_factor = %g\n",
                    impl().c_str(), m.num_dof, m.velocity_factor);
  for (const auto* list : {&r.models_before_load, &r.models_after_load})
    for (const auto& m : *list) {
      EXPECT_EQ(ModelProblems(m, s), "");
      EXPECT_EQ(m.num_nodes, m0.num_nodes) << "the model changed";
      EXPECT_EQ(m.x, m0.x) << "the model changed";
      if (impl() == "central-difference") {
        EXPECT_EQ(m.num_dof, 0) << "explicit: no compliance";
      }
    }
  if (compliant()) {
    const beam_model_t& m = r.models_after_load.back();
    EXPECT_EQ(m.num_dof, 2 * m.num_nodes) << "serial-compliant needs the step's compliance";
    EXPECT_GT(m.velocity_factor, 0.0);
  }
  for (const auto& b : r.states_before_load) {
    EXPECT_EQ(b.step, 0);
    EXPECT_EQ(CheckStateShape(b, s.run_id, m0.num_nodes, false), "");
  }
  for (const auto& b : r.states_after_load) {
    EXPECT_EQ(b.step, 0) << "a state other than 0 before any STEP";
    EXPECT_EQ(CheckStateShape(b, s.run_id, m0.num_nodes, compliant()), "")
        << "BEAM_STATE 0 after CONTACT_LOAD -1" << (compliant() ? " (with prediction)" : "");
  }
  const node_status_t& st = r.ready_status;
  EXPECT_EQ(st.node, "fem_node");
  EXPECT_EQ(st.run_id, s.run_id);
  EXPECT_EQ(st.scene_hash, s.hash);
  EXPECT_EQ(st.step, -1);
  std::printf("[%s] ready after %d HEADERs; %zu + %zu models, num_dof %d; %s\n", impl().c_str(),
              r.headers_sent, r.models_before_load.size(), r.models_after_load.size(),
              r.models_after_load.back().num_dof, NodeUnderTest::Describe().c_str());
}

// ---------------------------------------------------------------------------------------------
// 2. Lockstep

TEST_P(FemConformance, LockstepEachStepYieldsExactlyTheNextState) {
  const Scene s = NewScene("conflockstep");
  NodeUnderTest node(s);
  Driver d(&node, s, rec());
  auto r = d.StartUp();
  ASSERT_TRUE(r.ready) << r.error;
  const int nodes = r.models_before_load.front().num_nodes;
  for (int64_t k : StateSteps(d.Collect(kQuiet)))
    EXPECT_EQ(k, 0) << "BEAM_STATE " << k << " before any STEP";
  const size_t h0 = d.history().size();
  const auto t0 = Clock::now();
  for (int64_t st = 0; st < s.num_steps; ++st) {
    auto got = d.Step(st);
    ASSERT_TRUE(got) << "no BEAM_STATE " << st + 1 << " for STEP " << st;
    const auto b = DecodeOrDie<beam_state_t>(got->raw);
    ASSERT_EQ(CheckStateShape(b, s.run_id, nodes, compliant()), "") << "BEAM_STATE " << st + 1;
    if (st < 5) {  // nothing more comes for this step
      for (int64_t k : StateSteps(d.Collect(Millis(30))))
        EXPECT_EQ(k, st + 1) << "unasked BEAM_STATE after STEP " << st;
    }
  }
  const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
  for (int64_t k : StateSteps(d.Collect(kQuiet)))
    EXPECT_LE(k, s.num_steps) << "BEAM_STATE " << k << " was never asked for";
  // Every result exactly once, in order (no re-sent STEP was needed: each STEP s got one
  // BEAM_STATE s+1).
  std::vector<int64_t> seen;
  for (size_t i = h0; i < d.history().size(); ++i)
    if (d.history()[i].name == kBeamState)
      seen.push_back(DecodeOrDie<beam_state_t>(d.history()[i].raw).step);
  if (d.resends() == 0) {
    ASSERT_EQ(static_cast<int64_t>(seen.size()), s.num_steps);
    for (int64_t k = 0; k < s.num_steps; ++k) EXPECT_EQ(seen[k], k + 1);
  }
  d.SendStop(true, "done");
  EXPECT_TRUE(d.WaitForStatus(node_status_t::DONE, kReply));
  EXPECT_EQ(node.WaitExit(kPrompt), std::optional<int>(0));
  std::printf("[%s] %lld steps in %.3f s (%.1f us per step), %d re-sent STEPs\n", impl().c_str(),
              static_cast<long long>(s.num_steps), wall, 1e6 * wall / s.num_steps, d.resends());
}

// ---------------------------------------------------------------------------------------------
// 3. Idempotent resend

TEST_P(FemConformance, ResentStepRepublishesTheCachedResultWithoutAdvancing) {
  const Scene s = NewScene("confresend");
  const int64_t n = 20;
  const auto clean = CleanRun(s, n);
  ASSERT_EQ(static_cast<int64_t>(clean.size()), n);
  NodeUnderTest node(s);
  Driver d(&node, s, rec());
  auto r = d.StartUp();
  ASSERT_TRUE(r.ready) << r.error;
  for (int64_t st = 0; st < n; ++st) {
    auto got = d.Step(st);
    ASSERT_TRUE(got) << "STEP " << st;
    EXPECT_TRUE(got->raw.data == clean[st].data) << "BEAM_STATE " << st + 1 << " differs";
    if (st == 0 || st == 3 || st == 7 || st == 12) {
      for (int attempt = 1; attempt <= 2; ++attempt) {
        d.SendStep(st, attempt);
        auto again = d.WaitForState(st + 1, kPrompt);
        ASSERT_TRUE(again) << "no re-sent BEAM_STATE " << st + 1 << " for STEP " << st
                           << " attempt " << attempt;
        EXPECT_TRUE(again->raw.data == got->raw.data)
            << "re-sent BEAM_STATE " << st + 1 << " is not byte-for-byte the first";
      }
      d.SendLoad(st);  // the DEM's re-sent result: a duplicate, ignored silently
      for (int64_t k : StateSteps(d.Collect(Millis(100))))
        EXPECT_EQ(k, st + 1) << "the node advanced on a re-sent STEP " << st;
    }
  }
  d.SendStop(true, "done");
  auto done = d.WaitForStatus(node_status_t::DONE, kReply);
  ASSERT_TRUE(done);
  EXPECT_EQ(DecodeOrDie<node_status_t>(done->raw).dropped, 0)
      << "duplicates of steps already used are ignored silently, not counted";
  EXPECT_EQ(node.WaitExit(kPrompt), std::optional<int>(0));
}

// ---------------------------------------------------------------------------------------------
// 4. Lost input

TEST_P(FemConformance, WithheldLoadHoldsTheStepUntilItArrives) {
  const Scene s = NewScene("conflost");
  const int64_t n = 8, lost = 3;
  const auto clean = CleanRun(s, n);
  ASSERT_EQ(static_cast<int64_t>(clean.size()), n);
  NodeUnderTest node(s);
  Driver d(&node, s, rec());
  auto r = d.StartUp();
  ASSERT_TRUE(r.ready) << r.error;
  for (int64_t st = 0; st < lost; ++st) ASSERT_TRUE(d.Step(st)) << "STEP " << st;
  d.SendStep(lost, 0);  // ... and CONTACT_LOAD `lost` is "lost"
  for (int64_t k : StateSteps(d.Collect(Millis(500))))
    EXPECT_NE(k, lost + 1) << "advanced to " << k << " without CONTACT_LOAD " << lost;
  // The coordinator re-sends STEP: a node still waiting for input re-sends its last state.
  d.SendStep(lost, 1);
  const auto resent = d.Collect(kQuiet);
  const auto steps = StateSteps(resent);
  EXPECT_NE(std::find(steps.begin(), steps.end(), lost), steps.end())
      << "no BEAM_STATE " << lost << " re-sent on the re-sent STEP " << lost;
  for (int64_t k : steps) EXPECT_EQ(k, lost) << "unexpected BEAM_STATE " << k;
  for (const auto& m : resent) {
    if (m.name == kBeamState) {
      EXPECT_TRUE(m.raw.data == clean[lost - 1].data) << "the re-sent state is not the cached one";
    }
  }
  d.SendLoad(lost);
  auto got = d.WaitForState(lost + 1, kPrompt);
  ASSERT_TRUE(got) << "no BEAM_STATE " << lost + 1 << " once CONTACT_LOAD " << lost << " arrived";
  EXPECT_TRUE(got->raw.data == clean[lost].data) << "BEAM_STATE " << lost + 1 << " differs";
  for (int64_t st = lost + 1; st < n; ++st) {
    auto g = d.Step(st);
    ASSERT_TRUE(g) << "STEP " << st;
    EXPECT_TRUE(g->raw.data == clean[st].data) << "BEAM_STATE " << st + 1 << " differs";
  }
}

// ---------------------------------------------------------------------------------------------
// 5. Foreign and malformed messages

TEST_P(FemConformance, ForeignAndMalformedMessagesAreIgnoredAndCounted) {
  const Scene s = NewScene("confforeign");
  const int64_t n = 20;
  const auto clean = CleanRun(s, n);
  ASSERT_EQ(static_cast<int64_t>(clean.size()), n);
  NodeUnderTest node(s);
  Driver d(&node, s, rec());
  auto r = d.StartUp();
  ASSERT_TRUE(r.ready) << r.error;
  std::mt19937_64 rng(20240604);
  auto random_bytes = [&] {
    std::vector<uint8_t> b(1 + rng() % 300);
    for (auto& x : b) x = static_cast<uint8_t>(rng());
    return b;
  };
  auto encode = [](const auto& msg) {
    std::vector<uint8_t> b(static_cast<size_t>(msg.getEncodedSize()));
    msg.encode(b.data(), 0, static_cast<int>(b.size()));
    return b;
  };
  int64_t injected = 0;
  for (int64_t st = 0; st < n; ++st) {
    d.SendStep(st, 0);
    contact_load_t l = d.Load(st);
    switch (st % 7) {
      case 0: {  // another run's load for this very step, with other values
        contact_load_t o = l;
        o.run_id = "someoneelse";
        for (double& f : o.force) f = -3 * f + 1e-3;
        d.SendLoad(o);
        break;
      }
      case 1: {  // consistent LCM arrays, but not this beam's node count
        contact_load_t o = l;
        o.num_nodes = l.num_nodes - 1;
        o.force.pop_back();
        o.moment.pop_back();
        d.SendLoad(o);
        break;
      }
      case 2: {  // a truncated message: does not decode
        auto b = encode(l);
        b.resize(b.size() / 2);
        d.SendRaw(kContactLoad, b);
        break;
      }
      case 3:  // random bytes on every input channel
        d.SendRaw(kContactLoad, random_bytes());
        d.SendRaw(kStep, random_bytes());
        d.SendRaw(kHeader, random_bytes());
        injected += 2;
        break;
      case 4: {  // another run's STOP and HEADER (with another scene) on this run's channels
        step_cmd_t c;
        c.step = st;
        c.run_id = "someoneelse";
        c.action = step_cmd_t::ACTION_STOP;
        c.attempt = 0;
        c.record = 0;
        c.ok = 0;
        c.reason = "not yours";
        d.SendRaw(kStep, encode(c));
        run_header_t h;
        h.step = -1;
        h.run_id = "someoneelse";
        h.scene_hash = "0123456789abcdef";
        h.window = 1;
        h.num_steps = 1;
        h.substeps = 1;
        d.SendRaw(kHeader, encode(h));
        injected += 1;
        break;
      }
      case 5: {  // a load from the future, with wrong values
        contact_load_t o = d.Load(std::min(st + 3, s.num_steps - 1));
        o.step = st + 3;
        for (double& f : o.force) f = 7.0;
        d.SendLoad(o);
        break;
      }
      default: {  // this run's load with a foreign node count AND another run id
        contact_load_t o = l;
        o.run_id = "x";
        o.num_nodes = 3;
        o.force.assign(3, 1.0);
        o.moment.assign(3, 0.0);
        d.SendLoad(o);
        break;
      }
    }
    ++injected;
    d.SendLoad(l);
    auto got = d.WaitForState(st + 1, kPrompt);
    ASSERT_TRUE(got) << "the node stopped stepping at STEP " << st << " (case " << st % 7 << ")";
    EXPECT_TRUE(got->raw.data == clean[st].data)
        << "BEAM_STATE " << st + 1 << " changed by the message of case " << st % 7;
  }
  d.SendStop(true, "done");
  auto done = d.WaitForStatus(node_status_t::DONE, kReply);
  ASSERT_TRUE(done) << "no DONE";
  const auto st = DecodeOrDie<node_status_t>(done->raw);
  EXPECT_GT(st.dropped, 0);
  EXPECT_EQ(st.dropped, injected) << "every foreign or malformed message is counted once";
  EXPECT_EQ(node.WaitExit(kPrompt), std::optional<int>(0));
  std::printf("[%s] %lld foreign/malformed messages injected, DONE reports %lld dropped\n",
              impl().c_str(), static_cast<long long>(injected), static_cast<long long>(st.dropped));
}

// ---------------------------------------------------------------------------------------------
// 6. Errors

TEST_P(FemConformance, NonFiniteLoadIsDroppedAndCountedAndTheNodeGoesOn) {
  // Anyone on the bus can send a NaN: it must not stop the run (docs/protocol.md, "Malformed
  // messages"). The node drops it, counts it, and answers the real load of the same step.
  const Scene s = NewScene("confnan");
  NodeUnderTest node(s);
  Driver d(&node, s, rec());
  auto r = d.StartUp();
  ASSERT_TRUE(r.ready) << r.error;
  const int64_t bad = 5;
  for (int64_t st = 0; st < bad; ++st) ASSERT_TRUE(d.Step(st)) << "STEP " << st;
  d.SendStep(bad, 0);
  contact_load_t l = d.Load(bad);
  l.force[MidspanNode(r.models_before_load.front())] = std::numeric_limits<double>::quiet_NaN();
  std::vector<uint8_t> raw(static_cast<size_t>(l.getEncodedSize()));
  l.encode(raw.data(), 0, static_cast<int>(raw.size()));
  d.SendRaw(kContactLoad, raw);  // raw: the bus itself refuses to send a NaN
  EXPECT_FALSE(d.WaitForStatus(node_status_t::ERROR, Millis(300)))
      << "a NaN from the bus stopped the node";
  EXPECT_FALSE(d.WaitForState(bad + 1, Millis(1))) << "a state computed from the NaN load";
  d.SendLoad(bad);
  ASSERT_TRUE(d.WaitForState(bad + 1, kReply)) << "no state after the real load";
  ASSERT_TRUE(d.Step(bad + 1)) << "STEP " << bad + 1;
  d.SendStop(true, "done");
  auto done = d.WaitForStatus(node_status_t::DONE, kReply);
  ASSERT_TRUE(done);
  const auto st = DecodeOrDie<node_status_t>(done->raw);
  EXPECT_GE(st.dropped, 1) << "the NaN load was not counted";
  EXPECT_EQ(node.WaitExit(kPrompt), std::optional<int>(0));
}

TEST_P(FemConformance, HeaderOfAnotherSceneIsReportedAsError) {
  const Scene s = NewScene("confhash");
  NodeUnderTest node(s);
  Driver d(&node, s, rec());
  const auto deadline = Clock::now() + kReply;
  std::optional<Received> err;
  while (!err && Clock::now() < deadline) {  // HEADER every 100 ms, as the coordinator does
    d.SendHeader("00000000deadbeef");
    err = d.WaitForStatus(node_status_t::ERROR, Millis(100));
  }
  ASSERT_TRUE(err) << "no STATUS ERROR for a HEADER with another scene hash";
  const auto st = DecodeOrDie<node_status_t>(err->raw);
  EXPECT_TRUE(ContainsNoCase(st.text, "scene") || ContainsNoCase(st.text, "hash")) << st.text;
  for (const auto& m : d.history()) {
    if (m.name == kStatus) {
      EXPECT_NE(int{DecodeOrDie<node_status_t>(m.raw).state}, int{node_status_t::READY});
    }
  }
}

// ---------------------------------------------------------------------------------------------
// 7. Shutdown

TEST_P(FemConformance, StopEndsTheNodeWithDoneAndExitZero) {
  const Scene s = NewScene("confstop");
  NodeUnderTest node(s);
  Driver d(&node, s, rec());
  auto r = d.StartUp();
  ASSERT_TRUE(r.ready) << r.error;
  for (int64_t st = 0; st < 10; ++st) ASSERT_TRUE(d.Step(st)) << "STEP " << st;
  const auto t0 = Clock::now();
  d.SendStop(true, "end of run");
  auto done = d.WaitForStatus(node_status_t::DONE, kPrompt);
  ASSERT_TRUE(done) << "no STATUS DONE within " << kPrompt.count() << " ms of STOP";
  const auto st = DecodeOrDie<node_status_t>(done->raw);
  EXPECT_EQ(st.node, "fem_node");
  EXPECT_EQ(st.run_id, s.run_id);
  EXPECT_EQ(st.dropped, 0);
  const auto rc = node.WaitExit(kPrompt);
  const double el = std::chrono::duration<double>(Clock::now() - t0).count();
  ASSERT_TRUE(rc) << "the node still runs " << kPrompt.count() << " ms after STOP";
  EXPECT_EQ(*rc, 0);
  std::printf("[%s] STOP -> DONE and exit %d in %.1f ms\n", impl().c_str(), *rc, 1e3 * el);
}

TEST_P(FemConformance, WithoutCoordinatorTheNodeExitsAfterItsHeartbeatTimeout) {
  // timeout_ms * (max_tries + 4) + 2 s = 100 ms * 5 + 2 s = 2.5 s.
  const Scene s = NewScene("confheartbeat", 100, 1);
  const double hb = HeartbeatTimeout(s).count() / 1000.0;
  NodeUnderTest node(s);
  const auto rc = node.WaitExit(HeartbeatTimeout(s) + Millis(2500));
  const double el = node.Age();
  ASSERT_TRUE(rc) << "still running " << el << " s after start, heartbeat timeout " << hb << " s";
  EXPECT_EQ(*rc, 3) << "docs/protocol.md: the node exits with code 3";
  EXPECT_GE(el, hb - 0.2) << "exited before its heartbeat timeout";
  std::printf("[%s] no coordinator: exit %d after %.2f s (heartbeat timeout %.2f s)\n",
              impl().c_str(), *rc, el, hb);
}

TEST_P(FemConformance, CoordinatorVanishingMidRunEndsTheNodeAfterItsHeartbeatTimeout) {
  const Scene s = NewScene("confvanish", 100, 1);
  const double hb = HeartbeatTimeout(s).count() / 1000.0;
  NodeUnderTest node(s);
  Driver d(&node, s, rec());
  auto r = d.StartUp();
  ASSERT_TRUE(r.ready) << r.error;
  for (int64_t st = 0; st < 5; ++st) ASSERT_TRUE(d.Step(st)) << "STEP " << st;
  const auto t0 = Clock::now();
  const auto rc = node.WaitExit(HeartbeatTimeout(s) + Millis(2500));
  const double el = std::chrono::duration<double>(Clock::now() - t0).count();
  ASSERT_TRUE(rc) << "still running " << el << " s after the last STEP";
  EXPECT_EQ(*rc, 3);
  EXPECT_GE(el, hb - 0.2);
}

// ---------------------------------------------------------------------------------------------
// Known deviations of the built-in node from docs/protocol.md (see README.md, "Known
// failures"):  so the suite passes; run them with --gtest_also_run_disabled_tests.

/// Lockstep run of steps 0 .. n-1 with `loads`; the raw BEAM_STATE 1 .. n.
std::vector<BusMessage> RunWith(const Scene& s, const LoadRecord& loads, int64_t n) {
  NodeUnderTest node(s);
  Driver d(&node, s, loads);
  auto st = d.StartUp();
  if (!st.ready) throw std::runtime_error("run: " + st.error);
  auto out = d.Run(0, n);
  d.SendStop(true, "done");
  node.WaitExit(kPrompt);
  return out;
}

int64_t FirstDifference(const std::vector<BusMessage>& a, const std::vector<BusMessage>& b) {
  for (size_t k = 0; k < std::min(a.size(), b.size()); ++k)
    if (a[k].data != b[k].data) return static_cast<int64_t>(k);
  return a.size() == b.size() ? -1 : static_cast<int64_t>(std::min(a.size(), b.size()));
}

// docs/protocol.md "Parallel: the FEM uses CONTACT_LOAD s-1" (docs/coupling.md: "the previous
// window's load"): a parallel run must be bitwise the serial run fed the loads shifted by one
// window, L'(s) = L(s-1), whose STEP 0 uses CONTACT_LOAD -1 (the load at t = 0).
TEST_P(FemConformance, ParallelSchemeAdvancesWithThePreviousWindowsLoad) {
  const int64_t n = 50;
  auto scene = [&](const char* scheme) {
    SceneOptions o;
    o.implementation = impl();
    o.config = config();
    o.tag = "confparallel";  // the same run id: the states compare byte for byte
    o.scheme = scheme;
    return MakeScene(o);
  };
  const Scene par = scene("parallel"), ser = scene("serial");
  const auto a = RunWith(par, rec(), n);
  LoadRecord shifted = rec();
  for (int64_t k = 0; k < shifted.num_steps; ++k) {
    shifted.loads[k] = rec().loads.at(k - 1);
    shifted.loads[k].step = k;
  }
  const auto b = RunWith(ser, shifted, n);
  ASSERT_EQ(static_cast<int64_t>(a.size()), n);
  ASSERT_EQ(static_cast<int64_t>(b.size()), n);
  const int64_t first = FirstDifference(a, b);
  if (first >= 0) {
    // Diagnose: is it the serial run whose STEP 0 has no contact load at all?
    LoadRecord zero0 = shifted;
    for (double& f : zero0.loads[0].force) f = 0;
    for (double& m : zero0.loads[0].moment) m = 0;
    const auto c = RunWith(ser, zero0, n);
    ADD_FAILURE() << "parallel BEAM_STATE " << first + 1
                  << " differs from the serial run on the loads shifted by one window"
                  << (FirstDifference(a, c) < 0
                          ? "; it is bitwise the run whose STEP 0 has a ZERO contact load: the "
                            "node ignores CONTACT_LOAD -1 for STEP 0"
                          : "");
  }
}

// docs/protocol.md, "Order": under a grant of several steps the node computes data-driven,
// each step as soon as its CONTACT_LOAD is in, never beyond the grant; the states are those of
// the plain lockstep byte for byte; a resend gets every cached reply from the step before the
// one it names, without advancing.
TEST_P(FemConformance, GrantedHorizonIsComputedDataDrivenAndNeverExceeded) {
  SceneOptions o;
  o.implementation = impl();
  o.config = config();
  o.tag = "confhorizon";  // the same run id for both: the states compare byte for byte
  o.horizon = 8;
  const Scene s = MakeScene(o);
  o.horizon = 1;
  const Scene plain = MakeScene(o);
  const int64_t n = 20;
  const auto clean = CleanRun(plain, n);
  ASSERT_EQ(static_cast<int64_t>(clean.size()), n);
  NodeUnderTest node(s);
  Driver d(&node, s, rec());
  auto r = d.StartUp();
  ASSERT_TRUE(r.ready) << r.error;
  std::vector<std::vector<uint8_t>> got;
  d.SendStep(0, 0, 7);  // one grant for steps 0 .. 7, then only the DEM's loads
  for (int64_t k = 0; k < 8; ++k) {
    d.SendLoad(k);
    auto st = d.WaitForState(k + 1, kReply);
    ASSERT_TRUE(st) << "no BEAM_STATE " << k + 1 << " for CONTACT_LOAD " << k
                    << " within the grant (no STEP " << k << " sent)";
    EXPECT_TRUE(st->raw.data == clean[k].data) << "BEAM_STATE " << k + 1 << " differs";
    got.push_back(st->raw.data);
  }
  d.SendLoad(8);  // beyond the grant: held
  for (int64_t k : StateSteps(d.Collect(kQuiet)))
    EXPECT_LT(k, 9) << "BEAM_STATE " << k << " computed beyond the granted step 7";
  d.SendStep(3, 1, 10);  // the coordinator's resend: step 3 is its oldest unreported step
  std::vector<int64_t> resent;
  for (const auto& m : d.Collect(Millis(300))) {
    if (m.name != kBeamState) continue;
    const auto b = DecodeOrDie<beam_state_t>(m.raw);
    resent.push_back(b.step);
    if (b.step >= 1 && b.step <= 8) {
      EXPECT_TRUE(m.raw.data == got[b.step - 1]) << "re-sent BEAM_STATE " << b.step << " differs";
    }
  }
  // Cached replies of steps 2 .. 7 (BEAM_STATE 3 .. 8), then step 8 on the held load (9).
  EXPECT_EQ(resent, (std::vector<int64_t>{3, 4, 5, 6, 7, 8, 9}));
  int64_t granted = 10;
  for (int64_t k = 9; k < n; ++k) {
    if (k > granted) {  // as the coordinator: the next grant names the oldest unreported step
      granted = std::min(k + 7, n - 1);
      d.SendStep(k, 0, granted);
    }
    d.SendLoad(k);
    auto st = d.WaitForState(k + 1, kReply);
    ASSERT_TRUE(st) << "BEAM_STATE " << k + 1;
    EXPECT_TRUE(st->raw.data == clean[k].data) << "BEAM_STATE " << k + 1 << " differs";
  }
  d.SendStop(true, "done");
  auto done = d.WaitForStatus(node_status_t::DONE, kReply);
  ASSERT_TRUE(done);
  EXPECT_EQ(DecodeOrDie<node_status_t>(done->raw).dropped, 0);
  EXPECT_EQ(node.WaitExit(kPrompt), std::optional<int>(0));
}

// docs/protocol.md, Heartbeat: a node that hears nothing from the COORDINATOR exits; another
// run's STEP and HEADER messages (and bytes that do not decode) on its channels are dropped, not
// heard from the coordinator.
TEST_P(FemConformance, ForeignTrafficDoesNotKeepTheNodeAlive) {
  const Scene s = NewScene("confkeepalive", 100, 1);
  const double hb = HeartbeatTimeout(s).count() / 1000.0;
  NodeUnderTest node(s);
  Driver d(&node, s, rec());
  step_cmd_t c;
  c.step = 0;
  c.run_id = "someoneelse";
  c.action = step_cmd_t::ACTION_STEP;
  c.attempt = 0;
  c.record = 0;
  c.ok = 0;
  std::vector<uint8_t> b(static_cast<size_t>(c.getEncodedSize()));
  c.encode(b.data(), 0, static_cast<int>(b.size()));
  std::optional<int> rc;
  const auto limit = HeartbeatTimeout(s) + Millis(2500);
  for (int i = 0; i < limit.count() / 100 && !rc; ++i) {  // bounded: one try per 100 ms
    d.SendRaw(kStep, b);
    d.SendRaw(kHeader, {1, 2, 3});
    rc = node.WaitExit(Millis(100));
  }
  ASSERT_TRUE(rc) << "still running after " << node.Age() << " s of only foreign traffic "
                  << "(heartbeat timeout " << hb << " s)";
  EXPECT_EQ(*rc, 3);
}

// docs/protocol.md: "Dropped and counted ...: a step from the future" - also for STEP.
TEST_P(FemConformance, StepFromTheFutureIsDroppedAndCounted) {
  const Scene s = NewScene("conffuture");
  NodeUnderTest node(s);
  Driver d(&node, s, rec());
  auto r = d.StartUp();
  ASSERT_TRUE(r.ready) << r.error;
  for (int64_t st = 0; st < 3; ++st) ASSERT_TRUE(d.Step(st)) << "STEP " << st;
  d.SendStep(10, 0);
  std::string error;
  for (const auto& m : d.Collect(kQuiet)) {
    if (m.name == kStatus) {
      const auto st = DecodeOrDie<node_status_t>(m.raw);
      if (st.state == node_status_t::ERROR) error = st.text;
    }
  }
  ASSERT_EQ(error, "") << "STEP 10 at step 3 was an error, not a dropped message";
  for (int64_t st = 3; st < 6; ++st) ASSERT_TRUE(d.Step(st)) << "STEP " << st;
  d.SendStop(true, "done");
  auto done = d.WaitForStatus(node_status_t::DONE, kReply);
  ASSERT_TRUE(done);
  EXPECT_EQ(DecodeOrDie<node_status_t>(done->raw).dropped, 1);
}

// ---------------------------------------------------------------------------------------------
// 8. Results

struct Replay {
  beam_model_t model;
  std::vector<BusMessage> states;  // BEAM_STATE 0 (after CONTACT_LOAD -1), 1 .. n
  std::vector<uint8_t> model_bytes;
};

Replay FullReplay(const Scene& s, const LoadRecord& rec) {
  NodeUnderTest node(s);
  Driver d(&node, s, rec);
  auto r = d.StartUp();
  if (!r.ready) throw std::runtime_error("replay: " + r.error);
  Replay out;
  for (const auto& m : d.Collect(Millis(100)))
    if (m.name == kBeamModel) r.models_after_load.push_back(DecodeOrDie<beam_model_t>(m.raw));
  out.model = r.models_after_load.back();
  std::vector<uint8_t> mb(static_cast<size_t>(out.model.getEncodedSize()));
  out.model.encode(mb.data(), 0, static_cast<int>(mb.size()));
  out.model_bytes = mb;
  beam_state_t s0 = r.states_after_load.back();
  BusMessage m0;
  m0.data.resize(static_cast<size_t>(s0.getEncodedSize()));
  s0.encode(m0.data.data(), 0, static_cast<int>(m0.data.size()));
  out.states.push_back(m0);
  for (auto& m : d.Run(0, s.num_steps)) out.states.push_back(std::move(m));
  d.SendStop(true, "replay done");
  node.WaitExit(kPrompt);
  if (static_cast<int64_t>(out.states.size()) != s.num_steps + 1)
    throw std::runtime_error("replay stopped after " + std::to_string(out.states.size() - 1));
  return out;
}

TEST_P(FemConformance, ReplayingTheRecordedLoadsIsBitwiseDeterministic) {
  const Scene s = NewScene("confdeterminism");
  const Replay a = FullReplay(s, rec()), b = FullReplay(s, rec());
  EXPECT_TRUE(a.model_bytes == b.model_bytes) << "BEAM_MODEL differs between two runs";
  ASSERT_EQ(a.states.size(), b.states.size());
  int64_t differ = 0, first = -1;
  for (size_t k = 0; k < a.states.size(); ++k)
    if (a.states[k].data != b.states[k].data) {
      if (first < 0) first = static_cast<int64_t>(k);
      ++differ;
    }
  EXPECT_EQ(differ, 0) << "beam states differ between two replays, first at step " << first;
}

/// A point load's value at t, as the scene defines it (offset + envelope(t) sin(2 pi f t + phi)).
double SceneLoad(const LoadSpec& l, double t) {
  double env = 0;
  const auto& e = l.envelope;
  if (!e.empty()) {
    if (t <= e.front().first) {
      env = e.front().second;
    } else if (t >= e.back().first) {
      env = e.back().second;
    } else {
      for (size_t i = 1; i < e.size(); ++i)
        if (t < e[i].first) {
          env = e[i - 1].second + (e[i].second - e[i - 1].second) * (t - e[i - 1].first) /
                                      (e[i].first - e[i - 1].first);
          break;
        }
    }
  }
  return l.offset + env * (l.frequency > 0 ? std::sin(2 * M_PI * l.frequency * t + l.phase) : 1.0);
}

/// Bound on max_k |w_mid(t_k) - w_ref(t_k)| / (peak-to-peak of w_ref) over the whole replay.
/// The reference (tests/reference, analytic clamped-clamped modes, each oscillator integrated
/// exactly for the piecewise-linear load) is converged: 16 -> 32 symmetric modes moves the
/// measured errors by < 0.02 % of the peak-to-peak. What remains is the FEM's time and space
/// discretisation (measured with window 2e-5 s / 5e-7 s, 50 elements):
///  - galerkin-newmark (gamma = 1.5, beta = 0.8) is first order with numerical damping
///    ~ (gamma - 1/2) omega dt, omega_1 dt = 0.011 for the 89 Hz fundamental: measured 0.79 %;
///    bound 3 % (about 4x).
///  - newmark-average, generalized-alpha: second order, (omega_1 dt)^2 ~ 1e-4; measured 0.15 %,
///    the same for both, i.e. the floor is the higher modes the contact load excites, which no
///    scheme resolves at this window (omega dt > 1 from about the 13th mode on) and the 50-element
///    mesh; bound 1 % (about 6x).
///  - modal (10 modes, average acceleration per mode): as above plus the truncated modes' quasi-
///    static part; measured 0.20 %; bound 1 %.
///  - central-difference: second order at omega_max dt < 2 (window 5e-7 s), 1 ms replay whose
///    response is dominated by high modes; measured 0.12 %; bound 1 %.
double Tolerance(const std::string& impl) { return impl == "galerkin-newmark" ? 0.03 : 0.01; }

TEST_P(FemConformance, MidspanHistoryMatchesTheModalReference) {
  const Scene s = NewScene("confreference");
  const LoadRecord& lr = rec();
  const Replay a = FullReplay(s, lr);
  const int mid = MidspanNode(a.model);
  ASSERT_NEAR(a.model.x[mid], 0.5 * s.beam.length, 1e-12) << "no node at midspan";
  // The reference knows midspan point loads only: the recorded contact (the disk rests at
  // midspan, no friction) and the scene's load must be concentrated there.
  double fmax = 0, off = 0;
  for (const auto& [k, l] : lr.loads)
    for (int i = 0; i < l.num_nodes; ++i) {
      if (i == mid)
        fmax = std::max(fmax, std::fabs(l.force[i]));
      else
        off = std::max(off, std::fabs(l.force[i]));
      off = std::max(off, std::fabs(l.moment[i]) / s.beam.length);  // N m -> N over the span
    }
  ASSERT_GT(fmax, 0.0);
  ASSERT_LE(off, 1e-9 * fmax) << "the recorded contact is not a midspan point load";
  for (const auto& l : s.beam.loads) ASSERT_TRUE(l.type == "point" && l.x == 0.5 * s.beam.length);

  reference::PointMassBeamParams p;
  p.length = s.beam.length;
  p.thickness = s.beam.thickness;
  p.depth = s.beam.depth;
  p.density = s.beam.density;
  p.youngs_modulus = s.beam.youngs_modulus;
  p.point_mass = 0.0;
  p.gravity = s.gravity;
  p.beam_gravity = s.beam.gravity;
  p.modes = 16;
  const int64_t n = s.num_steps;
  std::vector<double> F(static_cast<size_t>(n + 1)), times(static_cast<size_t>(n + 1));
  for (int64_t k = 0; k <= n; ++k) {
    // The FEM applies CONTACT_LOAD s at t_{s+1} (and CONTACT_LOAD -1 at t = 0).
    const double t = s.time(k);
    double f = lr.loads.at(k - 1).force[mid];
    for (const auto& l : s.beam.loads) f += SceneLoad(l, t);
    F[k] = f;
    times[k] = t;
  }
  const double window = s.window;
  auto force = [&](double t) {
    const int64_t k = std::clamp<int64_t>(std::llround(t / window), 0, n);
    return F[static_cast<size_t>(k)];
  };
  const std::vector<double> ref = reference::SimulateMidspan(p, force, s.time(n), window, times);
  double lo = 1e300, hi = -1e300, err = 0, err_last = 0;
  int64_t worst = 0;
  for (int64_t k = 0; k <= n; ++k) {
    const double w = DecodeOrDie<beam_state_t>(a.states[k]).w[mid];
    lo = std::min(lo, ref[k]);
    hi = std::max(hi, ref[k]);
    const double e = std::fabs(w - ref[k]);
    if (e > err) {
      err = e;
      worst = k;
    }
    if (k == n) err_last = e;
  }
  const double rel = err / (hi - lo);
  std::printf(
      "[%s] midspan vs modal reference (16 symmetric modes) over %lld steps: peak-to-peak %.4e m, "
      "max error %.3e m = %.3f %% at step %lld (final %.3e m); tolerance %.1f %%\n",
      impl().c_str(), static_cast<long long>(n), hi - lo, err, 100 * rel,
      static_cast<long long>(worst), err_last, 100 * Tolerance(impl()));
  EXPECT_LT(rel, Tolerance(impl()));
}

/// beam_state_t's energies (docs/protocol.md) against what the harness knows: the scene's load
/// work recomputed from the published displacements, and the energy balance of the beam alone,
/// E(t) - E(0) - W_loads(t) - W_contact(t) <= 0 (no damping in this scene; the numerical damping
/// of galerkin-newmark and generalized-alpha only lowers it), with W_contact the trapezoidal
/// work of the replayed contact loads (CONTACT_LOAD s at t_{s+1}, -1 at t = 0). For the
/// average-acceleration schemes (newmark-average, modal) that balance is an exact identity of
/// the scheme: measured |D| < 1e-8 of the largest kinetic energy, i.e. round-off. Galerkin-Newmark
/// dissipates (D down to -0.14 of it); generalized-alpha's physical energy may rise slightly
/// (measured D <= 7e-5 of it); central difference conserves a modified energy (measured D in
/// [-4e-5, 0]). Bound: D <= 1 % of the largest kinetic energy (> 100x the largest measured);
/// the same trapezoidal load work to 1e-9 relative (measured: equal).
TEST_P(FemConformance, PublishedEnergyFollowsTheWorkOfTheLoads) {
  const Scene s = NewScene("confenergy");
  const LoadRecord& lr = rec();
  const Replay a = FullReplay(s, lr);
  const int mid = MidspanNode(a.model);
  for (const auto& l : s.beam.loads) ASSERT_TRUE(l.type == "point" && l.x == 0.5 * s.beam.length);
  std::vector<beam_state_t> b;
  for (const auto& m : a.states) b.push_back(DecodeOrDie<beam_state_t>(m));
  if (std::isnan(b[0].kinetic_energy)) {
    for (const auto& x : b)
      ASSERT_TRUE(std::isnan(x.kinetic_energy) && std::isnan(x.potential_energy) &&
                  std::isnan(x.load_work))
          << "energies must be all NaN (not computed) or all finite";
    GTEST_SKIP() << "the node does not publish energies (NaN): the DEM's energy guard is off";
  }
  auto applied = [&](double t) {
    double f = 0;
    for (const auto& l : s.beam.loads) f += SceneLoad(l, t);
    return f;
  };
  double w_load = 0, w_contact = 0, ke_max = 0, d_max = -1e300, d_min = 1e300, work_err = 0,
         work_max = 0;
  const double e0 = b[0].kinetic_energy + b[0].potential_energy;
  ASSERT_EQ(b[0].load_work, 0.0);
  for (int64_t k = 0; k < s.num_steps; ++k) {
    const beam_state_t &x0 = b[static_cast<size_t>(k)], &x1 = b[static_cast<size_t>(k + 1)];
    const contact_load_t &c0 = lr.loads.at(k - 1), &c1 = lr.loads.at(k);
    for (int i = 0; i < x0.num_nodes; ++i)
      w_contact += 0.5 * (c0.force[i] + c1.force[i]) * (x1.w[i] - x0.w[i]) +
                   0.5 * (c0.moment[i] + c1.moment[i]) * (x1.theta[i] - x0.theta[i]);
    w_load += 0.5 * (applied(s.time(k)) + applied(s.time(k + 1))) * (x1.w[mid] - x0.w[mid]);
    ASSERT_TRUE(std::isfinite(x1.kinetic_energy) && std::isfinite(x1.potential_energy) &&
                std::isfinite(x1.load_work))
        << "BEAM_STATE " << k + 1;
    EXPECT_GE(x1.kinetic_energy, 0.0) << "BEAM_STATE " << k + 1;
    work_err = std::max(work_err, std::fabs(x1.load_work - w_load));
    work_max = std::max(work_max, std::fabs(w_load));
    ke_max = std::max(ke_max, x1.kinetic_energy);
    const double d = x1.kinetic_energy + x1.potential_energy - e0 - x1.load_work - w_contact;
    d_max = std::max(d_max, d);
    d_min = std::min(d_min, d);
  }
  std::printf(
      "[%s] energy over %lld steps: largest kinetic %.4e J; E - E0 - W in [%.3e, %.3e] J = "
      "[%.2e, %.2e] of it; load work %.4e J, recomputed to %.1e J\n",
      impl().c_str(), static_cast<long long>(s.num_steps), ke_max, d_min, d_max, d_min / ke_max,
      d_max / ke_max, work_max, work_err);
  ASSERT_GT(ke_max, 0.0);
  EXPECT_LE(work_err, 1e-9 * work_max);
  EXPECT_LE(d_max, 0.01 * ke_max);
}

INSTANTIATE_TEST_SUITE_P(BuiltIn, FemConformance,
                         ::testing::Values("galerkin-newmark", "newmark-average",
                                           "generalized-alpha", "modal", "central-difference"),
                         ParamName);

}  // namespace
}  // namespace gleb::conformance
