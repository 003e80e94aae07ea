#include "common/node_loop.hpp"

#include <algorithm>
#include <gleb/node_status_t.hpp>

#include "common/stop_signal.hpp"

namespace gleb {

using Clock = std::chrono::steady_clock;

NodeLoop::NodeLoop(Bus* bus, const Scene& scene, Options options)
    : bus_(bus),
      s_(scene),
      opt_(std::move(options)),
      drops_(opt_.name),
      ch_header_(Channel(scene.run_id, kHeader)),
      ch_step_(Channel(scene.run_id, kStep)),
      last_coord_(Clock::now()) {
  // A resumed run (docs/checkpoint.md): the windows before the checkpoint are done.
  if (s_.resume_step > 0) done_step_ = granted_ = s_.resume_step - 1;
  if (!bus_) return;
  std::vector<std::string> ch = {ch_header_, ch_step_};
  for (const char* c : opt_.channels) ch.push_back(Ch(c));
  inbox_ = bus_->Subscribe(ch);
}

int NodeLoop::Run() {
  const auto hb = HeartbeatTimeout(s_);
  last_coord_ = Clock::now();
  try {
    OnStart();
    for (;;) {
      auto m = inbox_->Pop(std::chrono::milliseconds(100));
      if (const int sig = StopSignal()) {
        Log("interrupted by signal " + std::to_string(sig) + ": stopping");
        OnInterrupted();
        return 128 + sig;
      }
      OnIdle();
      if (m) {
        OnReceive(*m);
        if (const auto rc = Dispatch(*m)) return *rc;
      }
      // After every wait, with or without a message: other traffic arriving just inside each
      // wait (another run's nodes, a chatty peer) must not keep a node alive whose
      // coordinator has vanished.
      if (Clock::now() - last_coord_ > hb) {
        Log("no message from the coordinator for " + std::to_string(hb.count() / 1000.0) +
            " s: it has vanished; exiting");
        OnVanished();
        return 3;
      }
    }
  } catch (const std::exception& e) {
    Log(std::string("error: ") + e.what());
    for (int i = 0; i < 3; ++i) Status(node_status_t::ERROR, StatusStep(), e.what());
    return 1;
  }
}

std::optional<int> NodeLoop::Dispatch(const BusMessage& m) {
  if (m.channel == ch_header_) {
    if (AcceptHeader(m, s_, &drops_, opt_.check_scene_hash)) {
      last_coord_ = Clock::now();
      OnHeader();
    }
    return std::nullopt;
  }
  if (m.channel == ch_step_) {
    const auto c = Decode<step_cmd_t>(m);
    if (!c) return std::nullopt;
    last_coord_ = Clock::now();
    if (c->action == step_cmd_t::ACTION_STOP) return OnStop(*c);
    started_ = true;
    OnStep(*c);
    return std::nullopt;
  }
  OnMessage(m);
  return std::nullopt;
}

int NodeLoop::OnStop(const step_cmd_t& c) {
  Status(node_status_t::DONE, done_step_, "stopped by the coordinator");
  return c.ok ? 0 : kExitStoppedByRun;
}

bool NodeLoop::AdmitStep(const step_cmd_t& c) {
  if (c.step > done_step_ + 1) {
    drops_.Drop(ch_step_, "step " + std::to_string(c.step) + " from the future (at step " +
                              std::to_string(done_step_ + 1) + ")");
    return false;
  }
  if (c.attempt > 0 && bus_) {  // a resend: the cached replies, no recompute
    for (const auto& [step, reply] : replies_)
      if (step >= c.step - 1)
        for (const auto& [channel, bytes] : reply)
          bus_->Publish(channel, bytes.data(), bytes.size());
  }
  const int64_t h = std::min(std::max(c.step, c.horizon), c.step + s_.horizon - 1);
  granted_ = std::max(granted_, h);
  return true;
}

void NodeLoop::StepDone(int64_t s) {
  done_step_ = s;
  replies_.emplace_back(s, CachedReply{});
  while (static_cast<int64_t>(replies_.size()) > s_.horizon + 1) replies_.pop_front();
}

void NodeLoop::Status(int8_t state, int64_t step, const std::string& text) {
  if (bus_) PublishStatus(bus_, s_, opt_.name, state, step, text, dropped());
}

void NodeLoop::Log(const std::string& text) const { gleb::Log(opt_.name, text); }

}  // namespace gleb
