#include "logger_node/logger.hpp"

#include <time.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <gleb/beam_state_t.hpp>
#include <gleb/contact_snapshot_t.hpp>
#include <gleb/dem_state_t.hpp>
#include <gleb/node_status_t.hpp>
#include <gleb/run_header_t.hpp>
#include <gleb/step_cmd_t.hpp>
#include <lcm/lcm-cpp.hpp>
#include <map>
#include <memory>
#include <optional>
#include <set>

#include "analysis/spectrum.hpp"
#include "common/checkpoint.hpp"
#include "common/h5.hpp"
#include "common/node_loop.hpp"
#include "common/node_util.hpp"

namespace gleb::logger {

namespace {

const char* kNode = "logger_node";
using Clock = std::chrono::steady_clock;

/// CPU time of the calling thread (s): the logger's own cost, whatever else loads the machine.
double ThreadCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

/// Wall and thread CPU time spent in HDF5 calls, summed over the calls timed.
struct WriteTimer {
  Clock::duration wall{};
  double cpu = 0;
  /// Times f().
  template <class F>
  void operator()(F&& f) {
    const Clock::time_point t0 = Clock::now();
    const double c0 = ThreadCpuSeconds();
    f();
    cpu += ThreadCpuSeconds() - c0;
    wall += Clock::now() - t0;
  }
};

/// With an LCM log the contact loads are recorded too, so that a log can stand in for the
/// DEM node later (tools/fem_replay.cpp).
std::vector<const char*> Channels(const Scene& s) {
  std::vector<const char*> ch = {kBeamState, kDemState, kContacts};
  if (!s.lcm_log.empty()) ch.push_back(kContactLoad);
  return ch;
}

/// logger_node on the node skeleton (common/node_loop.hpp; channels in logger.hpp).
class LoggerNode : public NodeLoop {
 public:
  /// bus may be null (offline replay): then nothing is published. The logger accepts a HEADER
  /// of another scene hash: it may record a run under a scene that differs in its output.
  LoggerNode(Bus* bus, const Scene& s) : NodeLoop(bus, s, {kNode, Channels(s), false}) {}

  /// Offline replay: every event of an LCM log, in file order, through the same handling as
  /// live messages. Returns 0 if the log ends with the run's STOP (ok).
  int Replay(const std::string& log_path) {
    lcm::LogFile log(log_path, "r");
    if (!log.good()) throw std::runtime_error("cannot read LCM log " + log_path);
    Open();
    const std::string prefix = Channel(s_.run_id, "");
    for (const lcm::LogEvent* e = log.readNextEvent(); e; e = log.readNextEvent()) {
      if (e->channel.rfind(prefix, 0) != 0) continue;  // other runs and other traffic
      const auto* p = static_cast<const uint8_t*>(e->data);
      if (const auto rc =
              Dispatch(BusMessage{e->channel, std::vector<uint8_t>(p, p + e->datalen)})) {
        Log(summary_);  // (live, the coordinator prints it)
        return *rc;
      }
    }
    Log("the log ends without the run's STOP: the file is marked incomplete");
    Finish(false);
    return 1;
  }

 private:
  void OnStart() override {
    Open();
    if (!s_.lcm_log.empty()) {
      log_ = std::make_unique<lcm::LogFile>(s_.lcm_log, "w");
      if (!log_->good()) throw std::runtime_error("cannot write LCM log " + s_.lcm_log);
    }
  }

  void OnIdle() override {
    if (Clock::now() - last_flush_ > std::chrono::milliseconds(500)) Flush();
  }

  void OnVanished() override {
    Log("closing the file (marked incomplete)");
    Finish(false);
  }

  void OnReceive(const BusMessage& m) override {
    if (!log_) return;  // the complete record of what this logger saw, in event order
    lcm::LogEvent e;
    e.eventnum = events_++;
    e.timestamp =
        std::chrono::duration_cast<std::chrono::microseconds>(Clock::now().time_since_epoch())
            .count();
    e.channel = m.channel;
    e.datalen = static_cast<int32_t>(m.data.size());
    e.data = const_cast<uint8_t*>(m.data.data());
    if (log_->writeEvent(&e) != 0) throw std::runtime_error("cannot write the LCM log");
  }

  int64_t StatusStep() const override { return last_k_; }

  void OnHeader() override {
    if (wrote_.count(0)) Status(node_status_t::READY, -1, "");
  }

  // A heartbeat: the logger follows the states, up to the steps the coordinator has issued.
  void OnStep(const step_cmd_t& c) override { issued_ = std::max({issued_, c.step, c.horizon}); }

  /// True if state k may be recorded: within the run and within what the coordinator has
  /// issued (the state at t_{s+1} of a granted step s); else dropped and counted, so a forged
  /// or stale message can neither add a row nor hold memory.
  bool Admissible(const BusMessage& m, int64_t k) {
    if (k < 0 || k > s_.num_steps) {
      Drop(m, "step " + std::to_string(k) + " outside the run (0.." + std::to_string(s_.num_steps) +
                  ")");
      return false;
    }
    if (k > issued_ + 1 && k > 0) {
      Drop(m, "step " + std::to_string(k) + " beyond the steps the coordinator has issued (" +
                  std::to_string(issued_) + ")");
      return false;
    }
    return true;
  }

  int OnStop(const step_cmd_t& c) override {
    Finish(c.ok != 0);
    Status(node_status_t::DONE, last_k_, summary_);
    return c.ok ? 0 : kExitStoppedByRun;
  }

  void OnMessage(const BusMessage& m) override {
    if (m.channel == Ch(kBeamState)) {
      auto decoded = Decode<beam_state_t>(m);
      if (!decoded) return;
      auto b = std::make_shared<beam_state_t>(std::move(*decoded));
      if (b->num_nodes != s_.beam.elements + 1 || static_cast<int>(b->w.size()) != b->num_nodes)
        return Drop(m, "inconsistent array sizes");
      if (!Admissible(m, b->step) || !IsRecordStep(s_, b->step)) return;
      if (wrote_.count(b->step)) {  // a re-send: confirm again (the CONFIRM may be lost)
        Status(node_status_t::CONFIRM, b->step, "");
        return;
      }
      beam_[b->step] = b;
      TryWrite(b->step);
    } else if (m.channel == Ch(kDemState)) {
      auto decoded = Decode<dem_state_t>(m);
      if (!decoded) return;
      auto d = std::make_shared<dem_state_t>(std::move(*decoded));
      if (d->num_disks != static_cast<int>(s_.dem.disks.size()) ||
          static_cast<int>(d->x.size()) != d->num_disks)
        return Drop(m, "inconsistent array sizes");
      if (!Admissible(m, d->step) || !IsRecordStep(s_, d->step)) return;
      if (wrote_.count(d->step)) {
        Status(node_status_t::CONFIRM, d->step, "");
        return;
      }
      dem_[d->step] = d;
      TryWrite(d->step);
    } else if (m.channel == Ch(kContacts)) {
      auto decoded = Decode<contact_snapshot_t>(m);
      if (!decoded) return;
      auto c = std::make_shared<contact_snapshot_t>(std::move(*decoded));
      if (static_cast<int>(c->fn.size()) != c->num_contacts) return Drop(m, "bad sizes");
      if (!Admissible(m, c->step)) return;
      if (wrote_.count(c->step) || !s_.IsSnapshotStep(c->step)) return;
      snaps_[c->step] = c;
      TryWrite(c->step);
    }
  }

  void Open() {
    std::filesystem::path p(s_.output_file);
    if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path());
    // A resumed run (docs/checkpoint.md) starts a new partial file from the rows the old one
    // held at the checkpoint; the old one is kept under another name until they are copied.
    const std::string src = partial_ + ".resume-src";
    if (s_.checkpoint_every > 0 && s_.resume_step <= 0) {
      // A run from t = 0: checkpoints of an earlier run of this output are stale (the nodes
      // write theirs only after every node, this one included, is ready).
      std::error_code ec;
      std::filesystem::remove_all(ckpt::Dir(s_), ec);
    }
    if (s_.resume_step > 0) {
      std::error_code ec;
      if (std::filesystem::exists(partial_))
        std::filesystem::rename(partial_, src, ec);
      else if (!std::filesystem::exists(src))
        throw std::runtime_error("cannot resume: the interrupted run's output " + partial_ +
                                 " is gone (it holds the rows before the checkpoint)");
      if (ec)
        throw std::runtime_error("cannot rename " + partial_ + " to " + src + ": " + ec.message());
    }
    // Written under a temporary name, renamed at a normal end (Finish): a failed or killed
    // run leaves its partial file beside any previous result, never over it.
    file_.emplace(h5::File::Create(partial_));
    const hid_t f = file_->id();
    h5::WriteAttr(f, "/", "run_id", s_.run_id);
    h5::WriteAttr(f, "/", "scene_text", s_.text);
    h5::WriteAttr(f, "/", "scene_path", s_.path);
    h5::WriteAttr(f, "/", "scene_hash", s_.hash);
    h5::WriteAttr(f, "/", "version", std::string(kVersion));
    h5::WriteAttr(f, "/", "coupling_scheme", std::string(s_.scheme.name));
    h5::WriteAttr(f, "/", "window", s_.window);
    h5::WriteAttr(f, "/", "output_interval", s_.output_interval);
    h5::WriteAttr(f, "/", "disk_interval", s_.needs_dem() ? s_.disk_interval : 0.0);
    h5::WriteAttr(f, "/", "deflate", static_cast<double>(s_.deflate));
    h5::WriteAttr(f, "/", "complete", 0.0);
    h5::SeriesOptions o;
    o.deflate = s_.deflate;
    auto add = [&](const std::string& p, int width, const std::string& units) {
      series_.emplace(p, h5::Series(f, p, width, units, o));
    };
    if (s_.needs_fem()) {
      h5::MakeGroups(f, "/beam");
      h5::WriteAttr(f, "/beam", "interval", s_.output_interval);
      std::vector<double> x;
      for (int i = 0; i <= s_.beam.elements; ++i)
        x.push_back(s_.beam.length * i / s_.beam.elements);
      h5::WriteVector(f, "/beam/x", x);
      h5::WriteAttr(f, "/beam/x", "units", std::string("m"));
      const int nn = s_.beam.elements + 1;
      add("/beam/time", 0, "s");
      add("/beam/step", 0, "coupling step index");
      add("/beam/w", nn, "m");
      add("/beam/theta", nn, "rad");
      add("/beam/w_dot", nn, "m/s");
      add("/beam/theta_dot", nn, "rad/s");
      for (const char* n : {"/beam/kinetic_energy", "/beam/potential_energy", "/beam/load_work"})
        add(n, 0, "J");
    } else {  // a DEM-only scene (docs/hdf5_layout.md)
      h5::WriteAttr(f, "/", "beam",
                    std::string("none: a DEM-only scene (no [beam]); no /beam datasets, the "
                                "disks rest on the rigid floor (/dem/reactions floor_y)"));
    }
    if (s_.needs_dem()) {
      h5::MakeGroups(f, "/dem");
      h5::WriteAttr(f, "/dem", "interval", s_.disk_interval);
      h5::WriteAttr(f, "/dem", "rows",
                    std::string("every /dem time series has the rows of /dem/time and /dem/step: "
                                "t = 0, every disk_interval, the snapshots and the end (a subset "
                                "of the /beam rows)"));
      const int nd = static_cast<int>(s_.dem.disks.size());
      std::vector<double> r;
      for (const auto& d : s_.dem.disks) r.push_back(d.radius);
      h5::WriteVector(f, "/dem/radius", r);
      std::vector<double> mass;
      for (const auto& d : s_.dem.disks)
        mass.push_back(d.density * M_PI * d.radius * d.radius * d.thickness);
      h5::WriteVector(f, "/dem/mass", mass);
      h5::WriteAttr(f, "/dem/mass", "units", std::string("kg"));
      h5::WriteAttr(f, "/dem/radius", "units", std::string("m"));
      for (const char* n : {"x", "y", "phi", "vx", "vy", "omega"}) {
        const char* u = n[0] == 'p' ? "rad" : n[0] == 'o' ? "rad/s" : n[0] == 'v' ? "m/s" : "m";
        add(std::string("/dem/") + n, nd, u);
      }
      add("/dem/time", 0, "s");
      add("/dem/step", 0, "coupling step index");
      add("/dem/num_beam_contacts", 0, "");
      add("/dem/max_overlap", 0, "m");
      add("/dem/reactions", 7, "N");
      add("/dem/impulses", 7, "N s");
      h5::WriteAttr(f, "/dem/impulses", "columns",
                    std::string("time integrals since t = 0 of the /dem/reactions columns"));
      h5::WriteAttr(f, "/dem/reactions", "columns",
                    std::string("left_x left_y right_x right_y floor_x floor_y beam_y: forces "
                                "on the walls, floor and beam"));
      h5::MakeGroups(f, "/events");
      add("/events/time", 0, "s");
      add("/events/kind", 0, "1 lift-off, 2 touch-down");
      add("/events/disk", 0, "disk index");
    }
    if (s_.resume_step > 0) Restore(src);
    Flush();
  }

  /// The checkpoint after state k was written: every series' row count and what the logger
  /// keeps in memory (the states written, the spectrum's samples); the file is flushed, so
  /// its rows up to k are on disk.
  void Checkpoint(int64_t k) {
    Flush();
    ckpt::Writer w(s_, k, kNode);
    for (const auto& [name, series] : series_) {
      w.Str("series", name);
      w.Scalar("rows", series.rows());
    }
    w.Scalar("snapshots", snapshots_);
    w.Scalar("disk_rows", disk_rows_);
    const std::vector<int64_t> wrote(wrote_.begin(), wrote_.end());
    w.Vec("wrote", wrote);
    w.Scalar("last_k", last_k_);
    w.Vec("mean_w", mean_w_);
    w.Scalar("has_first_liftoff", static_cast<int>(first_liftoff_.has_value()));
    w.Scalar("first_liftoff", first_liftoff_.value_or(0.0));
    w.Commit();
    ckpt::Prune(s_, k, kNode);
  }

  /// Copies the rows and snapshots of the checkpoint from the interrupted run's file `src`
  /// into the new one and takes the logger's memory from the checkpoint; then removes src.
  void Restore(const std::string& src) {
    ckpt::Reader r(s_, s_.resume_step, kNode);
    std::optional<h5::File> old;
    try {
      old.emplace(h5::File::Open(src));
    } catch (const std::exception& e) {
      throw std::runtime_error(std::string("cannot resume from ") + src + " (" + e.what() +
                               "): the interrupted run's file is damaged");
    }
    const hid_t f = file_->id(), o = old->id();
    for (auto& [name, series] : series_) {
      const std::string got = r.Str("series");
      if (got != name)
        throw std::runtime_error("checkpoint " + r.path() + ": holds series " + got +
                                 " where this run has " + name);
      const int64_t rows = r.Scalar<int64_t>("rows");
      std::vector<int64_t> dims;
      const std::vector<double> v = h5::Read(o, name, &dims);
      if (dims.empty() || dims[0] < rows)
        throw std::runtime_error(src + ": " + name + " has " +
                                 std::to_string(dims.empty() ? 0 : dims[0]) +
                                 " rows, the checkpoint " + std::to_string(rows));
      series.Append(v.data(), rows);
    }
    snapshots_ = r.Scalar<int>("snapshots");
    if (snapshots_ > 0) {
      h5::MakeGroups(f, "/chains");
      for (int i = 0; i < snapshots_; ++i) {
        char name[64];
        std::snprintf(name, sizeof name, "/chains/snapshot_%04d", i);
        if (H5Ocopy(o, name, f, name, H5P_DEFAULT, H5P_DEFAULT) < 0)
          throw std::runtime_error(src + ": cannot copy " + name);
      }
    }
    disk_rows_ = r.Scalar<int64_t>("disk_rows");
    std::vector<int64_t> wrote;
    r.Vec("wrote", &wrote);
    wrote_ = std::set<int64_t>(wrote.begin(), wrote.end());
    last_k_ = r.Scalar<int64_t>("last_k");
    r.Vec("mean_w", &mean_w_);
    const int has_lift = r.Scalar<int>("has_first_liftoff");
    const double lift = r.Scalar<double>("first_liftoff");
    first_liftoff_ = has_lift ? std::optional<double>(lift) : std::nullopt;
    r.Done();
    old.reset();
    h5::WriteAttr(f, "/", "resumed_at_step", static_cast<double>(s_.resume_step));
    std::error_code ec;
    std::filesystem::remove(src, ec);
    Log("resumed from " + r.path() + ": " + std::to_string(wrote_.size()) +
        " states copied from the interrupted run's file");
  }

  void Append(const std::string& name, const std::vector<double>& row) {
    series_.at(name).Append(row.data());
  }
  void Append(const std::string& name, double v) { series_.at(name).Append(&v); }

  /// The first recorded step after k.
  int64_t NextRecord(int64_t k) const {
    int64_t j = k + 1;
    while (j < s_.num_steps && !IsRecordStep(s_, j)) ++j;
    return j;
  }

  /// Writes state k once it is complete, in step order: under a horizon > 1 a lost message
  /// can leave an earlier state incomplete while later ones arrive. With output.confirm the
  /// coordinator gets every state to the logger (resends), so the later ones wait here (at
  /// most coupling.horizon windows of them); without it, a state older than the last written
  /// is a gap (/gaps/step).
  void TryWrite(int64_t k) {
    if (!Write(k)) return;
    while (s_.confirm && last_k_ < s_.num_steps && Write(NextRecord(last_k_))) {
    }
  }

  bool Write(int64_t k) {
    if (k <= last_k_) {  // a gap already (confirm off): drop what came late
      beam_.erase(k);
      dem_.erase(k);
      snaps_.erase(k);
      return false;
    }
    if (s_.confirm && k != NextRecord(last_k_)) return false;
    auto bi = beam_.find(k);
    if (s_.needs_fem() && bi == beam_.end()) return false;
    auto di = dem_.find(k);
    if (s_.needs_dem() && di == dem_.end()) return false;
    auto si = snaps_.find(k);
    if (s_.IsSnapshotStep(k) && si == snaps_.end()) return false;
    if (si != snaps_.end()) {
      timer_([&] { WriteSnapshot(k, *si->second, *di->second); });
      snaps_.erase(snaps_.begin(), snaps_.upper_bound(k));
    }
    const beam_state_t* b = s_.needs_fem() ? bi->second.get() : nullptr;
    if (b && s_.spectrum && k % s_.record_every == 0 && s_.time(k) >= s_.spectrum_from - 1e-12) {
      double mean = 0;
      for (double v : b->w) mean += v;
      mean_w_.push_back(mean / static_cast<double>(b->w.size()));
    }
    timer_([&] { AppendState(k, b, s_.needs_dem() ? di->second.get() : nullptr); });
    beam_.erase(beam_.begin(), beam_.upper_bound(k));
    if (s_.needs_dem()) dem_.erase(dem_.begin(), dem_.upper_bound(k));
    wrote_.insert(k);
    last_k_ = std::max(last_k_, k);
    if (ckpt::IsCheckpointStep(s_, k) && k != s_.resume_step) Checkpoint(k);
    Status(k == 0 ? node_status_t::READY : node_status_t::CONFIRM, k == 0 ? -1 : k, "");
    if (k == 0) Status(node_status_t::CONFIRM, 0, "");
    return true;
  }

  /// Appends recorded state k: the beam's row; with disks, their row if k is a disk row
  /// (Scene::IsDiskRecordStep) and the events that came with the state.
  /// One recorded state: the beam's row (b: none in a DEM-only scene) and, at disk-record
  /// steps, the disks' row.
  void AppendState(int64_t k, const beam_state_t* b, const dem_state_t* dem) {
    if (b) {
      Append("/beam/time", s_.time(k));
      Append("/beam/step", static_cast<double>(k));
      Append("/beam/w", b->w);
      Append("/beam/theta", b->theta);
      Append("/beam/w_dot", b->w_dot);
      Append("/beam/theta_dot", b->theta_dot);
      Append("/beam/kinetic_energy", b->kinetic_energy);
      Append("/beam/potential_energy", b->potential_energy);
      Append("/beam/load_work", b->load_work);
    }
    if (dem) {
      const dem_state_t& d = *dem;
      if (s_.IsDiskRecordStep(k)) {
        Append("/dem/time", s_.time(k));
        Append("/dem/step", static_cast<double>(k));
        Append("/dem/x", d.x);
        Append("/dem/y", d.y);
        Append("/dem/phi", d.phi);
        Append("/dem/vx", d.vx);
        Append("/dem/vy", d.vy);
        Append("/dem/omega", d.omega);
        Append("/dem/num_beam_contacts", static_cast<double>(d.num_beam_contacts));
        Append("/dem/max_overlap", d.max_overlap);
        series_.at("/dem/reactions").Append(d.reactions);
        series_.at("/dem/impulses").Append(d.impulses);
        ++disk_rows_;
      }
      // The events of every recorded state (each DEM_STATE carries those since the last one),
      // in one write per dataset.
      std::vector<double> et(d.event_time.begin(), d.event_time.end());
      std::vector<double> ek(d.event_kind.begin(), d.event_kind.end());
      std::vector<double> ed(d.event_disk.begin(), d.event_disk.end());
      series_.at("/events/time").Append(et.data(), d.num_events);
      series_.at("/events/kind").Append(ek.data(), d.num_events);
      series_.at("/events/disk").Append(ed.data(), d.num_events);
      for (int e = 0; e < d.num_events && !first_liftoff_; ++e)
        if (d.event_kind[e] == 1) first_liftoff_ = d.event_time[e];
    }
  }

  void WriteSnapshot(int64_t k, const contact_snapshot_t& c, const dem_state_t& d) {
    const hid_t f = file_->id();
    char name[64];
    std::snprintf(name, sizeof name, "/chains/snapshot_%04d", snapshots_++);
    h5::MakeGroups(f, name);
    const std::string g = name;
    h5::WriteAttr(f, g, "time", s_.time(k));
    h5::WriteAttr(f, g, "step", static_cast<double>(k));
    h5::WriteVector(f, g + "/body_a", c.body_a);
    h5::WriteVector(f, g + "/body_b", c.body_b);
    h5::WriteVector(f, g + "/x", c.x);
    h5::WriteVector(f, g + "/y", c.y);
    h5::WriteVector(f, g + "/fn", c.fn);
    h5::WriteVector(f, g + "/ft", c.ft);
    h5::WriteVector(f, g + "/disk_x", d.x);
    h5::WriteVector(f, g + "/disk_y", d.y);
    h5::WriteVector(f, g + "/disk_phi", d.phi);
    std::vector<double> r;
    for (const auto& k2 : s_.dem.disks) r.push_back(k2.radius);
    h5::WriteVector(f, g + "/disk_r", r);
  }

  /// Spectrum of the mean vertical displacement of all beam nodes (SPEC §6), mean removed,
  /// Hann window, zero-padded, peak refined by interpolation (analysis/spectrum.hpp).
  void WriteSpectrum(hid_t f, bool complete) {
    if (!complete || mean_w_.size() < static_cast<size_t>(analysis::kMinSpectrumSamples)) {
      Log("no spectrum: " + std::string(complete ? "too few samples" : "states missing"));
      return;
    }
    const analysis::Spectrum sp = analysis::AmplitudeSpectrum(mean_w_, s_.output_interval);
    h5::MakeGroups(f, "/spectrum");
    h5::WriteVector(f, "/spectrum/frequency", sp.frequency);
    h5::WriteAttr(f, "/spectrum/frequency", "units", std::string("Hz"));
    h5::WriteVector(f, "/spectrum/amplitude", sp.amplitude);
    h5::WriteAttr(f, "/spectrum/amplitude", "units", std::string("m"));
    h5::WriteAttr(f, "/spectrum", "signal",
                  std::string("mean vertical displacement of all beam nodes, mean removed"));
    h5::WriteAttr(f, "/spectrum", "window", sp.window);
    h5::WriteAttr(f, "/spectrum", "zero_padding", static_cast<double>(sp.zero_padding));
    h5::WriteAttr(f, "/spectrum", "n_signal", static_cast<double>(sp.n_signal));
    h5::WriteAttr(f, "/spectrum", "n_fft", static_cast<double>(sp.n_fft));
    h5::WriteAttr(f, "/spectrum", "df", sp.df);
    h5::WriteAttr(f, "/spectrum", "t_from", s_.spectrum_from);
    h5::WriteAttr(f, "/spectrum", "peak_frequency", sp.peak_frequency);
    h5::WriteAttr(f, "/spectrum", "peak_amplitude", sp.peak_amplitude);
    Log("spectrum: peak at " + std::to_string(sp.peak_frequency) + " Hz");
  }

  void Flush() {
    timer_([&] {
      if (file_) file_->Flush();
    });
    last_flush_ = Clock::now();
  }

  void Finish(bool ok) {
    if (!file_) return;
    const hid_t f = file_->id();
    std::vector<double> gaps;
    // After the run's STOP every recorded state of the run is expected; otherwise those up to
    // the last one that arrived.
    const int64_t upto = ok ? s_.num_steps : std::min(last_k_, s_.num_steps);
    for (int64_t k = 0; k <= upto; ++k)
      if (IsRecordStep(s_, k) && !wrote_.count(k)) gaps.push_back(static_cast<double>(k));
    h5::MakeGroups(f, "/gaps");
    h5::WriteVector(f, "/gaps/step", gaps);
    h5::WriteAttr(f, "/gaps/step", "meaning",
                  std::string("recorded-state indices that never arrived (lost messages)"));
    h5::WriteAttr(f, "/", "first_liftoff_time", first_liftoff_ ? *first_liftoff_ : -1.0);
    H5Adelete(f, "complete");
    h5::WriteAttr(f, "/", "complete", ok && gaps.empty() ? 1.0 : 0.0);
    h5::WriteAttr(f, "/", "messages_dropped", static_cast<double>(dropped()));
    if (s_.spectrum) WriteSpectrum(f, gaps.empty());
    timer_([&] {
      series_.clear();
      file_->Close();
      file_.reset();
    });
    std::string where = partial_;
    if (ok) {
      std::error_code rn;
      std::filesystem::rename(partial_, s_.output_file, rn);
      if (rn)
        throw std::runtime_error("cannot rename " + partial_ + " to " + s_.output_file + ": " +
                                 rn.message());
      where = s_.output_file;
      std::error_code ec;
      if (s_.checkpoint_every > 0) std::filesystem::remove_all(ckpt::Dir(s_), ec);  // done with
    } else {
      Log("the run did not end normally: its output stays in " + partial_ +
          " (marked incomplete); " + s_.output_file + " is untouched");
    }
    std::error_code ec;
    const auto bytes = std::filesystem::file_size(where, ec);
    char size[64];
    std::snprintf(size, sizeof size, "%.1f MB", ec ? -1.0 : static_cast<double>(bytes) / 1e6);
    const double wall = std::chrono::duration<double>(timer_.wall).count();
    const double per = wrote_.empty() ? 0.0 : 1e3 / static_cast<double>(wrote_.size());
    char timing[160];
    std::snprintf(timing, sizeof timing,
                  "HDF5 writing %.3f s CPU, %.3f s wall (%.3f ms CPU, %.3f ms wall per state)",
                  timer_.cpu, wall, timer_.cpu * per, wall * per);
    summary_ = "wrote " + std::to_string(wrote_.size()) + " states" +
               (s_.needs_dem() ? " (" + std::to_string(disk_rows_) + " with the disks)" : "") +
               " to " + where + ", " + size + ", " + std::to_string(gaps.size()) + " gaps; " +
               timing;  // (the coordinator prints it)
  }

  std::string partial_ = PartialOutputPath(s_.output_file);
  std::optional<h5::File> file_;
  std::map<std::string, h5::Series> series_;
  std::map<int64_t, std::shared_ptr<beam_state_t>> beam_;
  std::map<int64_t, std::shared_ptr<dem_state_t>> dem_;
  std::map<int64_t, std::shared_ptr<contact_snapshot_t>> snaps_;
  int snapshots_ = 0;
  int64_t disk_rows_ = 0;
  WriteTimer timer_;  ///< HDF5 appends, flushes and the final close
  std::vector<double> mean_w_;
  std::unique_ptr<lcm::LogFile> log_;
  int64_t events_ = 0;
  std::set<int64_t> wrote_;
  int64_t last_k_ = -1;
  /// The last step the coordinator has granted (its STEPs); resumed: those before the
  /// checkpoint.
  int64_t issued_ = s_.resume_step > 0 ? s_.resume_step - 1 : -1;
  std::optional<double> first_liftoff_;
  std::string summary_;
  Clock::time_point last_flush_ = Clock::now();
};

}  // namespace

int RunLoggerNode(Bus* bus, const Scene& scene) {
  LoggerNode n(bus, scene);
  return n.Run();
}

int ReplayLog(const std::string& log_path, const Scene& scene) {
  LoggerNode n(nullptr, scene);
  return n.Replay(log_path);
}

}  // namespace gleb::logger
