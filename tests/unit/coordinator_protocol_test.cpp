// The coordinator's side of the protocol (docs/protocol.md), over an in-process memq:// bus
// with scripted stand-ins for fem_node and dem_node: a STEP without its result is re-sent and,
// after coupling.max_tries, the run stops naming the silent node; results of another run and
// malformed datagrams are dropped and counted, not taken as results; a node's ERROR stops the
// run with its text; a node that never becomes ready is named.
#include <gtest/gtest.h>

#include <atomic>
#include <functional>
#include <gleb/beam_state_t.hpp>
#include <gleb/contact_load_t.hpp>
#include <gleb/node_status_t.hpp>
#include <gleb/run_header_t.hpp>
#include <gleb/step_cmd_t.hpp>
#include <mutex>
#include <thread>

#include "common/node_util.hpp"
#include "common/scene.hpp"
#include "coordinator/coordinator.hpp"

namespace gleb {
namespace {

using Millis = std::chrono::milliseconds;

std::string Replace(std::string s, const std::string& a, const std::string& b) {
  const size_t p = s.find(a);
  EXPECT_NE(p, std::string::npos) << a;
  return p == std::string::npos ? s : s.replace(p, a.size(), b);
}

/// Three coupling steps of the soft validation scene, no logger; STEPs time out after 100 ms,
/// three tries.
Scene ThreeSteps(const std::string& run) {
  std::string t = ReadTextFile(std::string(GLEB_SOURCE_DIR) + "/scenes/validation_soft.toml");
  t = Replace(t, "name = \"validation_soft\"", "name = \"" + run + "\"");
  t = Replace(t, "duration = 1.0", "duration = 6e-5");
  t = Replace(t, "file = \"out/validation_soft.h5\"", "enabled = false");
  t = Replace(t, "timeout_ms = 1000", "timeout_ms = 100");
  t = Replace(t, "max_tries = 8", "max_tries = 3");
  return ParseScene(t, run + ".toml");
}

/// `steps` coupling steps of the soft validation scene with coupling.horizon = `horizon`.
Scene HorizonSteps(const std::string& run, int64_t steps, int64_t horizon) {
  std::string t = ReadTextFile(std::string(GLEB_SOURCE_DIR) + "/scenes/validation_soft.toml");
  t = Replace(t, "name = \"validation_soft\"", "name = \"" + run + "\"");
  t = Replace(t, "duration = 1.0", "duration = " + std::to_string(steps * 2e-5));
  t = Replace(t, "file = \"out/validation_soft.h5\"", "enabled = false");
  t = Replace(t, "timeout_ms = 1000", "timeout_ms = 100\nhorizon = " + std::to_string(horizon));
  t = Replace(t, "max_tries = 8", "max_tries = 3");
  return ParseScene(t, run + ".toml");
}

/// fem_node and dem_node as one scripted thread: READY for both on HEADER, DONE on STOP, and
/// `on_step` for every STEP. Everything the coordinator sent on STEP is kept.
class StandIns {
 public:
  using OnStep = std::function<void(StandIns&, const step_cmd_t&)>;
  StandIns(Bus* bus, const Scene& s, OnStep on_step, bool ready = true)
      : bus_(bus), s_(s), on_step_(std::move(on_step)) {
    inbox_ = bus->Subscribe({Channel(s.run_id, kHeader), Channel(s.run_id, kStep)});
    thread_ = std::thread([this, ready] {
      while (!quit_) {  // ended by the destructor
        auto m = inbox_->Pop(Millis(20));
        if (!m) continue;
        if (m->channel == Channel(s_.run_id, kHeader)) {
          if (ready)
            for (const char* n : {"fem_node", "dem_node"}) Status(n, node_status_t::READY, -1, "");
          continue;
        }
        step_cmd_t c;
        if (!Decode(*m, &c)) continue;
        {
          std::lock_guard<std::mutex> lk(mu_);
          steps_.push_back(c);
        }
        if (c.action == step_cmd_t::ACTION_STOP) {
          for (const char* n : {"fem_node", "dem_node"}) Status(n, node_status_t::DONE, c.step, "");
        } else {
          on_step_(*this, c);
        }
      }
    });
  }
  ~StandIns() {
    quit_ = true;
    thread_.join();
  }

  void Status(const char* node, int8_t state, int64_t step, const std::string& text) {
    PublishStatus(bus_, s_, node, state, step, text, 0);
  }
  void Load(int64_t k, const std::string& run_id) {
    contact_load_t l;
    l.step = k;
    l.run_id = run_id;
    l.num_nodes = 0;
    l.num_beam_contacts = 0;
    bus_->Publish(Channel(s_.run_id, kContactLoad), l);
  }
  void State(int64_t k, const std::string& run_id) {
    beam_state_t b;
    b.step = k;
    b.run_id = run_id;
    b.num_nodes = 0;
    b.kinetic_energy = b.potential_energy = b.load_work = 0;
    b.num_pred = 0;
    bus_->Publish(Channel(s_.run_id, kBeamState), b);
  }
  void Raw(const char* name) {
    const uint8_t junk[] = {0xde, 0xad, 0xbe, 0xef, 1, 2, 3};
    bus_->Publish(Channel(s_.run_id, name), junk, sizeof junk);
  }
  std::vector<step_cmd_t> steps() {
    std::lock_guard<std::mutex> lk(mu_);
    return steps_;
  }

 private:
  Bus* bus_;
  const Scene& s_;
  OnStep on_step_;
  std::shared_ptr<Inbox> inbox_;
  std::atomic<bool> quit_{false};
  std::mutex mu_;
  std::vector<step_cmd_t> steps_;
  std::thread thread_;
};

int RunCoord(Bus* bus, const Scene& s, CoordinatorStats* stats, double init_timeout_s = 5.0) {
  CoordinatorOptions o;
  o.progress = false;
  o.init_timeout_s = init_timeout_s;
  o.stats = stats;
  return RunCoordinator(bus, s, o);
}

const step_cmd_t* FindStop(const std::vector<step_cmd_t>& v) {
  for (const auto& c : v)
    if (c.action == step_cmd_t::ACTION_STOP) return &c;
  return nullptr;
}

TEST(CoordinatorProtocol, AnsweredStepsRunToTheEndWithoutResends) {
  const Scene s = ThreeSteps("fine");
  Bus bus("memq://");
  StandIns n(&bus, s, [&](StandIns& n, const step_cmd_t& c) {
    n.Load(c.step, s.run_id);
    n.State(c.step + 1, s.run_id);
  });
  CoordinatorStats st;
  EXPECT_EQ(RunCoord(&bus, s, &st), 0);
  EXPECT_EQ(st.resends, 0);
  EXPECT_EQ(st.dropped, 0);
  const auto steps = n.steps();
  ASSERT_GE(steps.size(), 4u);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(steps[k].step, k);
  const step_cmd_t* stop = FindStop(steps);
  ASSERT_TRUE(stop);
  EXPECT_EQ(stop->ok, 1);
}

TEST(CoordinatorProtocol, AStepWithoutItsResultIsResentThenTheRunStopsNamingTheSilentNode) {
  const Scene s = ThreeSteps("silent");
  Bus bus("memq://");
  StandIns n(&bus, s, [&](StandIns& n, const step_cmd_t& c) { n.Load(c.step, s.run_id); });
  CoordinatorStats st;
  EXPECT_EQ(RunCoord(&bus, s, &st), 1);
  EXPECT_EQ(st.resends, 2);
  const auto steps = n.steps();
  ASSERT_GE(steps.size(), 4u);
  for (int a = 0; a < 3; ++a) {
    EXPECT_EQ(steps[a].action, +step_cmd_t::ACTION_STEP);
    EXPECT_EQ(steps[a].step, 0);
    EXPECT_EQ(steps[a].attempt, a);
  }
  const step_cmd_t* stop = FindStop(steps);
  ASSERT_TRUE(stop);
  EXPECT_EQ(stop->ok, 0);
  EXPECT_NE(stop->reason.find("fem_node did not report step 0"), std::string::npos) << stop->reason;
  EXPECT_EQ(stop->reason.find("dem_node"), std::string::npos) << stop->reason;
  EXPECT_NE(stop->reason.find("after 3 tries of 100 ms"), std::string::npos) << stop->reason;
}

TEST(CoordinatorProtocol, ResultsOfAnotherRunAndMalformedDatagramsAreDroppedAndCounted) {
  const Scene s = ThreeSteps("foreign");
  Bus bus("memq://");
  // First try of every step: the results come with another run id, plus junk on every
  // channel the coordinator reads; the resend gets the real results.
  StandIns n(&bus, s, [&](StandIns& n, const step_cmd_t& c) {
    const std::string run = c.attempt == 0 ? "other" : s.run_id;
    if (c.attempt == 0)
      for (const char* ch : {kContactLoad, kBeamState, kStatus}) n.Raw(ch);
    n.Load(c.step, run);
    n.State(c.step + 1, run);
  });
  CoordinatorStats st;
  EXPECT_EQ(RunCoord(&bus, s, &st), 0);
  EXPECT_EQ(st.resends, 3);      // each step once: the foreign results were not taken
  EXPECT_EQ(st.dropped, 3 * 5);  // per step 2 foreign + 3 malformed
}

TEST(CoordinatorProtocol, TheGrantRunsAtMostTheHorizonAheadOfTheLastFullyReportedStep) {
  const Scene s = HorizonSteps("grant", 40, 4);
  ASSERT_EQ(s.num_steps, 40);
  Bus bus("memq://");
  // Data-driven stand-ins: every granted step is answered at once, except that the FEM's
  // first answer to step 9 is lost; the resend (attempt 1, naming step 9) brings it.
  int64_t answered = -1;
  bool lost = false;
  StandIns n(&bus, s, [&](StandIns& n, const step_cmd_t& c) {
    if (c.attempt > 0)
      for (int64_t k = c.step - 1; k <= answered; ++k) n.State(k + 1, s.run_id);
    for (int64_t k = answered + 1; k <= c.horizon; ++k) {
      n.Load(k, s.run_id);
      if (k == 9 && !lost) {
        lost = true;
      } else {
        n.State(k + 1, s.run_id);
      }
      answered = k;
    }
  });
  CoordinatorStats st;
  EXPECT_EQ(RunCoord(&bus, s, &st), 0);
  EXPECT_EQ(st.resends, 1);
  const auto steps = n.steps();
  int64_t last_horizon = -1;
  int grants = 0;
  for (const auto& c : steps) {
    if (c.action != step_cmd_t::ACTION_STEP) continue;
    ++grants;
    EXPECT_GE(c.horizon, c.step);
    EXPECT_LE(c.horizon, c.step + 3) << "STEP " << c.step << " grants beyond the horizon";
    EXPECT_LE(c.horizon, 39);
    EXPECT_GE(c.horizon, last_horizon) << "a grant was taken back";
    last_horizon = c.horizon;
    if (c.attempt > 0) {
      EXPECT_EQ(c.step, 9) << "the resend names the oldest unreported step";
      EXPECT_EQ(c.horizon, 12);  // step 8 was the last fully reported one
    }
  }
  EXPECT_EQ(last_horizon, 39);
  EXPECT_LE(grants, 40 + 1);  // at most one per fully reported step, plus the resend
}

TEST(CoordinatorProtocol, WithHorizonOneEveryStepIsItsOwnGrant) {
  const Scene s = HorizonSteps("grant1", 5, 1);
  Bus bus("memq://");
  StandIns n(&bus, s, [&](StandIns& n, const step_cmd_t& c) {
    n.Load(c.step, s.run_id);
    n.State(c.step + 1, s.run_id);
  });
  EXPECT_EQ(RunCoord(&bus, s, nullptr), 0);
  const auto steps = n.steps();
  ASSERT_GE(steps.size(), 6u);
  for (int k = 0; k < 5; ++k) {
    EXPECT_EQ(steps[k].step, k);
    EXPECT_EQ(steps[k].horizon, k);
    EXPECT_EQ(steps[k].attempt, 0);
  }
  EXPECT_EQ(steps[5].action, +step_cmd_t::ACTION_STOP);
}

TEST(CoordinatorProtocol, CouplingHorizonIsAPositiveWholeNumberOfWindowsEightByDefault) {
  EXPECT_EQ(ThreeSteps("hdefault").horizon, 8);  // the measured default (docs/protocol.md)
  EXPECT_EQ(HorizonSteps("h8", 3, 8).horizon, 8);
  for (const char* bad : {"0", "-2", "1025", "2.5"}) {
    std::string e;
    try {
      std::string t = ReadTextFile(std::string(GLEB_SOURCE_DIR) + "/scenes/validation_soft.toml");
      t = Replace(t, "max_tries = 8", std::string("max_tries = 8\nhorizon = ") + bad);
      ParseScene(t, "bad.toml");
    } catch (const SceneError& x) {
      e = x.what();
    }
    EXPECT_NE(e.find("coupling.horizon"), std::string::npos) << bad << ": " << e;
    if (std::string(bad) != "2.5") {
      EXPECT_NE(e.find(std::string("= ") + bad), std::string::npos) << e;
      EXPECT_NE(e.find("allowed 1 ... 1024"), std::string::npos) << e;
    }
  }
}

TEST(CoordinatorProtocol, ANodesErrorStopsTheRunWithItsText) {
  const Scene s = ThreeSteps("error");
  Bus bus("memq://");
  StandIns n(&bus, s, [&](StandIns& n, const step_cmd_t& c) {
    if (c.step == 1) return n.Status("dem_node", node_status_t::ERROR, 1, "disk 0 blew up");
    n.Load(c.step, s.run_id);
    n.State(c.step + 1, s.run_id);
  });
  EXPECT_EQ(RunCoord(&bus, s, nullptr), 1);
  const auto steps = n.steps();
  const step_cmd_t* stop = FindStop(steps);
  ASSERT_TRUE(stop);
  EXPECT_EQ(stop->ok, 0);
  EXPECT_NE(stop->reason.find("dem_node failed at step 1: disk 0 blew up"), std::string::npos)
      << stop->reason;
}

TEST(CoordinatorProtocol, ANodeThatNeverBecomesReadyIsNamed) {
  const Scene s = ThreeSteps("notready");
  Bus bus("memq://");
  StandIns n(
      &bus, s, [](StandIns&, const step_cmd_t&) {}, /*ready=*/false);
  EXPECT_EQ(RunCoord(&bus, s, nullptr, 0.5), 1);
  const auto steps = n.steps();
  const step_cmd_t* stop = FindStop(steps);
  ASSERT_TRUE(stop);
  EXPECT_NE(stop->reason.find("not ready after 0.5"), std::string::npos) << stop->reason;
  EXPECT_NE(stop->reason.find("dem_node, fem_node"), std::string::npos) << stop->reason;
}

TEST(CoordinatorProtocol, AReadyOfAnotherBuildIsRefusedNamingTheNodeAndItsHost) {
  const Scene s = ThreeSteps("otherbuild");
  Bus bus("memq://");
  // READY as a node of another build on another host would send it (docs/multihost.md).
  std::atomic<bool> quit{false};
  auto in = bus.Subscribe({Channel(s.run_id, kHeader)});
  std::thread t([&] {
    for (int i = 0; i < 500 && !quit; ++i) {
      if (!in->Pop(Millis(10))) continue;
      for (const char* n : {"fem_node", "dem_node"}) {
        node_status_t st;
        st.run_id = s.run_id;
        st.node = n;
        st.step = -1;
        st.state = node_status_t::READY;
        st.scene_hash = s.hash;
        st.dropped = 0;
        st.host = std::string(n) == "dem_node" ? "bighost" : HostName();
        st.protocol = std::string(n) == "dem_node" ? "0.0.9+deadbeefdeadbeef" : ProtocolId();
        bus.Publish(Channel(s.run_id, kStatus), st);
      }
    }
  });
  CoordinatorOptions o;
  o.progress = false;
  o.init_timeout_s = 2.0;
  testing::internal::CaptureStderr();
  const int rc = RunCoordinator(&bus, s, o);
  const std::string err = testing::internal::GetCapturedStderr();
  quit = true;
  t.join();
  EXPECT_EQ(rc, 1);
  EXPECT_NE(err.find("dem_node on bighost: its build speaks protocol 0.0.9+deadbeefdeadbeef, "
                     "the coordinator's " +
                     ProtocolId()),
            std::string::npos)
      << err;
}

}  // namespace
}  // namespace gleb
