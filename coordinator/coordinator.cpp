#include "coordinator/coordinator.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <gleb/beam_state_t.hpp>
#include <gleb/contact_load_t.hpp>
#include <gleb/node_status_t.hpp>
#include <gleb/run_header_t.hpp>
#include <gleb/step_cmd_t.hpp>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>

#include "common/node_util.hpp"
#include "common/stop_signal.hpp"

namespace gleb {

namespace {

using Clock = std::chrono::steady_clock;
const char* kNode = "coordinator";

/// The lockstep clock (see coordinator.hpp). Results are recognised by decoding the whole
/// message (LCM has no partial decode; ~1 us for the beam state here).
class Coordinator {
 public:
  Coordinator(Bus* bus, const Scene& s, const CoordinatorOptions& o)
      : bus_(bus), s_(s), opt_(o), drops_(kNode) {
    inbox_ = bus->Subscribe({Ch(kStatus), Ch(kContactLoad), Ch(kBeamState)});
    if (s.needs_fem()) nodes_.insert("fem_node");  // none in a DEM-only scene
    if (s.needs_dem()) nodes_.insert("dem_node");
    if (s.needs_logger()) nodes_.insert("logger_node");
  }

  int Run() {
    const int rc = RunSteps();
    if (opt_.stats) {
      opt_.stats->dropped = drops_.count();
      opt_.stats->resends = resends_;
    }
    return rc;
  }

 private:
  int RunSteps() {
    try {
      Init();
      const auto t0 = Clock::now();
      auto last_progress = t0;
      Steps([&](int64_t done) {
        const auto now = Clock::now();
        if (opt_.progress &&
            (now - last_progress > std::chrono::seconds(1) || done + 1 == s_.num_steps)) {
          last_progress = now;
          const double el = std::chrono::duration<double>(now - t0).count();
          const double rate =
              static_cast<double>(done + 1 - std::max<int64_t>(0, s_.resume_step)) / el;
          std::fprintf(stderr,
                       "[coordinator] t = %.4f / %.4f s  step %lld / %lld  %.0f steps/s  ETA %.0f "
                       "s\n",
                       s_.time(done + 1), s_.duration, static_cast<long long>(done + 1),
                       static_cast<long long>(s_.num_steps), rate,
                       (s_.num_steps - done - 1) / rate);
        }
      });
      const double el = std::chrono::duration<double>(Clock::now() - t0).count();
      // A node that fails in closing (the logger's last write on a full disk) fails the run.
      if (const std::string err = Stop(true, "run complete"); !err.empty()) {
        std::fprintf(stderr, "[coordinator] error: %s\n", err.c_str());
        return 1;
      }
      std::fprintf(
          stderr,
          "[coordinator] done: %lld steps in %.3f s wall, %.1f us per coupling step, "
          "%lld re-sent STEPs, %lld dropped messages\n",
          static_cast<long long>(s_.num_steps - std::max<int64_t>(0, s_.resume_step)), el,
          1e6 * el / static_cast<double>(s_.num_steps - std::max<int64_t>(0, s_.resume_step)),
          static_cast<long long>(resends_),
          static_cast<long long>(drops_.count() + bus_->rejected()));
      return 0;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "[coordinator] %s: %s\n", interrupted_ ? "stopping" : "error", e.what());
      Stop(false, e.what());
      return interrupted_ ? 128 + interrupted_ : 1;
    }
  }

  std::string Ch(const char* n) const { return Channel(s_.run_id, n); }

  /// "dem_node", or "dem_node on host-b" when it runs on another host than the coordinator.
  std::string Who(const std::string& node) const {
    const auto h = hosts_.find(node);
    return h == hosts_.end() || h->second == HostName() ? node : node + " on " + h->second;
  }

  void PublishHeader() {
    run_header_t h;
    h.step = -1;
    h.run_id = s_.run_id;
    h.scene_path = s_.path;
    h.scene_hash = s_.hash;
    h.scene_text = s_.text;
    h.version = ProtocolId();
    h.window = s_.window;
    h.num_steps = s_.num_steps;
    h.substeps = s_.substeps;
    bus_->Publish(Ch(kHeader), h);
  }

  void Init() {
    std::set<std::string> ready;
    const auto deadline = Clock::now() + std::chrono::duration<double>(opt_.init_timeout_s);
    auto next = Clock::now();
    while (ready.size() < nodes_.size()) {
      if (Clock::now() > deadline) {
        std::string missing;
        for (const auto& n : nodes_)
          if (!ready.count(n)) missing += (missing.empty() ? "" : ", ") + n;
        throw std::runtime_error("not ready after " + std::to_string(opt_.init_timeout_s) +
                                 " s: " + missing + " (started? same scene and run id?)");
      }
      if (Clock::now() >= next) {
        PublishHeader();
        next = Clock::now() + std::chrono::milliseconds(100);
      }
      auto m = inbox_->Pop(std::chrono::milliseconds(20));
      if (const int sig = StopSignal()) {
        interrupted_ = sig;
        throw std::runtime_error("interrupted by signal " + std::to_string(sig) +
                                 " before the first step");
      }
      if (!m || m->channel != Ch(kStatus)) continue;
      const auto st = ReadStatus(*m);
      if (st && st->state == node_status_t::READY) {
        if (!st->host.empty()) hosts_[st->node] = st->host;
        if (st->protocol != ProtocolId())
          throw std::runtime_error(Who(st->node) + ": its build speaks protocol " +
                                   (st->protocol.empty() ? "(none)" : st->protocol) +
                                   ", the coordinator's " + ProtocolId() +
                                   ": run builds of one source on every host");
        if (st->scene_hash != s_.hash)
          throw std::runtime_error(Who(st->node) + " loaded another scene (" + st->scene_hash +
                                   ", the coordinator's " + s_.hash + ")");
        ready.insert(st->node);
      }
    }
    Log(kNode, "all nodes ready: " + std::to_string(nodes_.size()) + " (" + s_.scheme.name +
                   " coupling, window " + std::to_string(s_.window) + " s, " +
                   std::to_string(s_.num_steps) + " steps)");
  }

  /// A STATUS of this run (nullopt: dropped and counted); throws on ERROR, naming the node.
  std::optional<node_status_t> ReadStatus(const BusMessage& m) {
    auto st = DecodeFor<node_status_t>(m, s_.run_id, &drops_);
    if (st && st->state == node_status_t::ERROR)
      throw std::runtime_error(Who(st->node) + " failed at step " + std::to_string(st->step) +
                               ": " + st->text);
    return st;
  }

  /// STEP k (the oldest step not fully reported) with the grant up to `horizon`.
  void SendStep(int64_t k, int64_t horizon, int attempt) {
    step_cmd_t c;
    c.step = k;
    c.horizon = horizon;
    c.run_id = s_.run_id;
    c.action = step_cmd_t::ACTION_STEP;
    c.attempt = attempt;
    c.record = IsRecordStep(s_, k + 1) ? 1 : 0;
    c.ok = 1;
    bus_->Publish(Ch(kStep), c);
  }

  /// What step k's nodes have reported.
  struct Report {
    bool dem = false, fem = false, log = false;
  };

  bool Complete(int64_t k, const Report& r) const {
    const bool need_log = s_.needs_logger() && s_.confirm && IsRecordStep(s_, k + 1);
    return (r.dem || !s_.needs_dem()) && (r.fem || !s_.needs_fem()) && (r.log || !need_log);
  }

  /// Runs steps 0 .. num_steps-1 (docs/protocol.md, "Order"): step k is fully reported with
  /// CONTACT_LOAD k (dem), BEAM_STATE k+1 (fem) and, for recorded states with output.confirm,
  /// CONFIRM k+1 (logger). With `done` the last step fully reported (and every one before),
  /// the grant reaches done + coupling.horizon (never beyond the run); it goes out as STEP
  /// done+1 whenever done advances (so a node that computes only the step a STEP names, as
  /// tools/fem_replay's stand-in, still runs at the pace of horizon 1). No report for timeout_ms:
  /// the STEP is re-sent (attempt+1); after max_tries tries of the same step the run stops naming
  /// the node(s). `progress(done)` after each advance.
  template <class Progress>
  void Steps(Progress progress) {
    const int64_t H = s_.horizon, last = s_.num_steps - 1;
    const auto timeout = std::chrono::milliseconds(s_.timeout_ms);
    // A resumed run starts at its checkpoint (docs/checkpoint.md): the steps before are done.
    const int64_t first = s_.resume_step > 0 ? s_.resume_step : 0;
    int64_t done = first - 1, granted = std::min(first + H - 1, last);
    std::map<int64_t, Report> reports;  // steps done+1 .. granted
    int attempt = 0;
    SendStep(first, granted, 0);
    auto deadline = Clock::now() + timeout;
    while (done < last) {
      const auto now = Clock::now();
      std::optional<BusMessage> m;
      // Waits of at most 100 ms: a stop signal is seen within that (common/stop_signal.hpp).
      if (now < deadline)
        m = inbox_->Pop(
            std::min(std::chrono::duration_cast<std::chrono::milliseconds>(deadline - now) +
                         std::chrono::milliseconds(1),
                     std::chrono::milliseconds(100)));
      if (const int sig = StopSignal()) {
        interrupted_ = sig;
        throw std::runtime_error("interrupted by signal " + std::to_string(sig) +
                                 " at t = " + std::to_string(s_.time(done + 1)) + " s");
      }
      if (!m) {
        if (Clock::now() < deadline) continue;
        if (++attempt >= s_.max_tries) throw Silent(done + 1, reports[done + 1]);
        ++resends_;
        SendStep(done + 1, granted, attempt);
        deadline = Clock::now() + timeout;
        continue;
      }
      if (!Take(*m, done, granted, &reports)) continue;
      const int64_t before = done;
      while (done < last && Complete(done + 1, reports[done + 1])) reports.erase(++done);
      if (done == before) continue;
      attempt = 0;
      deadline = Clock::now() + timeout;
      progress(done);
      if (done < last) {
        granted = std::min(done + H, last);
        SendStep(done + 1, granted, 0);
      }
    }
  }

  /// Books message m if it reports a step in done+1 .. granted; true if it did.
  bool Take(const BusMessage& m, int64_t done, int64_t granted, std::map<int64_t, Report>* r) {
    const auto in = [&](int64_t k) { return k > done && k <= granted; };
    if (m.channel == Ch(kContactLoad)) {
      const auto l = DecodeFor<contact_load_t>(m, s_.run_id, &drops_);
      if (!l || !in(l->step)) return false;
      (*r)[l->step].dem = true;
    } else if (m.channel == Ch(kBeamState)) {
      const auto b = DecodeFor<beam_state_t>(m, s_.run_id, &drops_);
      if (!b || !in(b->step - 1)) return false;
      (*r)[b->step - 1].fem = true;
    } else if (m.channel == Ch(kStatus)) {
      const auto st = ReadStatus(m);
      if (!st) return false;
      if (st->state == node_status_t::DONE)
        throw std::runtime_error(Who(st->node) + " ended early at step " +
                                 std::to_string(st->step) + ": " + st->text);
      if (st->state != node_status_t::CONFIRM || !in(st->step - 1)) return false;
      (*r)[st->step - 1].log = true;
    } else {
      return false;
    }
    return true;
  }

  /// The error of step k unreported after max_tries tries.
  std::runtime_error Silent(int64_t k, const Report& r) const {
    const bool need_log = s_.needs_logger() && s_.confirm && IsRecordStep(s_, k + 1);
    std::string who;
    // Under a serial scheme (load_lag 0) the FEM's step k waits for the DEM's load k: a
    // silent DEM explains a silent FEM, and only the DEM is named (a stopped or hung dem_node
    // was blamed on both).
    const bool fem_waits = s_.needs_dem() && !r.dem && s_.scheme.load_lag == 0;
    if (s_.needs_fem() && !r.fem && !fem_waits) who += Who("fem_node");
    if (s_.needs_dem() && !r.dem) who += std::string(who.empty() ? "" : ", ") + Who("dem_node");
    // The logger confirms from the others' data: blame it only when they did report.
    if (need_log && !r.log && who.empty()) who = Who("logger_node");
    return std::runtime_error(who + " did not report step " + std::to_string(k) +
                              " (t = " + std::to_string(s_.time(k)) + " s) after " +
                              std::to_string(s_.max_tries) + " tries of " +
                              std::to_string(s_.timeout_ms) + " ms");
  }

  /// Sends STOP until every node has answered DONE or ERROR (bounded); returns the first
  /// ERROR ("node failed at step k: text"), or "".
  std::string Stop(bool ok, const std::string& reason) {
    std::string error;
    step_cmd_t c;
    c.step = -1;
    c.run_id = s_.run_id;
    c.action = step_cmd_t::ACTION_STOP;
    c.attempt = 0;
    c.record = 0;
    c.ok = ok ? 1 : 0;
    c.reason = reason;
    std::set<std::string> done;
    // Interrupted, the nodes got the signal too (Ctrl-C reaches the process group; the
    // launcher signals each): wait for their DONE briefly, the run must end within 1 s.
    const auto deadline =
        Clock::now() + (interrupted_ ? std::chrono::milliseconds(300)
                                     : std::chrono::milliseconds(s_.timeout_ms) * s_.max_tries);
    while (done.size() < nodes_.size() && Clock::now() < deadline) {
      bus_->Publish(Ch(kStep), c);
      const auto until = Clock::now() + std::chrono::milliseconds(std::min(s_.timeout_ms, 200));
      while (Clock::now() < until && done.size() < nodes_.size()) {
        auto m = inbox_->Pop(std::chrono::milliseconds(20));
        if (!m || m->channel != Ch(kStatus)) continue;
        // Not counted: the steps are over.
        const auto st = DecodeFor<node_status_t>(*m, s_.run_id, nullptr);
        if (st && (st->state == node_status_t::DONE || st->state == node_status_t::ERROR)) {
          if (st->state == node_status_t::ERROR && error.empty() && !done.count(st->node))
            error = Who(st->node) + " failed at step " + std::to_string(st->step) + ": " + st->text;
          done.insert(st->node);
          if (st->state == node_status_t::DONE && !st->text.empty() && ok)
            Log(kNode, st->node + ": " + st->text);
        }
      }
      ++c.attempt;
    }
    for (const auto& n : nodes_)
      if (!done.count(n)) Log(kNode, "no DONE from " + n + " after STOP");
    return error;
  }

  int interrupted_ = 0;  ///< the stop signal that ended the steps (0: none)
  Bus* bus_;
  const Scene& s_;
  CoordinatorOptions opt_;
  DropCounter drops_;
  std::shared_ptr<Inbox> inbox_;
  std::set<std::string> nodes_;
  std::map<std::string, std::string> hosts_;  ///< node -> the host its READY named
  int64_t resends_ = 0;
};

}  // namespace

int RunCoordinator(Bus* bus, const Scene& scene, const CoordinatorOptions& opt) {
  Coordinator c(bus, scene, opt);
  return c.Run();
}

}  // namespace gleb
