#include "fem_node/node.hpp"

#include <cmath>
#include <gleb/beam_model_t.hpp>
#include <gleb/beam_state_t.hpp>
#include <gleb/contact_load_t.hpp>
#include <gleb/node_status_t.hpp>
#include <gleb/step_cmd_t.hpp>
#include <map>
#include <optional>

#include "common/node_util.hpp"
#include "fem_node/beam.hpp"
#include "fem_node/integrator.hpp"

namespace gleb::fem {

namespace {

const char* kNode = "fem_node";

BeamParams Params(const BeamSpec& b) {
  BeamParams p;
  p.length = b.length;
  p.thickness = b.thickness;
  p.depth = b.depth;
  p.density = b.density;
  p.youngs_modulus = b.youngs_modulus;
  p.poisson_ratio = b.poisson_ratio;
  p.elements = b.elements;
  p.boundary = b.boundary;
  p.k_trans_left = b.k_trans_left;
  p.k_rot_left = b.k_rot_left;
  p.k_trans_right = b.k_trans_right;
  p.k_rot_right = b.k_rot_right;
  p.theory = b.theory;
  p.shear_coefficient = b.shear_coefficient;
  p.rayleigh_alpha = b.rayleigh_alpha;
  p.rayleigh_beta = b.rayleigh_beta;
  return p;
}

std::vector<Load> Loads(const std::vector<LoadSpec>& in) {
  std::vector<Load> out;
  for (const auto& l : in) {
    Load o;
    o.kind = l.type == "uniform" ? Load::Kind::kUniform : Load::Kind::kPoint;
    o.x = l.x;
    o.offset = l.offset;
    o.envelope = l.envelope;
    o.frequency = l.frequency;
    o.phase = l.phase;
    out.push_back(o);
  }
  return out;
}

class FemNode {
 public:
  FemNode(Bus* bus, const Scene& s)
      : bus_(bus), s_(s), drops_(kNode), model_(Params(s.beam)), loads_(Loads(s.beam.loads)) {
    inbox_ = bus->Subscribe({Ch(kHeader), Ch(kStep), Ch(kContactLoad)});
    IntegratorOptions opt;
    opt.rho_infinity = s.beam.rho_infinity;
    opt.modes = s.beam.modes;
    integ_ = MakeIntegrator(s.beam.implementation, opt);
    gravity_ = s.beam.gravity ? model_.UniformLoad(-model_.mass_per_length() * s.gravity)
                              : Eigen::VectorXd::Zero(model_.num_full_dof());
    gravity_free_ = model_.ToFree(gravity_);
    u0_ = Eigen::VectorXd::Zero(model_.num_full_dof());
    if (s.beam.initial_state == "static")
      u0_ = model_.StaticSolve(gravity_ + model_.LoadVector(Loads(s.beam.initial_loads), 0.0));
    compliant_ = s.scheme == "serial-compliant";
    parallel_ = s.scheme == "parallel";
    if (!s.needs_dem()) InitIntegrator(Eigen::VectorXd::Zero(model_.num_full_dof()));
    MakeModel();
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
            Status(node_status_t::DONE, done_step_, "stopped by the coordinator");
            return c.ok ? 0 : 1;
          }
          OnStep(c);
        } else if (m->channel == Ch(kContactLoad)) {
          OnLoad(*m);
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

  void MakeModel() {
    bm_.step = 0;
    bm_.run_id = s_.run_id;
    bm_.implementation = s_.beam.implementation;
    bm_.num_nodes = model_.num_nodes();
    for (int i = 0; i < model_.num_nodes(); ++i) bm_.x.push_back(model_.node_x(i));
    bm_.half_thickness = 0.5 * s_.beam.thickness;
    bm_.num_dof = 0;
    bm_.velocity_factor = 0;  // known once the integrator is initialised (FillCompliance)
  }

  void FillCompliance() {
    const Eigen::MatrixXd& G = integ_->Compliance();
    if (G.size() == 0) return;
    const int n = model_.num_full_dof();
    const auto& fd = model_.free_dofs();
    bm_.num_dof = n;
    bm_.compliance.assign(n, std::vector<double>(n, 0.0));
    for (size_t i = 0; i < fd.size(); ++i)
      for (size_t j = 0; j < fd.size(); ++j) bm_.compliance[fd[i]][fd[j]] = G(i, j);
    bm_.velocity_factor = integ_->VelocityFactor();
  }

  Eigen::VectorXd External(double t) const { return gravity_ + model_.LoadVector(loads_, t); }
  /// The scene's beam loads without gravity on the free DOFs (they do work; gravity is potential).
  Eigen::VectorXd Applied(double t) const { return model_.ToFree(model_.LoadVector(loads_, t)); }

  /// Mechanical energy of the state (u, v) on the free DOFs, and the load work so far
  /// (beam_state_t). The same for every implementation: the model's M and K, not the
  /// integrator's internal (e.g. modal) variables.
  void SetEnergy(const Eigen::VectorXd& u, const Eigen::VectorXd& v, beam_state_t* b) const {
    b->kinetic_energy = 0.5 * v.dot(model_.M() * v);
    b->potential_energy = 0.5 * u.dot(model_.K() * u) - gravity_free_.dot(u);
    b->load_work = load_work_;
  }

  void InitIntegrator(const Eigen::VectorXd& contact0) {
    initial_load_ = contact0;
    applied_prev_ = Applied(0.0);
    const Eigen::VectorXd f0 = External(0.0) + contact0;
    integ_->Init(model_.M(), model_.C(), model_.K(), s_.window, model_.ToFree(u0_),
                 Eigen::VectorXd::Zero(model_.num_free_dof()), model_.ToFree(f0));
    FillCompliance();
    initialised_ = true;
    last_state_ = MakeState(0);
  }

  void Predict(int64_t k, beam_state_t* b) const {
    // Free prediction of the state at t_{k+1}: the next step's load without contact.
    Eigen::VectorXd u, v;
    integ_->Predict(model_.ToFree(External(s_.time(k + 1))), &u, &v);
    const Eigen::VectorXd U = model_.ToFull(u), V = model_.ToFull(v);
    const int n = model_.num_nodes();
    b->num_pred = n;
    b->w_free.resize(n);
    b->theta_free.resize(n);
    b->w_dot_free.resize(n);
    b->theta_dot_free.resize(n);
    for (int i = 0; i < n; ++i) {
      b->w_free[i] = U[2 * i];
      b->theta_free[i] = U[2 * i + 1];
      b->w_dot_free[i] = V[2 * i];
      b->theta_dot_free[i] = V[2 * i + 1];
    }
  }

  std::shared_ptr<beam_state_t> MakeState(int64_t k) {
    auto b = std::make_shared<beam_state_t>();
    b->step = k;
    b->run_id = s_.run_id;
    const int n = model_.num_nodes();
    b->num_nodes = n;
    const Eigen::VectorXd U = model_.ToFull(integ_->u()), V = model_.ToFull(integ_->v());
    for (int i = 0; i < n; ++i) {
      b->w.push_back(U[2 * i]);
      b->theta.push_back(U[2 * i + 1]);
      b->w_dot.push_back(V[2 * i]);
      b->theta_dot.push_back(V[2 * i + 1]);
      if (!std::isfinite(U[2 * i]) || !std::isfinite(V[2 * i]))
        throw std::runtime_error("blow-up: non-finite beam state at node " + std::to_string(i) +
                                 ", t = " + std::to_string(s_.time(k)) + " s");
    }
    SetEnergy(integ_->u(), integ_->v(), b.get());
    b->num_pred = 0;
    if (compliant_) Predict(k, b.get());
    return b;
  }

  /// Before the run starts the beam's initial state (the geometry the DEM needs to place
  /// disks) goes out at once; the integrator is initialised when the DEM's load at t = 0 is in.
  void PublishInitial() {
    bus_->Publish(Ch(kBeamModel), bm_);
    if (initialised_) {
      bus_->Publish(Ch(kBeamState), *last_state_);
    } else {
      beam_state_t b;
      b.step = 0;
      b.run_id = s_.run_id;
      b.num_nodes = model_.num_nodes();
      for (int i = 0; i < b.num_nodes; ++i) {
        b.w.push_back(u0_[2 * i]);
        b.theta.push_back(u0_[2 * i + 1]);
        b.w_dot.push_back(0.0);
        b.theta_dot.push_back(0.0);
      }
      SetEnergy(model_.ToFree(u0_), Eigen::VectorXd::Zero(model_.num_free_dof()), &b);
      b.num_pred = 0;
      bus_->Publish(Ch(kBeamState), b);
    }
  }

  /// True for a header of this run (it counts as a heartbeat).
  bool OnHeader(const BusMessage& m) {
    if (!AcceptHeader(m, s_, &drops_)) return false;
    if (started_) return true;
    PublishInitial();
    if (initialised_) Status(node_status_t::READY, -1, "");
    return true;
  }

  void OnLoad(const BusMessage& m) {
    contact_load_t l;
    if (!Decode(m, &l)) return drops_.Drop(m.channel, "malformed");
    if (l.run_id != s_.run_id) return drops_.Drop(m.channel, "run id '" + l.run_id + "'");
    if (l.num_nodes != model_.num_nodes() || static_cast<int>(l.force.size()) != l.num_nodes)
      return drops_.Drop(m.channel, "inconsistent array sizes (" + std::to_string(l.num_nodes) +
                                        " nodes, the beam has " +
                                        std::to_string(model_.num_nodes()) + ")");
    if (l.step == -1) {
      if (!initialised_) {
        InitIntegrator(ToVec(l));
        PublishInitial();
        Status(node_status_t::READY, -1, "");
      }
      return;
    }
    if (l.step < NeededLoad(done_step_ + 1)) return;  // a re-send already used
    if (l.step > NeededLoad(done_step_ + 1) + 1)
      return drops_.Drop(m.channel, "step from the future");
    loads_in_[l.step] = ToVec(l);
    TryStep();
  }

  Eigen::VectorXd ToVec(const contact_load_t& l) const {
    Eigen::VectorXd f(model_.num_full_dof());
    for (int i = 0; i < l.num_nodes; ++i) {
      f[2 * i] = l.force[i];
      f[2 * i + 1] = l.moment[i];
      if (!std::isfinite(l.force[i]) || !std::isfinite(l.moment[i]))
        throw std::runtime_error("CONTACT_LOAD " + std::to_string(l.step) +
                                 " carries a non-finite load at node " + std::to_string(i));
    }
    return f;
  }

  int64_t NeededLoad(int64_t s) const { return parallel_ ? s - 1 : s; }

  void OnStep(const step_cmd_t& c) {
    if (!initialised_) throw std::runtime_error("STEP before the initial contact load arrived");
    started_ = true;
    if (c.step <= done_step_) {  // idempotent: re-send the cached result
      if (c.step == done_step_) bus_->Publish(Ch(kBeamState), *last_state_);
      return;
    }
    if (c.step != done_step_ + 1) {
      drops_.Drop(Ch(kStep), "step " + std::to_string(c.step) + " from the future (at step " +
                                 std::to_string(done_step_ + 1) + ")");
      return;
    }
    want_ = c.step;
    // The DEM may have missed the state it needs for this step: re-send it.
    if (c.attempt > 0) bus_->Publish(Ch(kBeamState), *last_state_);
    TryStep();
  }

  void TryStep() {
    if (!want_) return;
    const int64_t s = *want_, need = NeededLoad(s);
    Eigen::VectorXd fc;
    if (!s_.needs_dem()) {
      fc = Eigen::VectorXd::Zero(model_.num_full_dof());  // a beam alone: no contact load
    } else if (need < 0) {
      fc = initial_load_;  // parallel STEP 0: CONTACT_LOAD -1, the load at t = 0
    } else {
      auto it = loads_in_.find(need);
      if (it == loads_in_.end()) return;
      fc = it->second;
    }
    const Eigen::VectorXd u_before = integ_->u();
    const Eigen::VectorXd loads = model_.LoadVector(loads_, s_.time(s + 1));
    integ_->Step(model_.ToFree(gravity_ + loads + fc));  // External(t_s+1) + fc
    // Work of the applied loads over the window (trapezoidal: exact for the average-acceleration
    // rule's energy balance, second order otherwise); the window's start load is the last end's.
    const Eigen::VectorXd applied = model_.ToFree(loads);
    load_work_ += 0.5 * (applied_prev_ + applied).dot(integ_->u() - u_before);
    applied_prev_ = applied;
    done_step_ = s;
    want_.reset();
    loads_in_.erase(loads_in_.begin(), loads_in_.upper_bound(need));
    last_state_ = MakeState(s + 1);
    bus_->Publish(Ch(kBeamState), *last_state_);
  }

  Bus* bus_;
  const Scene& s_;
  DropCounter drops_;
  BeamModel model_;
  std::vector<Load> loads_;
  std::unique_ptr<TimeIntegrator> integ_;
  Eigen::VectorXd gravity_, gravity_free_, u0_, initial_load_;
  double load_work_ = 0;          ///< J, work of the scene's beam loads since t = 0
  Eigen::VectorXd applied_prev_;  ///< Applied() at the end of the last step
  bool compliant_ = false, parallel_ = false, initialised_ = false, started_ = false;
  beam_model_t bm_;
  std::shared_ptr<Inbox> inbox_;
  std::shared_ptr<beam_state_t> last_state_;
  std::map<int64_t, Eigen::VectorXd> loads_in_;
  int64_t done_step_ = -1;
  std::optional<int64_t> want_;
};

}  // namespace

int RunFemNode(Bus* bus, const Scene& scene) {
  FemNode n(bus, scene);
  return n.Run();
}

}  // namespace gleb::fem
