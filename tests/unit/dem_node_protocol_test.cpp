// The dem_node's side of the protocol (docs/protocol.md), driven over an in-process memq://
// bus by a scripted coordinator and a FEM stand-in (a straight, still beam): a repeated STEP
// gets the cached reply and changes nothing after it; messages of another run, malformed
// datagrams and STEPs from the future are dropped and counted, not fatal; without its
// coordinator the node ends on the heartbeat timeout with a clear message; a beam whose DOFs
// are not the Hermite (w, dw/dx) ones is refused by name.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <gleb/beam_model_t.hpp>
#include <gleb/beam_state_t.hpp>
#include <gleb/contact_load_t.hpp>
#include <gleb/node_status_t.hpp>
#include <gleb/run_header_t.hpp>
#include <gleb/step_cmd_t.hpp>
#include <limits>
#include <optional>
#include <thread>

#include "common/beam_interpolation.hpp"
#include "common/node_util.hpp"
#include "common/scene.hpp"
#include "dem_node/node.hpp"

namespace gleb {
namespace {

using Millis = std::chrono::milliseconds;
using Bytes = std::vector<uint8_t>;

std::string Replace(std::string s, const std::string& a, const std::string& b) {
  const size_t p = s.find(a);
  EXPECT_NE(p, std::string::npos) << a;
  return p == std::string::npos ? s : s.replace(p, a.size(), b);
}

/// The soft validation disk resting on the beam, serial scheme (no compliance needed), no
/// logger; timeout_ms and max_tries set the node's heartbeat timeout.
Scene SoftDiskScene(const std::string& run, int timeout_ms = 1000, int max_tries = 8,
                    int horizon = 1) {
  std::string t = ReadTextFile(std::string(GLEB_SOURCE_DIR) + "/scenes/validation_soft.toml");
  t = Replace(t, "name = \"validation_soft\"", "name = \"" + run + "\"");
  t = Replace(t, "scheme = \"serial-compliant\"", "scheme = \"serial\"");
  t = Replace(t, "file = \"out/validation_soft.h5\"", "enabled = false");
  t = Replace(t, "timeout_ms = 1000", "timeout_ms = " + std::to_string(timeout_ms));
  t = Replace(
      t, "max_tries = 8",
      "max_tries = " + std::to_string(max_tries) + "\nhorizon = " + std::to_string(horizon));
  return ParseScene(t, run + ".toml");
}

/// dem_node in a thread, and the coordinator and FEM it talks to.
class DemUnderTest {
 public:
  explicit DemUnderTest(const Scene& s) : s_(s), bus_("memq://") {
    inbox_ = bus_.Subscribe({Ch(kContactLoad), Ch(kStatus)});
    thread_ = std::thread([this] { rc_ = dem::RunDemNode(&bus_, s_); });
  }
  ~DemUnderTest() {
    if (thread_.joinable()) {
      SendStop();
      thread_.join();
    }
  }

  std::string Ch(const char* n) const { return Channel(s_.run_id, n); }

  void SendHeader(const std::string& run_id) {
    run_header_t h;
    h.step = -1;
    h.run_id = run_id;
    h.scene_path = s_.path;
    h.scene_hash = s_.hash;
    h.scene_text = s_.text;
    h.version = ProtocolId();
    h.window = s_.window;
    h.num_steps = s_.num_steps;
    h.substeps = s_.substeps;
    bus_.Publish(Ch(kHeader), h);
  }
  void SendModel(const std::string& interpolation = kHermiteCubicWdWdx) {
    beam_model_t m;
    m.step = 0;
    m.run_id = s_.run_id;
    m.implementation = "stand-in";
    m.interpolation = interpolation;
    m.num_nodes = s_.beam.elements + 1;
    for (int i = 0; i < m.num_nodes; ++i) m.x.push_back(s_.beam.length * i / s_.beam.elements);
    m.half_thickness = 0.5 * s_.beam.thickness;
    m.num_dof = 0;
    m.velocity_factor = 0;
    bus_.Publish(Ch(kBeamModel), m);
  }
  /// The straight beam at rest at step k (NaN energies: the energy guard is off).
  void SendState(int64_t k, const std::string& run_id) {
    beam_state_t b;
    b.step = k;
    b.run_id = run_id;
    b.num_nodes = s_.beam.elements + 1;
    b.w.assign(b.num_nodes, 0.0);
    b.theta = b.w_dot = b.theta_dot = b.w;
    b.kinetic_energy = b.potential_energy = b.load_work = std::numeric_limits<double>::quiet_NaN();
    b.num_pred = 0;
    bus_.Publish(Ch(kBeamState), b);
  }
  void SendStep(int64_t k, int attempt, const std::string& run_id, int64_t horizon = -1) {
    step_cmd_t c;
    c.step = k;
    c.horizon = horizon < 0 ? k : horizon;
    c.run_id = run_id;
    c.action = step_cmd_t::ACTION_STEP;
    c.attempt = attempt;
    c.record = 0;
    c.ok = 1;
    bus_.Publish(Ch(kStep), c);
  }
  void SendStop() {
    step_cmd_t c;
    c.step = -1;
    c.horizon = -1;
    c.run_id = s_.run_id;
    c.action = step_cmd_t::ACTION_STOP;
    c.attempt = 0;
    c.record = 0;
    c.ok = 1;
    bus_.Publish(Ch(kStep), c);
  }
  void SendRaw(const char* name, const Bytes& b) { bus_.Publish(Ch(name), b.data(), b.size()); }

  /// The raw CONTACT_LOAD of step k, or nullopt after `timeout`.
  std::optional<Bytes> WaitLoad(int64_t k, Millis timeout = Millis(5000)) {
    const auto m = WaitFor(kContactLoad, timeout, [k](const BusMessage& m) {
      contact_load_t l{};
      return Decode(m, &l) && l.step == k;
    });
    if (!m) return std::nullopt;
    return m->data;
  }
  std::optional<node_status_t> WaitStatus(int8_t state, Millis timeout = Millis(5000)) {
    const auto m = WaitFor(kStatus, timeout, [state](const BusMessage& m) {
      node_status_t st{};
      return Decode(m, &st) && st.state == state;
    });
    if (!m) return std::nullopt;
    node_status_t st{};
    Decode(*m, &st);
    return st;
  }
  /// HEADER, BEAM_MODEL and BEAM_STATE 0 every 100 ms as the coordinator and the FEM send them
  /// (the node subscribes when its thread starts), until READY.
  bool StartUp() {
    for (int i = 0; i < 50; ++i) {  // 5 s at most
      SendHeader(s_.run_id);
      SendModel();
      SendState(0, s_.run_id);
      if (WaitStatus(node_status_t::READY, Millis(100))) return true;
    }
    return false;
  }
  /// STEP k with the beam state it needs; the CONTACT_LOAD k it answers with.
  std::optional<Bytes> Step(int64_t k) {
    SendStep(k, 0, s_.run_id);
    if (k > 0) SendState(k, s_.run_id);
    return WaitLoad(k);
  }
  /// STOP; the node's exit code and its DONE status.
  std::pair<int, std::optional<node_status_t>> Stop() {
    SendStop();
    auto done = WaitStatus(node_status_t::DONE);
    thread_.join();
    return {rc_, done};
  }
  /// Waits for the node's own end (no STOP).
  int Join() {
    thread_.join();
    return rc_;
  }

 private:
  std::optional<BusMessage> WaitFor(const char* name, Millis timeout,
                                    const std::function<bool(const BusMessage&)>& pred) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {  // bounded by the deadline
      const auto left =
          std::chrono::duration_cast<Millis>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) return std::nullopt;
      auto m = inbox_->Pop(left);
      if (!m) return std::nullopt;
      if (m->channel == Ch(name) && pred(*m)) return m;
    }
  }

  Scene s_;
  Bus bus_;
  std::shared_ptr<Inbox> inbox_;
  std::thread thread_;
  int rc_ = -1;
};

TEST(DemNodeProtocol, ARepeatedStepGetsTheCachedReplyAndChangesNothingAfterIt) {
  std::vector<Bytes> plain;
  {
    DemUnderTest d(SoftDiskScene("plain"));
    ASSERT_TRUE(d.StartUp());
    for (int64_t k = 0; k < 4; ++k) {
      auto l = d.Step(k);
      ASSERT_TRUE(l) << "no CONTACT_LOAD " << k;
      plain.push_back(*l);
    }
    EXPECT_EQ(d.Stop().first, 0);
  }
  DemUnderTest d(SoftDiskScene("plain"));
  ASSERT_TRUE(d.StartUp());
  ASSERT_TRUE(d.Step(0));
  const auto first = d.Step(1);
  ASSERT_TRUE(first);
  d.SendStep(1, 1, SoftDiskScene("plain").run_id);  // the coordinator's resend
  const auto again = d.WaitLoad(1);
  ASSERT_TRUE(again) << "no cached CONTACT_LOAD 1 for the repeated STEP 1";
  EXPECT_EQ(*again, *first);
  for (int64_t k = 2; k < 4; ++k) {
    const auto l = d.Step(k);
    ASSERT_TRUE(l);
    EXPECT_EQ(*l, plain[k]) << "step " << k << " differs from the run without the repeat";
  }
  const auto [rc, done] = d.Stop();
  EXPECT_EQ(rc, 0);
  ASSERT_TRUE(done);
  EXPECT_EQ(done->dropped, 0);  // a repeat is no drop
  // The disk really moves: the loads are not all the same (so equality above means something).
  EXPECT_NE(plain[0], plain[3]);
}

TEST(DemNodeProtocol, UnderAGrantTheNodeComputesOnEachBeamStateAndNeverBeyondTheHorizon) {
  std::vector<Bytes> plain;
  {
    DemUnderTest d(SoftDiskScene("grant"));
    ASSERT_TRUE(d.StartUp());
    for (int64_t k = 0; k < 6; ++k) {
      auto l = d.Step(k);
      ASSERT_TRUE(l) << "no CONTACT_LOAD " << k;
      plain.push_back(*l);
    }
    EXPECT_EQ(d.Stop().first, 0);
  }
  const Scene s = SoftDiskScene("grant", 1000, 8, 4);
  DemUnderTest d(s);
  ASSERT_TRUE(d.StartUp());
  d.SendStep(0, 0, s.run_id, 3);  // one grant for steps 0 .. 3
  for (int64_t k = 0; k < 4; ++k) {
    if (k > 0) d.SendState(k, s.run_id);
    const auto l = d.WaitLoad(k);
    ASSERT_TRUE(l) << "no CONTACT_LOAD " << k << " within the grant";
    EXPECT_EQ(*l, plain[k]) << "step " << k << " differs from the plain lockstep";
  }
  d.SendState(4, s.run_id);
  EXPECT_FALSE(d.WaitLoad(4, Millis(300))) << "step 4 computed beyond the granted step 3";
  d.SendStep(4, 0, s.run_id, 7);
  const auto l4 = d.WaitLoad(4);
  ASSERT_TRUE(l4) << "no CONTACT_LOAD 4 after the grant up to 7";
  EXPECT_EQ(*l4, plain[4]);
  const auto [rc, done] = d.Stop();
  EXPECT_EQ(rc, 0);
  ASSERT_TRUE(done);
  EXPECT_EQ(done->dropped, 0);
}

TEST(DemNodeProtocol, MessagesOfAnotherRunAreDroppedAndCounted) {
  const Scene s = SoftDiskScene("mine");
  DemUnderTest d(s);
  ASSERT_TRUE(d.StartUp());
  d.SendStep(0, 0, "other");
  d.SendState(1, "other");
  d.SendHeader("other");
  EXPECT_FALSE(d.WaitLoad(0, Millis(300))) << "a STEP of another run was taken";
  ASSERT_TRUE(d.Step(0));
  ASSERT_TRUE(d.Step(1));
  const auto [rc, done] = d.Stop();
  EXPECT_EQ(rc, 0);
  ASSERT_TRUE(done);
  EXPECT_EQ(done->dropped, 3);
}

TEST(DemNodeProtocol, MalformedDatagramsAndStepsFromTheFutureAreDroppedAndCountedNotFatal) {
  const Scene s = SoftDiskScene("junk");
  DemUnderTest d(s);
  ASSERT_TRUE(d.StartUp());
  const Bytes junk = {0xde, 0xad, 0xbe, 0xef, 1, 2, 3};
  for (const char* ch : {kStep, kHeader, kBeamModel, kBeamState}) d.SendRaw(ch, junk);
  d.SendStep(5, 0, s.run_id);  // the node is at step 0
  EXPECT_FALSE(d.WaitLoad(5, Millis(300)));
  ASSERT_TRUE(d.Step(0)) << "the node did not go on after the junk";
  const auto [rc, done] = d.Stop();
  EXPECT_EQ(rc, 0);
  ASSERT_TRUE(done);
  EXPECT_EQ(done->dropped, 5);
}

TEST(DemNodeProtocol, WithoutItsCoordinatorTheNodeEndsOnTheHeartbeatTimeoutWithAClearMessage) {
  // Heartbeat timeout 100 ms x (1 + 4) + 2 s = 2.5 s; headers of another run do not count.
  const Scene s = SoftDiskScene("alone", 100, 1);
  ASSERT_EQ(HeartbeatTimeout(s).count(), 2500);
  testing::internal::CaptureStderr();
  const auto t0 = std::chrono::steady_clock::now();
  DemUnderTest d(s);
  for (int i = 0; i < 20; ++i) {
    d.SendHeader("other");
    std::this_thread::sleep_for(Millis(100));
  }
  const int rc = d.Join();
  const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(rc, 3);
  EXPECT_GE(el, 2.5);
  EXPECT_LT(el, 2.5 + 1.5);
  EXPECT_NE(err.find("[dem_node] no message from the coordinator for 2.5"), std::string::npos)
      << err;
  EXPECT_NE(err.find("it has vanished"), std::string::npos) << err;
}

TEST(DemNodeProtocol, ABeamOfOtherShapeFunctionsIsRefusedByName) {
  const Scene s = SoftDiskScene("timo");
  DemUnderTest d(s);
  std::optional<node_status_t> err;
  for (int i = 0; i < 50 && !err; ++i) {  // 5 s at most
    d.SendHeader(s.run_id);
    d.SendModel(kTimoshenkoInterdependentWPsi);
    err = d.WaitStatus(node_status_t::ERROR, Millis(100));
  }
  ASSERT_TRUE(err) << "no ERROR for a Timoshenko beam";
  EXPECT_NE(err->text.find("interpolation"), std::string::npos) << err->text;
  EXPECT_NE(err->text.find(kTimoshenkoInterdependentWPsi), std::string::npos) << err->text;
  EXPECT_NE(err->text.find(kHermiteCubicWdWdx), std::string::npos) << err->text;
  EXPECT_EQ(d.Join(), 1);
}

}  // namespace
}  // namespace gleb
