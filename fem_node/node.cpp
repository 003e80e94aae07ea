#include "fem_node/node.hpp"

#include <cmath>
#include <gleb/beam_model_t.hpp>
#include <gleb/beam_state_t.hpp>
#include <gleb/contact_load_t.hpp>
#include <gleb/node_status_t.hpp>
#include <gleb/step_cmd_t.hpp>
#include <map>
#include <optional>

#include "common/beam_dofs.hpp"
#include "common/beam_interpolation.hpp"
#include "common/checkpoint.hpp"
#include "common/node_loop.hpp"
#include "common/node_util.hpp"
#include "fem_node/beam.hpp"
#include "fem_node/integrator.hpp"
#include "fem_node/scene_beam.hpp"

namespace gleb::fem {

namespace {

const char* kNode = "fem_node";

/// fem_node on the node skeleton (common/node_loop.hpp; channels in node.hpp): CONTACT_LOAD in,
/// one FEM step per granted step, BEAM_MODEL and BEAM_STATE out.
class FemNode : public NodeLoop {
 public:
  FemNode(Bus* bus, const Scene& s)
      : NodeLoop(bus, s, {kNode, {kContactLoad}, true}),
        beam_(s),
        model_(beam_.model),
        loads_(beam_.loads) {
    IntegratorOptions opt;
    opt.rho_infinity = s.beam.rho_infinity;
    opt.modes = s.beam.modes;
    integ_ = MakeIntegrator(s.beam.implementation, opt);
    MakeModel();
    if (s.resume_step > 0)
      Restore();
    else if (!s.needs_dem())
      InitIntegrator(Eigen::VectorXd::Zero(model_.num_full_dof()));
  }

 private:
  void OnMessage(const BusMessage& m) override {
    if (m.channel == Ch(kContactLoad)) OnLoad(m);
  }

  void MakeModel() {
    bm_.step = 0;
    bm_.run_id = s_.run_id;
    bm_.implementation = s_.beam.implementation;
    bm_.interpolation = model_.timoshenko() ? kTimoshenkoInterdependentWPsi : kHermiteCubicWdWdx;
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

  /// Mechanical energy of the state (u, v) on the free DOFs, and the load work so far
  /// (beam_state_t). The same for every implementation: the model's M and K, not the
  /// integrator's internal (e.g. modal) variables.
  void SetEnergy(const Eigen::VectorXd& u, const Eigen::VectorXd& v, beam_state_t* b) const {
    b->kinetic_energy = beam_.Kinetic(v);
    b->potential_energy = beam_.Potential(u);
    b->load_work = load_work_;
  }

  void InitIntegrator(const Eigen::VectorXd& contact0) {
    initial_load_ = contact0;
    applied_prev_ = beam_.Applied(0.0);
    const Eigen::VectorXd f0 = beam_.External(0.0) + contact0;
    integ_->Init(model_.M(), model_.C(), model_.K(), s_.window, model_.ToFree(beam_.u0),
                 Eigen::VectorXd::Zero(model_.num_free_dof()), model_.ToFree(f0));
    FillCompliance();
    initialised_ = true;
    last_state_ = MakeState(0);
  }

  static void PutVec(ckpt::Writer& w, const std::string& name, const Eigen::VectorXd& v) {
    w.Put(name, v.data(), static_cast<size_t>(v.size()));
  }
  static Eigen::VectorXd GetVec(ckpt::Reader& r, const std::string& name) {
    std::vector<double> t;
    r.Vec(name, &t);
    return Eigen::Map<const Eigen::VectorXd>(t.data(), static_cast<Eigen::Index>(t.size()));
  }

  /// The checkpoint at the boundary before step k (docs/checkpoint.md): the integrator's
  /// history, the load work, and the contact loads already in for steps from k on that were
  /// computed before the boundary (load_lag 1: CONTACT_LOAD k-1).
  void Checkpoint(int64_t k) {
    ckpt::Writer w(s_, k, kNode);
    w.Str("implementation", s_.beam.implementation);
    PutVec(w, "initial_load", initial_load_);
    for (const Eigen::VectorXd* v : integ_->History()) PutVec(w, "history", *v);
    w.Scalar("load_work", load_work_);
    PutVec(w, "applied_prev", applied_prev_);
    std::vector<int64_t> steps;
    for (const auto& [step, f] : loads_in_)
      if (step < k) steps.push_back(step);
    w.Vec("loads_in.steps", steps);
    for (int64_t st : steps) PutVec(w, "loads_in", loads_in_.at(st));
    w.Commit();
    ckpt::Prune(s_, k, kNode);
  }

  void Restore() {
    ckpt::Reader r(s_, s_.resume_step, kNode);
    const std::string impl = r.Str("implementation");
    if (impl != s_.beam.implementation)
      throw std::runtime_error("checkpoint " + r.path() + ": written by FEM implementation '" +
                               impl + "', this run's is '" + s_.beam.implementation + "'");
    InitIntegrator(GetVec(r, "initial_load"));
    for (Eigen::VectorXd* v : integ_->History()) {
      Eigen::VectorXd x = GetVec(r, "history");
      if (x.size() != v->size())
        throw std::runtime_error("checkpoint " + r.path() + ": an integrator vector of " +
                                 std::to_string(x.size()) + " values, this run's has " +
                                 std::to_string(v->size()));
      *v = x;
    }
    load_work_ = r.Scalar<double>("load_work");
    applied_prev_ = GetVec(r, "applied_prev");
    std::vector<int64_t> steps;
    r.Vec("loads_in.steps", &steps);
    for (int64_t st : steps) loads_in_[st] = GetVec(r, "loads_in");
    r.Done();
    last_state_ = MakeState(s_.resume_step);
    Log("resumed from " + r.path() + " (t = " + std::to_string(s_.time(s_.resume_step)) + " s)");
  }

  void Predict(int64_t k, beam_state_t* b) const {
    // Free prediction of the state at t_{k+1}: the next step's load without contact.
    Eigen::VectorXd u, v;
    integ_->Predict(model_.ToFree(beam_.External(s_.time(k + 1))), &u, &v);
    const Eigen::VectorXd U = model_.ToFull(u), V = model_.ToFull(v);
    const int n = model_.num_nodes();
    b->num_pred = n;
    dofs::Split(U, n, &b->w_free, &b->theta_free);
    dofs::Split(V, n, &b->w_dot_free, &b->theta_dot_free);
  }

  std::shared_ptr<beam_state_t> MakeState(int64_t k) {
    auto b = std::make_shared<beam_state_t>();
    b->step = k;
    b->run_id = s_.run_id;
    const int n = model_.num_nodes();
    b->num_nodes = n;
    const Eigen::VectorXd U = model_.ToFull(integ_->u()), V = model_.ToFull(integ_->v());
    dofs::Split(U, n, &b->w, &b->theta);
    dofs::Split(V, n, &b->w_dot, &b->theta_dot);
    for (int i = 0; i < n; ++i) {
      if (!std::isfinite(b->w[i]) || !std::isfinite(b->w_dot[i]))
        throw std::runtime_error("blow-up: non-finite beam state at node " + std::to_string(i) +
                                 ", t = " + std::to_string(s_.time(k)) + " s");
    }
    SetEnergy(integ_->u(), integ_->v(), b.get());
    b->num_pred = 0;
    if (s_.scheme.fem_publishes_prediction) Predict(k, b.get());
    return b;
  }

  /// Before the run starts the beam's initial state (the geometry the DEM needs to place
  /// disks) goes out at once; the integrator is initialised when the DEM's load at t = 0 is in.
  void PublishInitial() {
    Publish(kBeamModel, bm_);
    if (initialised_) {
      Publish(kBeamState, *last_state_);
    } else {
      beam_state_t b;
      b.step = 0;
      b.run_id = s_.run_id;
      b.num_nodes = model_.num_nodes();
      dofs::Split(beam_.u0, b.num_nodes, &b.w, &b.theta);
      b.w_dot.assign(b.num_nodes, 0.0);
      b.theta_dot.assign(b.num_nodes, 0.0);
      SetEnergy(model_.ToFree(beam_.u0), Eigen::VectorXd::Zero(model_.num_free_dof()), &b);
      b.num_pred = 0;
      Publish(kBeamState, b);
    }
  }

  void OnHeader() override {
    if (started()) return;
    PublishInitial();
    if (initialised_) Status(node_status_t::READY, -1, "");
  }

  void OnLoad(const BusMessage& m) {
    const auto load = Decode<contact_load_t>(m);
    if (!load) return;
    const contact_load_t& l = *load;
    if (l.num_nodes != model_.num_nodes() || static_cast<int>(l.force.size()) != l.num_nodes)
      return Drop(m, "inconsistent array sizes (" + std::to_string(l.num_nodes) +
                         " nodes, the beam has " + std::to_string(model_.num_nodes()) + ")");
    if (l.step == -1) {
      if (!initialised_) {
        InitIntegrator(ToVec(l));
        PublishInitial();
        Status(node_status_t::READY, -1, "");
      }
      return;
    }
    if (l.step < NeededLoad(done_step() + 1)) return;  // a re-send already used
    if (l.step > NeededLoad(done_step() + 1) + 1) return Drop(m, "step from the future");
    loads_in_[l.step] = ToVec(l);
    TryStep();
  }

  Eigen::VectorXd ToVec(const contact_load_t& l) const {
    Eigen::VectorXd f;
    dofs::Interleave(l.force, l.moment, &f);
    for (int i = 0; i < l.num_nodes; ++i) {
      if (!std::isfinite(l.force[i]) || !std::isfinite(l.moment[i]))
        throw std::runtime_error("CONTACT_LOAD " + std::to_string(l.step) +
                                 " carries a non-finite load at node " + std::to_string(i));
    }
    return f;
  }

  /// The CONTACT_LOAD that STEP s applies (coupling_scheme.hpp: load_lag).
  int64_t NeededLoad(int64_t s) const { return s - s_.scheme.load_lag; }

  void OnStep(const step_cmd_t& c) override {
    if (!initialised_) throw std::runtime_error("STEP before the initial contact load arrived");
    if (!AdmitStep(c)) return;
    // Before its first step the node has no cached reply: the DEM may have missed state 0.
    if (c.attempt > 0 && done_step() < first_step()) Publish(kBeamState, *last_state_);
    TryStep();
  }

  /// Computes every step the grant allows whose CONTACT_LOAD is in (docs/protocol.md).
  void TryStep() {
    while (MayCompute(done_step() + 1)) {
      const int64_t s = done_step() + 1, need = NeededLoad(s);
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
      if (ckpt::IsCheckpointStep(s_, s) && s != s_.resume_step) Checkpoint(s);
      Advance(s, need, fc);
    }
  }

  void Advance(int64_t s, int64_t need, const Eigen::VectorXd& fc) {
    const Eigen::VectorXd u_before = integ_->u();
    const Eigen::VectorXd loads = model_.LoadVector(loads_, s_.time(s + 1));
    integ_->Step(model_.ToFree(beam_.gravity + loads + fc));  // beam_.External(t_s+1) + fc
    // Work of the applied loads over the window (trapezoidal: exact for the average-acceleration
    // rule's energy balance, second order otherwise); the window's start load is the last end's.
    const Eigen::VectorXd applied = model_.ToFree(loads);
    load_work_ += 0.5 * (applied_prev_ + applied).dot(integ_->u() - u_before);
    applied_prev_ = applied;
    StepDone(s);
    loads_in_.erase(loads_in_.begin(), loads_in_.upper_bound(need));
    last_state_ = MakeState(s + 1);
    Reply(kBeamState, *last_state_);
  }

  SceneBeam beam_;
  const BeamModel& model_;
  const std::vector<Load>& loads_;
  std::unique_ptr<TimeIntegrator> integ_;
  Eigen::VectorXd initial_load_;
  double load_work_ = 0;          ///< J, work of the scene's beam loads since t = 0
  Eigen::VectorXd applied_prev_;  ///< beam_.Applied() at the end of the last step
  bool initialised_ = false;
  beam_model_t bm_;
  std::shared_ptr<beam_state_t> last_state_;
  std::map<int64_t, Eigen::VectorXd> loads_in_;
};

}  // namespace

int RunFemNode(Bus* bus, const Scene& scene) {
  FemNode n(bus, scene);
  return n.Run();
}

}  // namespace gleb::fem
