#pragma once
/// The skeleton every node that follows the coordinator shares (docs/protocol.md): the
/// receive loop with the heartbeat, HEADER checks, STEP / STOP dispatch, run-id filtering with
/// drop counting, the error path (STATUS ERROR, exit 1), and the lockstep bookkeeping of a
/// node that answers steps with results (the grant of steps it may compute, cached replies
/// for resends, a STEP from the future is dropped). A node derives from NodeLoop and writes only
/// what is its own: OnHeader, OnStep, OnMessage (and OnStop if it has something to close).
#include <chrono>
#include <cstdint>
#include <deque>
#include <gleb/step_cmd_t.hpp>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common/bus.hpp"
#include "common/node_util.hpp"
#include "common/scene.hpp"

namespace gleb {

/// A node's exit code after the coordinator's STOP with ok = 0: the run failed elsewhere (or
/// was interrupted), not in this node; the launcher names only the node at fault.
inline constexpr int kExitStoppedByRun = 4;

class NodeLoop {
 public:
  struct Options {
    const char* name = "";              ///< "dem_node", ...: logs and STATUS.node
    std::vector<const char*> channels;  ///< subscribed besides HEADER and STEP (kBeamState ...)
    /// A HEADER of another scene hash is an error (the protocol's rule). The logger turns it
    /// off: it may record a run under a scene that differs only in its output settings.
    bool check_scene_hash = true;
  };

  /// Subscribes at once (bus may be null: offline, Dispatch only, nothing published).
  NodeLoop(Bus* bus, const Scene& scene, Options options);
  virtual ~NodeLoop() = default;
  NodeLoop(const NodeLoop&) = delete;
  NodeLoop& operator=(const NodeLoop&) = delete;

  /// Runs until STOP (exit code OnStop's: 0 for STOP ok = 1), an error (STATUS ERROR three
  /// times, exit 1) or the heartbeat timeout (HeartbeatTimeout: no HEADER or STEP of this run
  /// for that long; exit 3). Only this run's coordinator keeps the node alive.
  int Run();

  /// One message through the handling of Run, without its error path (exceptions propagate):
  /// nullopt to go on, or the exit code after STOP. True heartbeats reset the clock of Run.
  std::optional<int> Dispatch(const BusMessage& m);

 protected:
  // ---- what a node writes ----
  /// A HEADER of this run (decoded, run id and scene hash checked).
  virtual void OnHeader() {}
  /// A STEP of this run (action STEP; STOP goes to OnStop). Nodes that answer with results
  /// start with `if (!AdmitStep(c)) return;`.
  virtual void OnStep(const step_cmd_t& c) = 0;
  /// A message on one of Options::channels (not decoded: use Decode<T>).
  virtual void OnMessage(const BusMessage& /*m*/) {}
  /// STOP of this run: the exit code. Default: STATUS DONE "stopped by the coordinator",
  /// 0 if c.ok else kExitStoppedByRun.
  virtual int OnStop(const step_cmd_t& c);
  /// Before the first wait, inside the error path of Run (open files here).
  virtual void OnStart() {}
  /// Every message as it arrives, before it is handled (the logger's LCM log).
  virtual void OnReceive(const BusMessage& /*m*/) {}
  /// After every wait of Run, with or without a message (periodic flushes).
  virtual void OnIdle() {}
  /// The heartbeat has expired (logged already); Run then returns 3.
  virtual void OnVanished() {}
  /// SIGINT or SIGTERM arrived (common/stop_signal.hpp; logged already); Run then returns
  /// 128 + the signal. Default: OnVanished (the logger closes its file, marked incomplete).
  virtual void OnInterrupted() { OnVanished(); }
  /// The step an ERROR status reports: by default the last step done.
  virtual int64_t StatusStep() const { return done_step_; }

  // ---- the lockstep of a node that answers steps with results ----
  /// Takes the grant of STEP c (docs/protocol.md, "Order"): afterwards the node may compute
  /// every step up to granted() as its inputs arrive (MayCompute). A resend (c.attempt > 0)
  /// first re-sends the cached replies of steps c.step - 1 .. done_step() without recomputing
  /// (the coordinator's missing results and the input the other side may have missed). A STEP
  /// beyond done_step() + 1 is dropped and counted; then false.
  bool AdmitStep(const step_cmd_t& c);
  /// True if step s is the next one to compute and within the grant.
  bool MayCompute(int64_t s) const { return s == done_step_ + 1 && s <= granted_; }
  /// The last step the coordinator has granted: max(step, horizon) of its STEPs, at most
  /// coupling.horizon - 1 beyond the step a STEP names (-1 before the first STEP).
  int64_t granted() const { return granted_; }
  /// Step s is done: its reply follows with Reply(). The replies of the last
  /// coupling.horizon + 1 steps are kept for resends (all a grant can leave unconfirmed).
  void StepDone(int64_t s);
  /// Publishes msg on channel `name` as part of the reply of the step just done, and keeps
  /// its bytes for a repeated STEP.
  template <class T>
  void Reply(const char* name, const T& msg) {
    std::vector<uint8_t> bytes(static_cast<size_t>(msg.getEncodedSize()));
    msg.encode(bytes.data(), 0, static_cast<int>(bytes.size()));
    CheckOutgoing<T>(Ch(name), bytes.data(), bytes.size());
    if (bus_) bus_->Publish(Ch(name), bytes.data(), bytes.size());
    if (!replies_.empty()) replies_.back().second.emplace_back(Ch(name), std::move(bytes));
  }
  int64_t done_step() const { return done_step_; }
  /// The first step this launch computes: 0, or the checkpoint a resumed run starts at.
  int64_t first_step() const { return s_.resume_step > 0 ? s_.resume_step : 0; }
  /// True once a STEP of this run has arrived (the run has started).
  bool started() const { return started_; }

  // ---- helpers ----
  /// Decodes a message of this run (DecodeFor: dropped and counted if malformed or foreign).
  template <class T>
  std::optional<T> Decode(const BusMessage& m) {
    return DecodeFor<T>(m, s_.run_id, &drops_);
  }
  void Drop(const BusMessage& m, const std::string& reason) { drops_.Drop(m.channel, reason); }
  /// Publishes msg on this run's channel `name` (not part of a step's reply).
  template <class T>
  void Publish(const char* name, const T& msg) {
    if (bus_) bus_->Publish(Ch(name), msg);
  }
  /// A node_status_t of this node, with its drop count.
  void Status(int8_t state, int64_t step, const std::string& text);
  std::string Ch(const char* name) const { return Channel(s_.run_id, name); }
  void Log(const std::string& text) const;
  const char* name() const { return opt_.name; }
  const DropCounter& drops() const { return drops_; }
  /// Every message this node dropped: by its own checks, and by the bus for a missing or
  /// wrong tag (Bus::rejected).
  int64_t dropped() const { return drops_.count() + (bus_ ? bus_->rejected() : 0); }

  Bus* bus_;
  const Scene& s_;

 private:
  Options opt_;
  DropCounter drops_;
  std::shared_ptr<Inbox> inbox_;
  std::string ch_header_, ch_step_;
  std::chrono::steady_clock::time_point last_coord_;
  bool started_ = false;
  int64_t done_step_ = -1;
  int64_t granted_ = -1;
  using CachedReply = std::vector<std::pair<std::string, std::vector<uint8_t>>>;
  std::deque<std::pair<int64_t, CachedReply>> replies_;  ///< by step, oldest first
};

}  // namespace gleb
