#include "dem_node/node.hpp"

#include <algorithm>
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

#include "common/node_util.hpp"
#include "dem_node/dem.hpp"

namespace gleb::dem {

namespace {

const char* kNode = "dem_node";

BeamKinematics Kin(const beam_state_t& b, bool pred) {
  BeamKinematics k;
  const int n = b.num_nodes;
  k.u.resize(2 * n);
  k.v.resize(2 * n);
  for (int i = 0; i < n; ++i) {
    k.u[2 * i] = pred ? b.w_free[i] : b.w[i];
    k.u[2 * i + 1] = pred ? b.theta_free[i] : b.theta[i];
    k.v[2 * i] = pred ? b.w_dot_free[i] : b.w_dot[i];
    k.v[2 * i + 1] = pred ? b.theta_dot_free[i] : b.theta_dot[i];
  }
  return k;
}

std::string Sci(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3e", v);
  return b;
}

/// Energy guard (docs/coupling.md, "Energy guard"). The coupled system is passive: with gravity
/// as potential energy, E = E_beam + E_disks - (work of the beam loads) can only decrease
/// (contact and Rayleigh damping, friction, rolling resistance), up to the elastic energy stored
/// in the contacts, U_c >= 0, which E does not count: the true energy E + U_c cannot grow, so
/// E(t) - E(0) <= U_c(0) - U_c(t) <= U_c(0). For disks resting under their weight on the beam
/// U_c(0) <= (contact force) x (overlap) <= G xi_max, G = sum m_i max(g, 1) (the contact force
/// grows with the overlap; xi_max = the largest disk-beam overlap so far). The guard fires when
///   E(t) - E(0) > G xi_max + kTolerance * (K_max(t) + kFloor * sum m_i max(g, 1) R_i),
/// K_max(t) = the largest kinetic energy (beam + disks) over [0, t]: the run has gained more
/// than 5 % of the largest energy that ever moved. An instability creates energy that shows up
/// as motion, so its gain is of the order of K_max itself (measured 1.2 .. 1.8 K_max on the
/// unstable runs, where it passes 0.05 K_max within 3 ms), while the legitimate schemes' own
/// energy errors stay below 2e-3 K_max (docs/coupling.md lists the margins per scene). The
/// floor (the energy of lifting every disk by 1e-4 of its radius) keeps the first windows, when
/// nothing moves yet, from firing on round-off and start-up transients (1.3e-11 J in the first
/// window of the validation scenes, 1.3e-3 of the floor).
class EnergyGuard {
 public:
  static constexpr double kTolerance = 0.05;
  static constexpr double kFloor = 1e-4;

  /// The beam state and the disks at the same time t; `overlap` is the largest disk-beam
  /// overlap of the last window (0 before the first). Throws std::runtime_error when the guard
  /// fires, naming the FEM implementation and the coupling scheme.
  void Check(double t, const beam_state_t& b, const DemSystem& d, double g, double overlap,
             const std::string& implementation, const std::string& scheme) {
    const double ke_d = d.KineticEnergy();
    double pe_d = 0;
    for (int i = 0; i < d.num_disks(); ++i) pe_d += d.mass(i) * g * d.y()[i];
    const double ke = b.kinetic_energy + ke_d;
    const double e = ke + b.potential_energy + pe_d - b.load_work;
    if (!e0_) {
      double wr = 0;
      for (int i = 0; i < d.num_disks(); ++i) {
        weight_ += d.mass(i) * std::max(g, 1.0);
        wr += d.mass(i) * std::max(g, 1.0) * d.radius(i);
      }
      e0_ = e;
      floor_ = kFloor * wr;
    }
    ke_max_ = std::max(ke_max_, ke);
    overlap_max_ = std::max(overlap_max_, overlap);
    const double gain = e - *e0_, allowance = weight_ * overlap_max_, scale = ke_max_ + floor_;
    const double ratio = (gain - allowance) / scale;
    if (ratio > worst_) {
      worst_ = ratio;
      worst_t_ = t;
    }
    if (ratio > kTolerance)
      throw std::runtime_error(
          "energy guard: the coupled system gained " + Sci(gain) +
          " J since t = 0 by t = " + std::to_string(t) + " s (E = " + Sci(e) + " J: beam kinetic " +
          Sci(b.kinetic_energy) + " + potential " + Sci(b.potential_energy) + ", disks kinetic " +
          Sci(ke_d) + " + potential " + Sci(pe_d) + ", minus the beam loads' work " +
          Sci(b.load_work) + "; E(0) = " + Sci(*e0_) + " J). Less an allowance of " +
          Sci(allowance) + " J for the energy of the contacts at rest, that is " + Sci(ratio) +
          " x the largest kinetic energy so far (" + Sci(scale) +
          " J, floor included); the guard fires above " + Sci(kTolerance) +
          ". Beam, disks and contacts are passive, so this is a numerical instability, likely "
          "of beam.implementation = \"" +
          implementation + "\" with coupling.scheme = \"" + scheme +
          "\"; try beam.implementation = \"galerkin-newmark\" or \"generalized-alpha\" with "
          "coupling.scheme = \"serial-compliant\" (stiff contacts), or a smaller coupling.window "
          "(coupling.energy_guard = false turns this check off)");
  }
  bool active() const { return e0_.has_value(); }
  /// Largest (E(t) - E(0) - allowance) / (K_max + floor) so far, and when.
  double worst() const { return worst_; }
  double worst_time() const { return worst_t_; }

 private:
  std::optional<double> e0_;
  double weight_ = 0, floor_ = 0, ke_max_ = 0, overlap_max_ = 0, worst_ = -1e300, worst_t_ = 0;
};

class DemNode {
 public:
  DemNode(Bus* bus, const Scene& s) : bus_(bus), s_(s), drops_(kNode) {
    inbox_ = bus->Subscribe({Ch(kHeader), Ch(kStep), Ch(kBeamModel), Ch(kBeamState)});
  }

  int Run() {
    const auto hb = HeartbeatTimeout(s_);
    auto last_coord = std::chrono::steady_clock::now();
    for (;;) {
      auto m = inbox_->Pop(std::chrono::milliseconds(100));
      if (!m) {
        if (std::chrono::steady_clock::now() - last_coord > hb) {
          Log(kNode, "no message from the coordinator for " + std::to_string(hb.count() / 1000.0) +
                         " s: it has vanished; exiting");
          return 3;
        }
        continue;
      }
      try {
        if (m->channel == Ch(kHeader)) {
          // Only this run's coordinator keeps the node alive (not foreign or broken traffic).
          if (OnHeader(*m)) last_coord = std::chrono::steady_clock::now();
        } else if (m->channel == Ch(kStep)) {
          step_cmd_t c;
          if (!Decode(*m, &c)) {
            drops_.Drop(m->channel, "malformed");
            continue;
          }
          if (c.run_id != s_.run_id) {
            drops_.Drop(m->channel, "run id '" + c.run_id + "' is not this run's");
            continue;
          }
          last_coord = std::chrono::steady_clock::now();
          if (c.action == step_cmd_t::ACTION_STOP) {
            if (energy_.active())
              Log(kNode, "energy guard: largest gain " + Sci(energy_.worst()) +
                             " of the largest kinetic energy (at t = " +
                             std::to_string(energy_.worst_time()) + " s; it fires above " +
                             Sci(EnergyGuard::kTolerance) + ")");
            Status(node_status_t::DONE, done_step_, "stopped by the coordinator");
            return c.ok ? 0 : 1;
          }
          OnStep(c);
        } else if (m->channel == Ch(kBeamModel)) {
          OnModel(*m);
        } else if (m->channel == Ch(kBeamState)) {
          OnBeamState(*m);
        }
      } catch (const std::exception& e) {
        Log(kNode, std::string("error: ") + e.what());
        for (int i = 0; i < 3; ++i) Status(node_status_t::ERROR, done_step_, e.what());
        return 1;
      }
    }
  }

 private:
  std::string Ch(const char* n) const { return Channel(s_.run_id, n); }

  void Status(int8_t state, int64_t step, const std::string& text) {
    PublishStatus(bus_, s_, kNode, state, step, text, drops_.count());
  }

  /// True for a header of this run (it counts as a heartbeat).
  bool OnHeader(const BusMessage& m) {
    if (!AcceptHeader(m, s_, &drops_)) return false;
    if (started_) return true;
    // Until the run starts, every header re-sends what the others need from this node.
    if (dem_) PublishInitial();
    if (Ready()) Status(node_status_t::READY, -1, "");
    return true;
  }

  bool Ready() const {
    if (!dem_) return false;
    if (s_.scheme == "serial-compliant") {
      if (beam_.count(0) && beam_.at(0).num_pred > 0 && !dem_->has_compliance())
        throw std::runtime_error(
            "coupling.scheme = \"serial-compliant\" needs a FEM "
            "implementation with a step compliance; '" +
            implementation_ + "' has none");
      return beam_.count(0) && beam_.at(0).num_pred == beam_.at(0).num_nodes &&
             dem_->has_compliance();
    }
    return beam_.count(0) > 0;
  }

  void OnModel(const BusMessage& m) {
    if (dem_ && dem_->has_compliance()) return;
    beam_model_t bm;
    if (!Decode(m, &bm)) return drops_.Drop(m.channel, "malformed");
    if (bm.run_id != s_.run_id) return drops_.Drop(m.channel, "run id '" + bm.run_id + "'");
    if (bm.num_nodes < 2 || static_cast<int>(bm.x.size()) != bm.num_nodes ||
        (bm.num_dof != 0 && bm.num_dof != 2 * bm.num_nodes) ||
        static_cast<int>(bm.compliance.size()) != bm.num_dof)
      return drops_.Drop(m.channel, "inconsistent array sizes");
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
    g.compliance = std::move(G);
    num_nodes_ = bm.num_nodes;
    dem_ = std::make_unique<DemSystem>(s_, std::move(g));
    if (beam_.count(0)) PublishInitial();
  }

  void OnBeamState(const BusMessage& m) {
    beam_state_t b;
    if (!Decode(m, &b)) return drops_.Drop(m.channel, "malformed");
    if (b.run_id != s_.run_id) return drops_.Drop(m.channel, "run id '" + b.run_id + "'");
    if (b.num_nodes != num_nodes_ && num_nodes_ != 0)
      return drops_.Drop(m.channel, "inconsistent array sizes");
    if (b.num_pred != 0 && b.num_pred != b.num_nodes)
      return drops_.Drop(m.channel, "inconsistent prediction size");
    if (b.step < done_step_ + 1) return;  // a re-send of a state already used: harmless
    if (b.step > done_step_ + 2) return drops_.Drop(m.channel, "step from the future");
    beam_[b.step] = std::move(b);
    if (dem_ && !initial_load_sent_ && beam_.count(0)) PublishInitial();
    TryStep();
  }

  void PublishInitial() {
    if (!beam_.count(0)) return;
    if (!placed_) {
      dem_->PlaceInitial(Kin(beam_.at(0), false));
      placed_ = true;
      last_state_ = MakeState(0);
      if (s_.IsSnapshotStep(0)) last_snap_ = MakeSnapshot(0);
    }
    contact_load_t l = MakeLoad(-1, dem_->CurrentLoad(Kin(beam_.at(0), false)), 0);
    bus_->Publish(Ch(kContactLoad), l);
    initial_load_sent_ = true;
    bus_->Publish(Ch(kDemState), *last_state_);
    if (last_snap_ && last_snap_->step == 0) bus_->Publish(Ch(kContacts), *last_snap_);
  }

  contact_load_t MakeLoad(int64_t step, const Eigen::VectorXd& f, int contacts) {
    contact_load_t l;
    l.step = step;
    l.run_id = s_.run_id;
    l.num_nodes = num_nodes_;
    l.force.resize(num_nodes_);
    l.moment.resize(num_nodes_);
    for (int i = 0; i < num_nodes_; ++i) {
      l.force[i] = f[2 * i];
      l.moment[i] = f[2 * i + 1];
    }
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

  void OnStep(const step_cmd_t& c) {
    started_ = true;
    if (c.step <= done_step_) {  // already done: re-send the cached result, no recompute
      if (c.step == done_step_ && last_load_) {
        bus_->Publish(Ch(kContactLoad), *last_load_);
        if (last_state_ && last_state_->step == c.step + 1)
          bus_->Publish(Ch(kDemState), *last_state_);
        if (last_snap_ && last_snap_->step == c.step + 1) bus_->Publish(Ch(kContacts), *last_snap_);
      }
      return;
    }
    if (c.step != done_step_ + 1) {
      drops_.Drop(Ch(kStep), "step " + std::to_string(c.step) + " from the future (at step " +
                                 std::to_string(done_step_ + 1) + ")");
      return;
    }
    want_ = c.step;
    want_record_ = c.record != 0;
    TryStep();
  }

  void TryStep() {
    if (!want_ || *want_ != done_step_ + 1 || !dem_ || !placed_) return;
    const int64_t s = *want_;
    auto it = beam_.find(s);
    if (it == beam_.end()) return;  // waits for BEAM_STATE s (the FEM re-sends on request)
    BeamWindow bw;
    bw.compliant = s_.scheme == "serial-compliant";
    bw.start = Kin(it->second, false);
    if (bw.compliant) {
      if (it->second.num_pred != it->second.num_nodes)
        throw std::runtime_error("BEAM_STATE " + std::to_string(s) + " has no free prediction");
      bw.free_end = Kin(it->second, true);
    }
    // Beam state s and the disks are both at t_s here (before the window).
    const beam_state_t& b = it->second;
    if (s_.energy_guard && std::isfinite(b.kinetic_energy) && std::isfinite(b.potential_energy) &&
        std::isfinite(b.load_work))
      energy_.Check(s_.time(s), b, *dem_, s_.gravity, max_overlap_, implementation_, s_.scheme);
    WindowResult r = dem_->Window(s_.time(s), bw);
    contacts_ = r.beam_contacts;
    window_react_ = r.reactions;
    max_overlap_ = r.max_overlap;
    for (auto& e : dem_->TakeEvents()) {
      if (e.kind == 1 && !first_liftoff_) {
        first_liftoff_ = e.time;
        Log(kNode, "disk " + std::to_string(e.disk) +
                       " first lifts off the beam at t = " + std::to_string(e.time) + " s");
      }
      pending_events_.push_back(e);
    }
    last_load_ = std::make_shared<contact_load_t>(MakeLoad(s, r.load, r.beam_contacts));
    done_step_ = s;
    want_.reset();
    beam_.erase(beam_.begin(), beam_.upper_bound(s));
    bus_->Publish(Ch(kContactLoad), *last_load_);
    if (want_record_ || IsRecordStep(s_, s + 1)) {
      last_state_ = MakeState(s + 1);
      bus_->Publish(Ch(kDemState), *last_state_);
    }
    if (s_.IsSnapshotStep(s + 1)) {
      last_snap_ = MakeSnapshot(s + 1);
      bus_->Publish(Ch(kContacts), *last_snap_);
    }
  }

  Bus* bus_;
  const Scene& s_;
  DropCounter drops_;
  std::shared_ptr<Inbox> inbox_;
  std::unique_ptr<DemSystem> dem_;
  int num_nodes_ = 0;
  std::string implementation_;
  std::map<int64_t, beam_state_t> beam_;
  bool placed_ = false, initial_load_sent_ = false, started_ = false;
  int64_t done_step_ = -1;
  std::optional<int64_t> want_;
  bool want_record_ = false;
  std::shared_ptr<contact_load_t> last_load_;
  std::shared_ptr<dem_state_t> last_state_;
  std::shared_ptr<contact_snapshot_t> last_snap_;
  std::vector<ContactEvent> pending_events_;
  std::optional<double> first_liftoff_;
  int contacts_ = 0;
  Reactions window_react_;
  double max_overlap_ = 0;
  EnergyGuard energy_;
};

}  // namespace

int RunDemNode(Bus* bus, const Scene& scene) {
  DemNode n(bus, scene);
  return n.Run();
}

}  // namespace gleb::dem
