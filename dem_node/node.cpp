#include "dem_node/node.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <gleb/beam_model_t.hpp>
#include <gleb/beam_state_t.hpp>
#include <gleb/contact_load_t.hpp>
#include <gleb/contact_snapshot_t.hpp>
#include <gleb/dem_state_t.hpp>
#include <gleb/node_status_t.hpp>
#include <gleb/step_cmd_t.hpp>
#include <map>
#include <memory>
#include <optional>

#include "common/beam_dofs.hpp"
#include "common/beam_interpolation.hpp"
#include "common/checkpoint.hpp"
#include "common/node_loop.hpp"
#include "common/node_util.hpp"
#include "dem_node/dem.hpp"
#include "dem_node/energy_guard.hpp"

namespace gleb::dem {

namespace {

const char* kNode = "dem_node";

/// The beam state (pred: its free prediction) as full nodal DOFs.
BeamKinematics Kin(const beam_state_t& b, bool pred) {
  BeamKinematics k;
  dofs::Interleave(pred ? b.w_free : b.w, pred ? b.theta_free : b.theta, &k.u);
  dofs::Interleave(pred ? b.w_dot_free : b.w_dot, pred ? b.theta_dot_free : b.theta_dot, &k.v);
  return k;
}

std::string Sci(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3e", v);
  return b;
}

/// The channels dem_node reads besides HEADER and STEP: none without a beam.
std::vector<const char*> Inputs(const Scene& s) {
  if (!s.needs_fem()) return {};
  return {kBeamModel, kBeamState};
}

/// dem_node on the node skeleton (common/node_loop.hpp; channels in node.hpp): BEAM_MODEL and
/// BEAM_STATE in, one DEM window per granted step, CONTACT_LOAD, DEM_STATE and CONTACTS out.
/// In a DEM-only scene (no [beam]) it reads nothing but the coordinator's: a window per
/// granted step as soon as it is granted, CONTACT_LOAD with no nodes as the step's report.
class DemNode : public NodeLoop {
 public:
  DemNode(Bus* bus, const Scene& s) : NodeLoop(bus, s, {kNode, Inputs(s), true}) {}

 private:
  void OnStart() override {
    if (s_.needs_fem()) return;  // the DEM is built from BEAM_MODEL
    dem_ = std::make_unique<DemSystem>(s_, BeamGeometry{});
    if (resume_pending_) return Restore();
    dem_->PlaceInitial(BeamKinematics{});
    placed_ = true;
    last_state_ = MakeState(0);
    if (s_.IsSnapshotStep(0)) last_snap_ = MakeSnapshot(0);
  }

  void OnMessage(const BusMessage& m) override {
    if (m.channel == Ch(kBeamModel)) {
      OnModel(m);
    } else if (m.channel == Ch(kBeamState)) {
      OnBeamState(m);
    }
  }

  int OnStop(const step_cmd_t& c) override {
    if (energy_.active())
      Log("energy guard: largest gain " + Sci(energy_.worst()) +
          " of the largest kinetic energy (at t = " + std::to_string(energy_.worst_time()) +
          " s; it fires above " + Sci(EnergyGuard::kTolerance) + ")");
    return NodeLoop::OnStop(c);
  }

  void OnHeader() override {
    if (started()) return;
    // Until the run starts, every header re-sends what the others need from this node.
    if (dem_) PublishInitial();
    if (!Ready()) return;
    if (resume_pending_) Restore();
    Status(node_status_t::READY, -1, "");
  }

  /// The state of the checkpoint the run resumes at (docs/checkpoint.md), once the DEM is
  /// built from the FEM's model (with its compliance, whose solver's warm start it holds).
  void Restore() {
    ckpt::Reader r(s_, s_.resume_step, kNode);
    dem_->Load(r);
    r.Vec("node.pending_events", &pending_events_);
    const int has_lift = r.Scalar<int>("node.has_first_liftoff");
    const double lift = r.Scalar<double>("node.first_liftoff");
    first_liftoff_ = has_lift ? std::optional<double>(lift) : std::nullopt;
    contacts_ = r.Scalar<int>("node.contacts");
    window_react_ = r.Scalar<Reactions>("node.window_react");
    max_overlap_ = r.Scalar<double>("node.max_overlap");
    energy_.set_state(r.Scalar<EnergyGuard::State>("node.energy"));
    const std::string impl = r.Str("node.implementation");
    if (s_.needs_fem() && impl != implementation_)
      throw std::runtime_error("checkpoint " + r.path() + ": written with FEM implementation '" +
                               impl + "', this run's is '" + implementation_ + "'");
    r.Done();
    resume_pending_ = false;
    placed_ = initial_load_sent_ = true;
    Log("resumed from " + r.path() + " (t = " + std::to_string(s_.time(s_.resume_step)) + " s)");
  }

  /// The checkpoint at the boundary before window k (the state Restore reads).
  void Checkpoint(int64_t k) {
    ckpt::Writer w(s_, k, kNode);
    dem_->Save(w);
    w.Vec("node.pending_events", pending_events_);
    w.Scalar("node.has_first_liftoff", static_cast<int>(first_liftoff_.has_value()));
    w.Scalar("node.first_liftoff", first_liftoff_.value_or(0.0));
    w.Scalar("node.contacts", contacts_);
    w.Scalar("node.window_react", window_react_);
    w.Scalar("node.max_overlap", max_overlap_);
    w.Scalar("node.energy", energy_.state());
    w.Str("node.implementation", implementation_);
    w.Commit();
    ckpt::Prune(s_, k, kNode);
  }

  bool Ready() const {
    if (!dem_) return false;
    if (!s_.needs_fem()) return placed_ || resume_pending_;
    if (s_.scheme.compliant_contact) {
      // A state with the free prediction but a model without compliance: the FEM sends its
      // model again with every HEADER (100 ms), so only after a second of it is this a FEM
      // without a step compliance; before, it is the order messages arrived in (or a replay).
      const int64_t k0 = first_step();
      if (beam_.count(k0) && beam_.at(k0).num_pred > 0 && !dem_->has_compliance()) {
        const auto now = std::chrono::steady_clock::now();
        if (!no_compliance_since_) no_compliance_since_ = now;
        if (now - *no_compliance_since_ > std::chrono::seconds(1))
          throw std::runtime_error("coupling.scheme = \"" + std::string(s_.scheme.name) +
                                   "\" needs a FEM implementation with a step compliance; '" +
                                   implementation_ + "' has none");
        return false;
      }
      return beam_.count(k0) && beam_.at(k0).num_pred == beam_.at(k0).num_nodes &&
             dem_->has_compliance();
    }
    return beam_.count(first_step()) > 0;
  }

  void OnModel(const BusMessage& m) {
    if (dem_ && dem_->has_compliance()) return;
    auto model = Decode<beam_model_t>(m);
    if (!model) return;
    beam_model_t& bm = *model;
    if (bm.interpolation != kHermiteCubicWdWdx)
      throw std::runtime_error(
          "BEAM_MODEL: interpolation = \"" + bm.interpolation + "\" (FEM implementation '" +
          bm.implementation +
          "'): dem_node builds the beam surface and distributes the contact loads with the "
          "Hermite cubics of (w, dw/dx) and takes only interpolation = \"" +
          kHermiteCubicWdWdx +
          "\" (beam.theory = \"euler-bernoulli\"); a Timoshenko beam's "
          "theta is the section rotation psi, not dw/dx");
    if (bm.num_nodes < 2 || static_cast<int>(bm.x.size()) != bm.num_nodes ||
        (bm.num_dof != 0 && bm.num_dof != 2 * bm.num_nodes) ||
        static_cast<int>(bm.compliance.size()) != bm.num_dof)
      return Drop(m, "inconsistent array sizes");
    Eigen::MatrixXd G;
    if (bm.num_dof > 0) {
      G.resize(bm.num_dof, bm.num_dof);
      for (int i = 0; i < bm.num_dof; ++i)
        for (int j = 0; j < bm.num_dof; ++j) G(i, j) = bm.compliance[i][j];
    }
    implementation_ = bm.implementation;
    if (dem_) {
      if (G.size() > 0) dem_->SetCompliance(std::move(G), bm.velocity_factor);
      return;
    }
    BeamGeometry g;
    g.x = bm.x;
    g.half_thickness = bm.half_thickness;
    g.velocity_factor = bm.velocity_factor;
    num_nodes_ = bm.num_nodes;
    dem_ = std::make_unique<DemSystem>(s_, std::move(g));
    // Set as a later model's would be (its banded solver too), whichever model came first.
    if (G.size() > 0) dem_->SetCompliance(std::move(G), bm.velocity_factor);
    if (beam_.count(0)) PublishInitial();
  }

  void OnBeamState(const BusMessage& m) {
    auto state = Decode<beam_state_t>(m);
    if (!state) return;
    beam_state_t& b = *state;
    if (b.num_nodes != num_nodes_ && num_nodes_ != 0) return Drop(m, "inconsistent array sizes");
    if (b.num_pred != 0 && b.num_pred != b.num_nodes)
      return Drop(m, "inconsistent prediction size");
    if (b.step < done_step() + 1) return;  // a re-send of a state already used: harmless
    if (b.step > done_step() + 2) return Drop(m, "step from the future");
    beam_[b.step] = std::move(b);
    if (dem_ && !initial_load_sent_ && beam_.count(0)) PublishInitial();
    TryStep();
  }

  void PublishInitial() {
    if (s_.resume_step > 0) return;  // the others have theirs from their checkpoints
    if (!s_.needs_fem()) {           // no beam: no load at t = 0, the disks' state only
      Publish(kDemState, *last_state_);
      if (last_snap_ && last_snap_->step == 0) Publish(kContacts, *last_snap_);
      return;
    }
    if (!beam_.count(0)) return;
    if (!placed_) {
      dem_->PlaceInitial(Kin(beam_.at(0), false));
      placed_ = true;
      last_state_ = MakeState(0);
      if (s_.IsSnapshotStep(0)) last_snap_ = MakeSnapshot(0);
    }
    Publish(kContactLoad, MakeLoad(-1, dem_->CurrentLoad(Kin(beam_.at(0), false)), 0));
    initial_load_sent_ = true;
    Publish(kDemState, *last_state_);
    if (last_snap_ && last_snap_->step == 0) Publish(kContacts, *last_snap_);
  }

  contact_load_t MakeLoad(int64_t step, const Eigen::VectorXd& f, int contacts) {
    contact_load_t l;
    l.step = step;
    l.run_id = s_.run_id;
    l.num_nodes = num_nodes_;
    dofs::Split(f, num_nodes_, &l.force, &l.moment);
    l.num_beam_contacts = contacts;
    return l;
  }

  std::shared_ptr<dem_state_t> MakeState(int64_t k) {
    auto d = std::make_shared<dem_state_t>();
    d->step = k;
    d->run_id = s_.run_id;
    const int n = dem_->num_disks();
    d->num_disks = n;
    for (int i = 0; i < n; ++i) {
      d->x.push_back(dem_->x()[i]);
      d->y.push_back(dem_->y()[i]);
      d->phi.push_back(dem_->phi()[i]);
      d->vx.push_back(dem_->velocity(0, i));
      d->vy.push_back(dem_->velocity(1, i));
      d->omega.push_back(dem_->velocity(2, i));
    }
    const Reactions& re = window_react_;
    const double rv[7] = {re.left_x,  re.left_y,  re.right_x, re.right_y,
                          re.floor_x, re.floor_y, re.beam_y};
    std::copy(rv, rv + 7, d->reactions);
    const Reactions& im = dem_->impulses();
    const double iv[7] = {im.left_x,  im.left_y,  im.right_x, im.right_y,
                          im.floor_x, im.floor_y, im.beam_y};
    std::copy(iv, iv + 7, d->impulses);
    d->max_overlap = max_overlap_;
    d->num_beam_contacts = contacts_;
    for (const auto& e : pending_events_) {
      d->event_time.push_back(e.time);
      d->event_kind.push_back(static_cast<int8_t>(e.kind));
      d->event_disk.push_back(e.disk);
    }
    d->num_events = static_cast<int32_t>(pending_events_.size());
    pending_events_.clear();
    return d;
  }

  std::shared_ptr<contact_snapshot_t> MakeSnapshot(int64_t k) {
    auto m = std::make_shared<contact_snapshot_t>();
    m->step = k;
    m->run_id = s_.run_id;
    for (const ContactRecord& c : dem_->Contacts()) {
      m->body_a.push_back(c.a);
      m->body_b.push_back(c.b);
      m->x.push_back(c.x);
      m->y.push_back(c.y);
      m->fn.push_back(c.fn);
      m->ft.push_back(c.ft);
    }
    m->num_contacts = static_cast<int32_t>(m->fn.size());
    return m;
  }

  void OnStep(const step_cmd_t& c) override {
    if (AdmitStep(c)) TryStep();
  }

  /// Computes every window the grant allows whose BEAM_STATE is in (docs/protocol.md); without
  /// a beam every window the grant allows.
  void TryStep() {
    while (dem_ && placed_ && MayCompute(done_step() + 1)) {
      const int64_t s = done_step() + 1;
      const bool ckpt = ckpt::IsCheckpointStep(s_, s) && s != s_.resume_step;
      if (!s_.needs_fem()) {
        if (ckpt) Checkpoint(s);
        WindowDone(s, WindowAlone(s));
        continue;
      }
      auto it = beam_.find(s);
      if (it == beam_.end()) return;  // waits for BEAM_STATE s (the FEM re-sends on request)
      if (ckpt) Checkpoint(s);
      Window(s, it->second);
    }
  }

  /// Window s of a DEM-only scene: the reactions are the window's mean from the impulses.
  WindowResult WindowAlone(int64_t s) {
    const Reactions before = dem_->impulses();
    dem_->Advance(s_.time(s), s_.substeps);
    WindowResult r;
    r.reactions.Add(dem_->impulses(), 1.0 / s_.window);
    r.reactions.Add(before, -1.0 / s_.window);
    return r;
  }

  void Window(int64_t s, const beam_state_t& b) {
    BeamWindow bw;
    bw.compliant = s_.scheme.compliant_contact;
    bw.multirate = bw.compliant;  // n > 1 DEM steps: the Hermite window (docs/coupling.md)
    bw.start = Kin(b, false);
    if (bw.compliant) {
      if (b.num_pred != b.num_nodes)
        throw std::runtime_error("BEAM_STATE " + std::to_string(s) + " has no free prediction");
      bw.free_end = Kin(b, true);
    }
    // Beam state s and the disks are both at t_s here (before the window).
    if (s_.energy_guard && std::isfinite(b.kinetic_energy) && std::isfinite(b.potential_energy) &&
        std::isfinite(b.load_work)) {
      if (!energy_.started()) energy_.Start(WeightsOf(*dem_, s_.gravity));
      energy_.Check(SampleEnergy(s_.time(s), b, *dem_, s_.gravity, max_overlap_), implementation_,
                    s_.scheme.name);
    }
    WindowDone(s, dem_->Window(s_.time(s), bw));
    beam_.erase(beam_.begin(), beam_.upper_bound(s));  // b is gone from here on
  }

  /// Step s is done with result r: the events, the step's reply (CONTACT_LOAD, and DEM_STATE
  /// and CONTACTS where recorded).
  void WindowDone(int64_t s, const WindowResult& r) {
    contacts_ = r.beam_contacts;
    window_react_ = r.reactions;
    max_overlap_ = r.max_overlap;
    for (auto& e : dem_->TakeEvents()) {
      if (e.kind == 1 && !first_liftoff_) {
        first_liftoff_ = e.time;
        Log("disk " + std::to_string(e.disk) +
            " first lifts off the beam at t = " + std::to_string(e.time) + " s");
      }
      pending_events_.push_back(e);
    }
    StepDone(s);
    // What the logger needs first, CONTACT_LOAD last: the coordinator sees the DEM's report
    // of step s in CONTACT_LOAD, so a dem_node that stops in between (killed, SIGSTOP) is the
    // one named, not the logger waiting for its state.
    if (IsRecordStep(s_, s + 1)) {
      last_state_ = MakeState(s + 1);
      Reply(kDemState, *last_state_);
    }
    if (s_.IsSnapshotStep(s + 1)) {
      last_snap_ = MakeSnapshot(s + 1);
      Reply(kContacts, *last_snap_);
    }
    Reply(kContactLoad, MakeLoad(s, r.load, r.beam_contacts));
  }

  std::unique_ptr<DemSystem> dem_;
  int num_nodes_ = 0;
  /// Since when state 0 has come with a prediction but the model without compliance.
  mutable std::optional<std::chrono::steady_clock::time_point> no_compliance_since_;
  std::string implementation_;
  std::map<int64_t, beam_state_t> beam_;
  bool placed_ = false, initial_load_sent_ = false;
  std::shared_ptr<dem_state_t> last_state_;
  std::shared_ptr<contact_snapshot_t> last_snap_;
  std::vector<ContactEvent> pending_events_;
  std::optional<double> first_liftoff_;
  int contacts_ = 0;
  Reactions window_react_;
  double max_overlap_ = 0;
  EnergyGuard energy_;
  bool resume_pending_ = s_.resume_step > 0;  ///< Restore() is still to come
};

}  // namespace

int RunDemNode(Bus* bus, const Scene& scene) {
  DemNode n(bus, scene);
  return n.Run();
}

}  // namespace gleb::dem
