#include "launch/implicit.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>

#include "common/checkpoint.hpp"
#include "common/h5.hpp"
#include "common/node_util.hpp"
#include "common/stop_signal.hpp"
#include "dem_node/dem.hpp"
#include "dem_node/energy_guard.hpp"
#include "fem_node/integrator.hpp"
#include "fem_node/scene_beam.hpp"

namespace gleb {

namespace {

/// IQN-ILS keeps at most this many columns (the oldest go first): the least-squares problem
/// costs O(rows x columns) per iteration through the cached Gram matrix.
constexpr int kMaxColumns = 50;
/// A column whose pivot in the Gram matrix (its squared distance from the span of the newer
/// columns) is below this fraction of its squared norm is dropped: about 1e-5 in angle, where
/// the normal equations still carry about 5 of their 16 digits.
constexpr double kFilter = 1e-10;

std::string Sci(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3e", v);
  return b;
}

/// What to change when a window does not converge, naming only what the scene does not use.
std::string Advice(const Scene::Implicit& im) {
  std::string a = "raise coupling.max_iterations (" + std::to_string(im.max_iterations) + ")";
  if (im.acceleration != "iqn-ils") a += ", set coupling.acceleration = \"iqn-ils\"";
  if (im.tolerance < 1e-4) a += ", loosen coupling.tolerance";
  return a +
         ", or shorten coupling.window (the stiff validation disk converges up to 20 DEM "
         "steps per window: docs/coupling.md, \"Implicit windows\")";
}

}  // namespace

FixedPointAcceleration::FixedPointAcceleration(std::string kind, double relaxation, int reuse,
                                               Eigen::VectorXd weights)
    : kind_(std::move(kind)), relaxation_(relaxation), reuse_(reuse), w_(std::move(weights)) {
  if (kind_ != "constant" && kind_ != "aitken" && kind_ != "iqn-ils")
    throw std::invalid_argument("acceleration '" + kind_ +
                                "': allowed \"iqn-ils\", \"aitken\", \"constant\"");
}

void FixedPointAcceleration::BeginWindow() { iteration_ = 0; }

void FixedPointAcceleration::DropColumn(int k) {
  dr_.erase(dr_.begin() + k);
  dh_.erase(dh_.begin() + k);
  const int c = static_cast<int>(dr_.size());
  Eigen::MatrixXd g(c, c);
  for (int i = 0, ii = 0; i <= c; ++i) {
    if (i == k) continue;
    for (int j = 0, jj = 0; j <= c; ++j) {
      if (j == k) continue;
      g(ii, jj++) = gram_(i, j);
    }
    ++ii;
  }
  gram_ = std::move(g);
  // Whose column it was: the earlier windows' groups (oldest first), then this window's.
  int at = 0;
  for (int& n : window_columns_) {
    if (k < at + n) {
      --n;
      return;
    }
    at += n;
  }
  --this_window_;
}

void FixedPointAcceleration::AddColumn(Eigen::VectorXd dr, Eigen::VectorXd dh) {
  if (static_cast<int>(dr_.size()) >= kMaxColumns) DropColumn(0);
  const int c = static_cast<int>(dr_.size());
  gram_.conservativeResize(c + 1, c + 1);
  for (int i = 0; i < c; ++i) gram_(i, c) = gram_(c, i) = dr_[i].dot(dr);
  gram_(c, c) = dr.squaredNorm();
  dr_.push_back(std::move(dr));
  dh_.push_back(std::move(dh));
  ++this_window_;
}

Eigen::VectorXd FixedPointAcceleration::Next(const Eigen::VectorXd& x, const Eigen::VectorXd& h) {
  const Eigen::VectorXd r = w_.cwiseProduct(h - x), hs = w_.cwiseProduct(h);
  const bool first = iteration_++ == 0;
  if (kind_ == "constant") return x + relaxation_ * (h - x);
  if (kind_ == "aitken") {
    if (first) {
      omega_ = relaxation_;
    } else {
      const Eigen::VectorXd d = r - r_prev_;
      const double dd = d.squaredNorm();
      if (dd > 0) omega_ = -omega_ * r_prev_.dot(d) / dd;
    }
    r_prev_ = r;
    return x + omega_ * (h - x);
  }
  // IQN-ILS: min |V a + r| over the columns V of residual differences, x' = H(x) + W a with
  // W the differences of H's values (both scaled).
  if (!first) AddColumn(r - r_prev_, hs - h_prev_);
  r_prev_ = r;
  h_prev_ = hs;
  const int c = static_cast<int>(dr_.size());
  if (c == 0) return x + relaxation_ * (h - x);
  // Cholesky of the Gram matrix, newest column first; a column nearly in the span of the
  // newer ones is dropped for good.
  std::vector<int> keep, drop;
  Eigen::MatrixXd L = Eigen::MatrixXd::Zero(c, c);
  for (int i = c - 1; i >= 0; --i) {
    const int m = static_cast<int>(keep.size());
    Eigen::VectorXd l(m);
    for (int a = 0; a < m; ++a) {
      double v = gram_(keep[a], i);
      for (int b = 0; b < a; ++b) v -= L(a, b) * l(b);
      l(a) = v / L(a, a);
    }
    const double d = gram_(i, i) - l.squaredNorm();
    if (!(gram_(i, i) > 0) || d <= kFilter * gram_(i, i)) {
      drop.push_back(i);
      continue;
    }
    L.row(m).head(m) = l.transpose();
    L(m, m) = std::sqrt(d);
    keep.push_back(i);
  }
  const int m = static_cast<int>(keep.size());
  Eigen::VectorXd b(m), alpha(m);
  for (int a = 0; a < m; ++a) b(a) = -dr_[keep[a]].dot(r);
  const auto Lm = L.topLeftCorner(m, m).triangularView<Eigen::Lower>();
  alpha = Lm.solve(b);
  alpha = Lm.transpose().solve(alpha);
  Eigen::VectorXd next = hs;
  for (int a = 0; a < m; ++a) next += alpha(a) * dh_[keep[a]];
  std::sort(drop.rbegin(), drop.rend());  // the highest index first: the others stay put
  for (int k : drop) DropColumn(k);
  return next.cwiseQuotient(w_);
}

void FixedPointAcceleration::EndWindow(const Eigen::VectorXd& x, const Eigen::VectorXd& h) {
  if (kind_ != "iqn-ils") return;
  if (iteration_ > 0) AddColumn(w_.cwiseProduct(h - x) - r_prev_, w_.cwiseProduct(h) - h_prev_);
  window_columns_.push_back(this_window_);
  this_window_ = 0;
  while (static_cast<int>(window_columns_.size()) > reuse_) {
    const int n = window_columns_.front();
    window_columns_.pop_front();
    dr_.erase(dr_.begin(), dr_.begin() + n);
    dh_.erase(dh_.begin(), dh_.begin() + n);
    const int c = static_cast<int>(dr_.size());
    gram_ = gram_.bottomRightCorner(c, c).eval();
  }
}

namespace {

/// The beam's side: the scene's beam stepped at dem.dt with the DEM's load of each step.
class BeamSide {
 public:
  explicit BeamSide(const Scene& s) : s_(s), beam_(s) {
    fem::IntegratorOptions o;
    o.rho_infinity = s.beam.rho_infinity;
    o.modes = s.beam.modes;
    integ_ = fem::MakeIntegrator(s.beam.implementation, o);
  }
  const fem::BeamModel& model() const { return beam_.model; }
  dem::BeamGeometry Geometry() const {
    dem::BeamGeometry g;  // as fem_node's BEAM_MODEL lays it out
    for (int i = 0; i < model().num_nodes(); ++i) g.x.push_back(model().node_x(i));
    g.half_thickness = 0.5 * s_.beam.thickness;
    return g;
  }
  dem::BeamKinematics Initial() const {
    return {beam_.u0, Eigen::VectorXd::Zero(model().num_full_dof())};
  }
  void Init(const Eigen::VectorXd& contact0) {
    const auto& m = model();
    applied_prev_ = beam_.Applied(0.0);
    integ_->Init(m.M(), m.C(), m.K(), s_.dem.dt, m.ToFree(beam_.u0),
                 Eigen::VectorXd::Zero(m.num_free_dof()), m.ToFree(beam_.External(0.0) + contact0));
  }
  /// The step's compliance G = du_{j}/df_{j} on full DOFs and dv/du (empty and 0 for an
  /// explicit integrator), after Init.
  Eigen::MatrixXd FullCompliance() const {
    const Eigen::MatrixXd& G = integ_->Compliance();
    if (G.size() == 0) return G;
    const auto& fd = model().free_dofs();
    const int n = model().num_full_dof();
    Eigen::MatrixXd full = Eigen::MatrixXd::Zero(n, n);
    for (size_t i = 0; i < fd.size(); ++i)
      for (size_t j = 0; j < fd.size(); ++j) full(fd[i], fd[j]) = G(i, j);
    return full;
  }
  double VelocityFactor() const { return integ_->VelocityFactor(); }
  void Save() {
    saved_.clear();
    for (const Eigen::VectorXd* v : integ_->History()) saved_.push_back(*v);
    saved_.push_back(applied_prev_);
    saved_work_ = load_work_;
  }
  void Restore() {
    auto h = integ_->History();
    for (size_t i = 0; i < h.size(); ++i) *h[i] = saved_[i];
    applied_prev_ = saved_.back();
    load_work_ = saved_work_;
  }
  /// The beam's kinetic and potential energy (gravity as potential) and the work of the
  /// scene's loads since t = 0 (J), as fem_node reports them for the energy guard.
  double Kinetic() const { return beam_.Kinetic(integ_->v()); }
  double Potential() const { return beam_.Potential(integ_->u()); }
  double LoadWork() const { return load_work_; }
  /// The window from t_s: n steps, step j with the load f.segment(j dofs, dofs); the beam at the
  /// end of each into *path.
  void Run(double t_s, const Eigen::VectorXd& f, std::vector<dem::BeamKinematics>* path) {
    const auto& m = model();
    const int nd = m.num_full_dof(), n = s_.substeps;
    path->resize(n);
    for (int j = 0; j < n; ++j) {
      const double t = t_s + (j + 1) * s_.dem.dt;
      const Eigen::VectorXd u_before = integ_->u(), applied = beam_.Applied(t);
      integ_->Step(m.ToFree(beam_.External(t) + f.segment(j * nd, nd)));
      // The loads' work over the step, trapezoidal as fem_node's.
      load_work_ += 0.5 * (applied_prev_ + applied).dot(integ_->u() - u_before);
      applied_prev_ = applied;
      (*path)[j].u = m.ToFull(integ_->u());
      (*path)[j].v = m.ToFull(integ_->v());
    }
    for (int i = 0; i < nd; ++i)
      if (!std::isfinite(path->back().u[i]) || !std::isfinite(path->back().v[i]))
        throw std::runtime_error("blow-up: non-finite beam state at DOF " + std::to_string(i) +
                                 ", t = " + std::to_string(t_s + n * s_.dem.dt) + " s");
  }

 private:
  const Scene& s_;
  fem::SceneBeam beam_;
  std::unique_ptr<fem::TimeIntegrator> integ_;
  std::vector<Eigen::VectorXd> saved_;
  Eigen::VectorXd applied_prev_;
  double load_work_ = 0, saved_work_ = 0;
};

/// The rows docs/hdf5_layout.md lists for gleb_implicit files.
class Output {
 public:
  Output(const Scene& s, const dem::DemSystem& d, const dem::BeamGeometry& g)
      : s_(s),
        partial_(PartialOutputPath(s.output_file)),
        file_(h5::File::Create(partial_)),
        beam_w_(Open("/beam/w", g.num_nodes(), "m")),
        beam_theta_(Open("/beam/theta", g.num_nodes(), "rad")),
        beam_wdot_(Open("/beam/w_dot", g.num_nodes(), "m/s")),
        beam_t_(Open("/beam/time", 0, "s")),
        beam_k_(Open("/beam/step", 0, "")),
        dem_t_(Open("/dem/time", 0, "s")),
        dem_k_(Open("/dem/step", 0, "")),
        dem_x_(Open("/dem/x", d.num_disks(), "m")),
        dem_y_(Open("/dem/y", d.num_disks(), "m")),
        dem_phi_(Open("/dem/phi", d.num_disks(), "rad")),
        iterations_(Open("/implicit/iterations", 0, "")),
        ev_t_(Open("/events/time", 0, "s")),
        ev_kind_(Open("/events/kind", 0, "1 lift-off, 2 touch-down")),
        ev_disk_(Open("/events/disk", 0, "disk index")) {
    const hid_t f = file_.id();
    h5::WriteAttr(f, "/", "run_id", s.run_id);
    h5::WriteAttr(f, "/", "scene_text", s.text);
    h5::WriteAttr(f, "/", "scene_path", s.path);
    h5::WriteAttr(f, "/", "scene_hash", s.hash);
    h5::WriteAttr(f, "/", "version", std::string(kVersion));
    h5::WriteAttr(f, "/", "writer", std::string("gleb_implicit"));
    h5::WriteAttr(f, "/", "coupling_scheme", std::string(s.scheme.name));
    h5::WriteAttr(f, "/", "acceleration", s.implicit.acceleration);
    h5::WriteAttr(f, "/", "window", s.window);
    h5::WriteAttr(f, "/", "output_interval", s.output_interval);
    h5::WriteAttr(f, "/", "disk_interval", s.disk_interval);
    h5::WriteAttr(f, "/", "complete", 0.0);
    h5::WriteVector(f, "/beam/x", g.x);
    std::vector<double> r, m;
    for (int i = 0; i < d.num_disks(); ++i) r.push_back(d.radius(i)), m.push_back(d.mass(i));
    h5::WriteVector(f, "/dem/radius", r);
    h5::WriteVector(f, "/dem/mass", m);
  }

  void Beam(int64_t k, const dem::BeamKinematics& b) {
    const int nn = static_cast<int>(b.u.size() / 2);
    std::vector<double> w(nn), th(nn), wd(nn);
    for (int i = 0; i < nn; ++i) w[i] = b.u[2 * i], th[i] = b.u[2 * i + 1], wd[i] = b.v[2 * i];
    beam_w_.Append(w.data());
    beam_theta_.Append(th.data());
    beam_wdot_.Append(wd.data());
    const double t = s_.time(k), kk = static_cast<double>(k);
    beam_t_.Append(&t);
    beam_k_.Append(&kk);
  }
  void Disks(int64_t k, const dem::DemSystem& d) {
    const double t = s_.time(k), kk = static_cast<double>(k);
    dem_t_.Append(&t);
    dem_k_.Append(&kk);
    dem_x_.Append(d.x().data());
    dem_y_.Append(d.y().data());
    dem_phi_.Append(d.phi().data());
  }
  /// The accepted iteration's lift-offs and touch-downs.
  void Events(const std::vector<dem::ContactEvent>& ev) {
    for (const auto& e : ev) {
      const double k = e.kind, d = e.disk;
      ev_t_.Append(&e.time);
      ev_kind_.Append(&k);
      ev_disk_.Append(&d);
      if (e.kind == 1 && first_liftoff_ < 0) first_liftoff_ = e.time;
    }
  }
  void Iterations(int it) {
    const double v = it;
    iterations_.Append(&v);
  }
  /// Marks the file complete and gives it its name.
  void Finish(const ImplicitStats& st) {
    const hid_t f = file_.id();
    H5Adelete(f, "complete");
    h5::WriteAttr(f, "/", "complete", 1.0);
    h5::WriteAttr(f, "/implicit", "mean_iterations",
                  static_cast<double>(st.iterations) / static_cast<double>(st.windows));
    h5::WriteAttr(f, "/implicit", "most_iterations", static_cast<double>(st.most_iterations));
    h5::WriteAttr(f, "/implicit", "worst_residual", st.worst_residual);
    if (first_liftoff_ >= 0) h5::WriteAttr(f, "/", "first_liftoff_time", first_liftoff_);
    file_.Close();
    std::filesystem::rename(partial_, s_.output_file);
  }

 private:
  h5::Series Open(const std::string& path, int width, const std::string& units) {
    h5::MakeGroups(file_.id(), path.substr(0, path.rfind('/')));
    return h5::Series(file_.id(), path, width, units);
  }
  const Scene& s_;
  std::string partial_;
  h5::File file_;
  h5::Series beam_w_, beam_theta_, beam_wdot_, beam_t_, beam_k_;
  h5::Series dem_t_, dem_k_, dem_x_, dem_y_, dem_phi_, iterations_, ev_t_, ev_kind_, ev_disk_;
  double first_liftoff_ = -1;
};

}  // namespace

ImplicitStats RunImplicit(const Scene& s, bool progress) {
  if (!s.scheme.implicit_window)
    throw std::invalid_argument(s.path + ": coupling.scheme = \"" + std::string(s.scheme.name) +
                                "\": gleb_implicit runs only coupling.scheme = \"implicit\"");
  if (!s.needs_fem() || !s.needs_dem())
    throw std::invalid_argument(s.path +
                                ": coupling.scheme = \"implicit\" couples a beam and disks; "
                                "the scene needs both [beam] and [dem]");
  BeamSide beam(s);
  const dem::BeamGeometry geometry = beam.Geometry();
  dem::DemSystem dem(s, geometry);
  const dem::BeamKinematics beam0 = beam.Initial();
  dem.PlaceInitial(beam0);
  const Eigen::VectorXd contact0 = dem.CurrentLoad(beam0);
  beam.Init(contact0);
  // With a step compliance the DEM solves each step's contact against it, about the iterate
  // (docs/coupling.md, "Implicit windows"): the same fixed point, far fewer iterations.
  const Eigen::MatrixXd G = beam.FullCompliance();
  const double cv = beam.VelocityFactor();
  const bool compliant = G.size() > 0;
  if (compliant) dem.SetCompliance(G, cv);
  // (dem.dt above the stable step: refused by the DemSystem's constructor, as in dem_node.)

  const int n = s.substeps, nd = geometry.num_nodes() * 2;
  const int64_t rows = static_cast<int64_t>(n) * nd;
  // Moments weighed as forces at an element's length: the loads' norm in N.
  Eigen::VectorXd weights(rows);
  const double l = s.beam.length / s.beam.elements;
  for (int64_t i = 0; i < rows; ++i) weights[i] = i % 2 ? 1.0 / l : 1.0;
  // Below this the loads count as zero: 1e-9 of the disks' weight in every step.
  double weight = 0;
  for (int i = 0; i < dem.num_disks(); ++i) weight += dem.mass(i) * std::max(s.gravity, 1.0);
  const double floor = 1e-9 * weight * std::sqrt(static_cast<double>(n));
  const Scene::Implicit& im = s.implicit;
  FixedPointAcceleration acc(im.acceleration, im.relaxation, im.reuse, weights);

  std::unique_ptr<Output> out;
  if (s.output) out = std::make_unique<Output>(s, dem, geometry);
  if (out) {
    out->Beam(0, beam0);
    out->Disks(0, dem);
  }
  Eigen::VectorXd last = contact0;  // the load of the last step: the next window's first guess
  std::vector<dem::BeamKinematics> path;
  std::vector<dem::ContactEvent> events;
  dem::BeamWindow bw;
  ImplicitStats st;
  dem::EnergyGuard guard;  // as dem_node's (docs/coupling.md, "Energy guard")
  double max_overlap = 0;
  const auto t0 = std::chrono::steady_clock::now();
  int64_t next_report = s.num_steps / 10;
  for (int64_t k = 0; k < s.num_steps; ++k) {
    if (StopSignal() != 0)
      throw std::runtime_error("stopped by signal " + std::to_string(StopSignal()) + " at window " +
                               std::to_string(k) + " (t = " + Sci(s.time(k)) + " s); " +
                               s.output_file + " is not written");
    const double t_s = s.time(k);
    if (s.energy_guard) {  // the beam and the disks at t_s, before the window
      if (!guard.started()) guard.Start(dem::WeightsOf(dem, s.gravity));
      dem::EnergySample e;
      e.t = t_s;
      e.beam_kinetic = beam.Kinetic();
      e.beam_potential = beam.Potential();
      e.load_work = beam.LoadWork() + dem.drive_work();
      e.disk_kinetic = dem.KineticEnergy();
      for (int i = 0; i < dem.num_disks(); ++i)
        e.disk_potential += dem.mass(i) * s.gravity * dem.y()[i];
      e.max_overlap = max_overlap;
      guard.Check(e, s.beam.implementation, s.scheme.name);
    }
    ckpt::Writer w(ckpt::InMemory{}, s, k, "dem_node");
    dem.Save(w);
    const std::vector<char> saved = w.Release();
    beam.Save();
    Eigen::VectorXd x = last.replicate(n, 1), h(rows);
    acc.BeginWindow();
    double res = 0;
    int it = 1;
    for (;; ++it) {
      if (it > 1) {
        ckpt::Reader r(ckpt::InMemory{}, s, k, "dem_node", saved);
        dem.Load(r);
        r.Done();
        beam.Restore();
      }
      beam.Run(t_s, x, &path);
      bw.path = path;
      bw.compliant = compliant;
      if (compliant)  // the beam of step j without its own load: the DEM solves for that
        for (int j = 0; j < n; ++j) {
          const Eigen::VectorXd d = G * x.segment(j * nd, nd);
          bw.path[j].u -= d;
          bw.path[j].v -= cv * d;
        }
      const dem::WindowResult wr = dem.Window(t_s, bw);
      events = dem.TakeEvents();  // the last iteration's are the window's
      max_overlap = wr.max_overlap;
      for (int j = 0; j < n; ++j) h.segment(j * nd, nd) = wr.step_loads[j];
      const double hn = weights.cwiseProduct(h).norm();
      const double rn = weights.cwiseProduct(h - x).norm();
      res = rn / std::max(hn, floor);
      if (rn <= im.tolerance * std::max(hn, floor)) break;
      if (it >= im.max_iterations)
        throw std::runtime_error(
            "implicit coupling did not converge in window " + std::to_string(k) + " (t = " +
            Sci(t_s) + " s): relative residual of the step loads " + Sci(res) + " after " +
            std::to_string(it) + " iterations (coupling.tolerance = " + Sci(im.tolerance) +
            ", coupling.acceleration = \"" + im.acceleration + "\"); " + Advice(im));
      x = acc.Next(x, h);
    }
    acc.EndWindow(x, h);
    last = h.segment((n - 1) * nd, nd);
    ++st.windows;
    st.iterations += it;
    st.most_iterations = std::max(st.most_iterations, it);
    st.worst_residual = std::max(st.worst_residual, res);
    if (out) {
      out->Iterations(it);
      out->Events(events);
      if (IsRecordStep(s, k + 1)) out->Beam(k + 1, path.back());
      if (s.IsDiskRecordStep(k + 1)) out->Disks(k + 1, dem);
    }
    if (progress && k + 1 >= next_report && k + 1 < s.num_steps) {
      const double wall =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::fprintf(stderr,
                   "[gleb_implicit] t = %.4g s of %.4g (%lld%%), %.1f s wall, %.2f iterations "
                   "per window (most %d)\n",
                   s.time(k + 1), s.duration, static_cast<long long>(100 * (k + 1) / s.num_steps),
                   wall, static_cast<double>(st.iterations) / static_cast<double>(st.windows),
                   st.most_iterations);
      next_report += std::max<int64_t>(1, s.num_steps / 10);
    }
  }
  if (guard.active()) st.energy_worst = guard.worst(), st.energy_worst_time = guard.worst_time();
  if (out) out->Finish(st);
  return st;
}

}  // namespace gleb
