#include "dem_node/dem.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "common/drive.hpp"
#include "dem_node/compliant_contact_solver.hpp"
#include "dem_node/dem_work.hpp"
#include "dem_node/integrator.hpp"
#include "dem_node/integrator_stability.hpp"
#include "dem_node/material.hpp"
#include "dem_node/pair_kernel.hpp"
#include "dem_node/placement.hpp"

namespace gleb::dem {

namespace {

std::string Num(double v) {
  std::ostringstream o;
  o.precision(9);
  o << v;
  return o.str();
}
std::string Where(int disk, double t) {
  return "disk " + std::to_string(disk) + " at t = " + Num(t) + " s";
}

}  // namespace

/// One model combination of the registry (contact_registry.hpp), resolved once at setup: the
/// disk–disk pair loop, the wall loop, the beam's contact kernels and laws, the rolling law.
struct DemSystem::Kernel {
  PairRangeFn range = nullptr, range_uniform = nullptr;
  BeamRangeFn beam = nullptr, beam_contiguous = nullptr;
  BeamLaneFn beam_lane = nullptr;
  void (*walls)(DemSystem&, double t, int b, int e) = nullptr;
  NormalOut (*normal)(const PairConst&, const ModelConst&, double, double) = nullptr;
  double (*tangential)(const PairConst&, const ModelConst&, const NormalOut&, double, double,
                       double, double*) = nullptr;
  double (*max_overlap)(const PairConst&) = nullptr;
  bool roll = false;                  ///< the rolling law uses sum |Fn| per disk (fn_sum_)
  int angle_pass = kPlain;            ///< the corrector's pass kind for the angle (kRollPass + law)
  RollingTorqueFn rolling = nullptr;  ///< the rolling law on the torques (outside the corrector)

  /// Rigid walls at x = 0, x = L and a floor, with the beam's material (SPEC §2), for disks
  /// [b, e). Only the disks near each wall at the last neighbour-list build are visited
  /// (wall_cand_, increasing); the force on each goes to wall_force_ (Tally sums them).
  template <class N, class T, class Rl>
  static void Walls(DemSystem& s, double t, int b, int e) {
    const DemSpec& d = s.scene_.dem;
    if (!d.wall_left && !d.wall_right && !d.has_floor) return;
    const double L = s.scene_.domain_width(), dt = s.h_, vs = s.gear_ ? 1.0 / s.h_ : 1.0;
    double* wf = s.wall_force_.data();  // per disk and wall: fx, fy (on the disk)
    for (int wi = 0; wi < 3; ++wi) {
      const std::vector<int>& wc = s.wall_cand_[wi];
      const auto lo = std::lower_bound(wc.begin(), wc.end(), b);
      const auto hi = std::lower_bound(lo, wc.end(), e);
      for (auto it = lo; it != hi; ++it) {
        const int i = *it;
        const double x = s.q_[0][0][i], y = s.q_[1][0][i], r = s.r_[i];
        double xi, nx, ny;
        if (wi == 0) {
          xi = r - x, nx = 1, ny = 0;
        } else if (wi == 1) {
          xi = r - (L - x), nx = -1, ny = 0;
        } else {
          xi = r - (y - d.floor_y), nx = 0, ny = 1;
        }
        double& hist = s.wall_hist_[wi][i];
        if (xi <= 0) {
          hist = 0;  // a contact that ended drops its history
          wf[6 * i + 2 * wi] = wf[6 * i + 2 * wi + 1] = 0;
          continue;
        }
        if (xi > d.max_overlap_fraction * r)
          throw std::runtime_error("blow-up: " + Where(s.disk_[i], t) + " overlaps a wall by " +
                                   Num(xi) + " m");
        const double vx = s.q_[0][1][i] * vs, vy = s.q_[1][1][i] * vs, w = s.q_[2][1][i] * vs;
        const double xi_dot = -(vx * nx + vy * ny);
        const double vt = (-vx * ny + vy * nx) - w * r;
        // The walls are of the beam's material: the disk–beam constants (Material, once).
        const PairConst pc{s.beam_k0_[i], r, s.m_[i], s.beam_eog_[i]};
        const NormalOut no = N::Eval(pc, s.mc_, xi, xi_dot);
        const double ft = T::Eval(pc, s.mc_, no, xi, vt, dt, &hist);
        const double fx = no.fn * nx - ft * ny, fy = no.fn * ny + ft * nx;
        s.f_[0][i] += fx;
        s.f_[1][i] += fy;
        s.f_[2][i] -= r * ft;
        if constexpr (Rl::kNeedsNormalSum) s.fn_sum_[i] += std::fabs(no.fn);
        wf[6 * i + 2 * wi] = fx;
        wf[6 * i + 2 * wi + 1] = fy;
      }
    }
  }

  template <class N, class T, class Rl>
  static std::unique_ptr<Kernel> Make() {
    const ContactChoice c{kIndexOf<NormalLaws, N>, kIndexOf<TangentialLaws, T>,
                          kIndexOf<RollingLaws, Rl>};
    auto k = std::make_unique<Kernel>();
    k->range = SelectPairRange(c, false);
    k->range_uniform = SelectPairRange(c, true);
    k->beam = SelectBeamRange(c, false);
    k->beam_contiguous = SelectBeamRange(c, true);
    k->beam_lane = SelectBeamLane(c);
    k->walls = &Walls<N, T, Rl>;
    k->normal = &N::Eval;
    k->tangential = &T::Eval;
    k->max_overlap = &N::MaxOverlap;
    k->roll = Rl::kNeedsNormalSum;
    k->angle_pass = kRollPass + c.rolling;
    k->rolling = SelectRollingTorque(c.rolling);
    return k;
  }
  /// The scene's laws by keyword; an unknown one is an error listing the registered ones
  /// (std::invalid_argument; ParseScene already refuses them).
  static std::unique_ptr<Kernel> Resolve(const DemSpec& d) {
    return WithLaws(ResolveContact(d.normal_law, d.tangential, d.rolling),
                    []<class N, class T, class Rl>() { return Make<N, T, Rl>(); });
  }
};

DemSystem::~DemSystem() = default;

void DemSystem::BeamCandidates::Assign(int slots) {
  points.resize(slots);
  for (auto* v : {&idx, &el, &fb, &on}) v->assign(slots, 0);
  for (auto* v :
       {&s, &d2, &dx, &dy, &w, &fx, &fy, &ft, &fn, &xi, &nx, &ny, &ld[0], &ld[1], &ld[2], &ld[3]})
    v->assign(slots, 0.0);
}

BeamGeometry UniformBeamGeometry(const Scene& s) {
  BeamGeometry g;
  for (int i = 0; i <= s.beam.elements; ++i) g.x.push_back(s.beam.length * i / s.beam.elements);
  g.half_thickness = s.beam.thickness / 2;
  return g;
}

DemSystem::DemSystem(const Scene& scene, BeamGeometry beam)
    : scene_(scene),
      beam_(std::move(beam)),
      sched_(static_cast<int>(scene.dem.disks.size()), scene.dem.threads),
      h_(scene.dem.dt),
      gear_(scene.dem.integrator == "gear5"),
      g_(scene.gravity),
      g_step_(scene.gravity) {
  if (scene.has_beam && scene.beam.support()) {
    support_ = *scene.beam.support();
    g_step_ = g_ + DriveValue(*support_, 0.0);  // the first forces, at t = 0
  }
  const DemSpec& d = scene.dem;
  n_ = static_cast<int>(d.disks.size());
  mc_.zeta = ZetaFromRestitution(d.restitution);
  mc_.mu = d.friction;
  mc_.mu_r = d.rolling_friction;  // (a law ignores the constants it does not use)
  mc_.attraction = d.allow_attraction;
  mc_.tc = d.contact_time;
  mc_.ln_e = std::log(d.restitution);
  mc_.kt_ratio = d.kt_ratio;
  kernel_ = Kernel::Resolve(d);
  work_ = std::make_unique<Work[]>(sched_.threads());
  SetDiskConstants();
  SetInitialState();
  MaybeRebuild();
  dt_stable_ = StableStepEstimate();
  if (h_ > dt_stable_ && !d.allow_unstable_dt)
    throw std::runtime_error("dem.dt = " + Num(h_) + " s exceeds the stable step " +
                             Num(dt_stable_) + " s (" +
                             std::string(gear_ ? "gear5" : "velocity-verlet") +
                             ": 1/20 of the shortest contact period, and stable on the damped "
                             "modes of a packing, at 1 % overlap: docs/dem_step.md); lower it, "
                             "or set dem.allow_unstable_dt = true");
}

void DemSystem::SetDiskConstants() {
  const DemSpec& d = scene_.dem;
  // Per-disk constants in the disks' slots; the gap slots copy disk 0 (never used) but for
  // zero mass and inverse mass (a padded corrector pass leaves them at rest, PaddedEnd).
  for (auto* v : {&r_, &m_, &im_, &iI_, &thick_, &a_, &b_}) v->assign(slots(), 1.0);
  double rmin = std::numeric_limits<double>::infinity();
  for (int k = 0; k < slots() && n_ > 0; ++k) {
    const auto& s = d.disks[disk_[k] >= 0 ? disk_[k] : 0];
    r_[k] = s.radius;
    const double m = s.density * M_PI * s.radius * s.radius * s.thickness;  // SPEC §1
    m_[k] = m;
    im_[k] = 1.0 / m;
    iI_[k] = 2.0 / (m * s.radius * s.radius);  // I = m R^2 / 2
    thick_[k] = s.thickness;
    const Material mk = Material::Of(s.youngs_modulus, s.poisson_ratio);
    a_[k] = mk.a, b_[k] = mk.b;
    rmin = std::min(rmin, s.radius);
    if (disk_[k] < 0) m_[k] = im_[k] = 0;
  }
  skin_ = d.skin > 0 ? d.skin : 0.3 * rmin;
  // Every disk alike (the paper's monodisperse layers): one set of pair constants for all
  // pairs, no per-pair arrays to stream through in the contact loop.
  uniform_ = true;
  for (int k = 1; k < slots() && uniform_; ++k)
    uniform_ = disk_[k] < 0 || (r_[k] == r_[0] && m_[k] == m_[0] && thick_[k] == thick_[0] &&
                                a_[k] == a_[0] && b_[k] == b_[0]);
  if (uniform_ && n_ > 0) uniform_pc_ = PairConstants(0, 0);
  // The beam's material, also the walls' and the floor's (dem.walls' own without a beam).
  const auto [wall_e, wall_nu] = scene_.wall_material();
  const Material beam_mat = Material::Of(wall_e, wall_nu);
  for (int i = 0; i < slots(); ++i) {  // disk–beam: R* = R_disk, m* = the disk's mass
    beam_k0_.push_back(ContactK0(thick_[i], a_[i], beam_mat.a));
    beam_eog_.push_back(EOverG(Material{a_[i], b_[i]}, beam_mat));
    beam_max_overlap_.push_back(
        kernel_->max_overlap(PairConst{beam_k0_[i], r_[i], m_[i], beam_eog_[i]}));
  }
}

void DemSystem::SetInitialState() {
  for (auto& dof : q_)
    for (auto& v : dof) v.assign(slots(), 0.0);
  for (auto& v : f_) v.assign(slots(), 0.0);
  fn_sum_.assign(slots(), 0.0);
  for (auto& v : wall_hist_) v.assign(slots(), 0.0);
  beam_hist_.assign(slots(), 0.0);
  in_contact_.assign(slots(), 0);
  beam_touch_.assign(slots(), 0);
  bc_.Assign(slots());
  for (int k = 0; k < n_; ++k) {
    const auto& s = scene_.dem.disks[k];
    const int i = slot_[k];
    q_[0][0][i] = s.x;
    q_[1][0][i] = s.y;
    q_[0][1][i] = s.vx;
    q_[1][1][i] = s.vy;
    q_[2][1][i] = s.omega;
  }
}

double DemSystem::StableStepEstimate() const {
  // docs/dem_step.md, "The stable step". Two bounds for the stiffest explicit contact, disk–disk
  // (if more than one disk) and disk–wall, at an overlap of 1 % of the smaller radius (disk–beam
  // contacts are solved against the beam's compliance in the compliant scheme, and iterated to
  // the same equations in the implicit one; in the explicit
  // schemes they are checked as walls of the beam's material):
  //  1. accuracy: 1/20 of the contact period 2 pi sqrt(m*/Kn);
  //  2. stability of the integrator on the stiffest damped modes of disks packed with such
  //     contacts: the hexagonal lattice's top translational mode omega^2 = 6 Kn/m, its top
  //     rotational mode omega^2 = 24 Kt/m (every disk spinning the same way, each contact
  //     sheared by both disks), a disk against a wall omega^2 = Kn/m and rocking on it
  //     omega^2 = 3 Kt/m (Kt: the tangential law's sticking stiffness). The dashpots scale with
  //     the springs, so a mode's damping ratio is (c/K) omega/2; StableOmegaDt gives the
  //     integrator's largest stable omega dt at that damping, with the tangential spring as the
  //     history the laws integrate (integrator_stability.hpp). The spin mode is exact for the
  //     hexagonal packing (a wall contact of the beam's material adds what a disk contact adds);
  //     the translational one gets a margin of 10 %: where it dominates, the modes that mix
  //     translation and rotation lie up to 8 % (in omega^2) above it.
  constexpr double kMargin = 1.1;
  const IntegratorKind kind = gear_ ? IntegratorKind::kGear5 : IntegratorKind::kVelocityVerlet;
  double best = std::numeric_limits<double>::infinity();
  auto mode = [&](double omega2, double c_over_k, bool history, double margin) {
    if (!(omega2 > 0) || !std::isfinite(omega2)) return;
    const double omega = std::sqrt(omega2);
    best = std::min(best, StableOmegaDt(kind, 0.5 * c_over_k * omega, history) / (margin * omega));
  };
  auto consider = [&](const PairConst& pc, bool pair) {
    const double xi =
        std::min(0.01 * pc.rstar * (pc.rstar < 0 ? -1 : 1), 0.5 * kernel_->max_overlap(pc));
    const NormalOut no = kernel_->normal(pc, mc_, xi, 0);
    best = std::min(best, ContactStableStep(pc.mstar, no.kn));
    const double m = pair ? 2 * pc.mstar : pc.mstar;  // the disk's mass
    mode((pair ? 6 : 1) * no.kn / m, no.cn / no.kn, false, kMargin);
    // The tangential law's sticking stiffness and dashpot at this overlap: its force at a
    // tangential displacement of 1e-9 xi, at rest and moving at 1e-9 xi sqrt(Kn/m*) (dt = 0:
    // the history is not advanced).
    const double eps = 1e-9 * xi, veps = eps * std::sqrt(no.kn / pc.mstar);
    double hist = eps;
    const double f0 = kernel_->tangential(pc, mc_, no, xi, 0, 0, &hist);
    hist = eps;
    const double f1 = kernel_->tangential(pc, mc_, no, xi, veps, 0, &hist);
    const double kt = -f0 / eps, ct = -(f1 - f0) / veps;
    if (kt > 0) mode((pair ? 24 : 3) * kt / m, ct / kt, true, 1.0);  // a history spring
  };
  // Disks of the same kind: check the lightest disk and the stiffest material pairing.
  if (n_ == 0) return best;
  int il = slot_[0];
  for (const int i : slot_)
    if (m_[i] < m_[il]) il = i;
  if (n_ > 1) consider(PairConstants(il, il).pc, true);
  const bool walls =
      scene_.dem.wall_left || scene_.dem.wall_right || scene_.dem.has_floor ||
      (!scene_.scheme.compliant_contact && !scene_.scheme.implicit_window && beam_.num_nodes() > 0);
  if (walls) consider({beam_k0_[il], r_[il], m_[il], beam_eog_[il]}, false);  // the beam's material
  return best;
}

void DemSystem::PlaceInitial(const BeamKinematics& beam0) {
  ext_stale_ = true;  // x(), y(), phi() show the placed disks
  RestOnBeam(beam0);
  CheckStartOnBeam(beam0);
  MaybeRebuild();
  Partition();  // with the disks now resting on the beam
  Eigen::VectorXd load;
  int c;
  double mo;
  // Gear keeps the scaled rate h v in q1 and the force loops read it so (vs = 1/h): scale it
  // before the forces at t = 0, or a disk that starts moving in contact sees 1/h times its
  // velocity in the dashpots and the tangential history.
  if (gear_)
    for (int d = 0; d < 3; ++d)
      for (int k = 0; k < n_; ++k) q_[d][1][slot_[k]] *= h_;
  ComputeForces(0.0, beam_.num_nodes() ? &beam0 : nullptr, &load, &c, &mo);
  SetInitialAccelerations();
}

void DemSystem::RestOnBeam(const BeamKinematics& beam0) {
  for (int k = 0; k < n_; ++k) {
    const auto& spec = scene_.dem.disks[k];
    if (!spec.rest_on_beam || beam_.num_nodes() == 0) continue;
    const int i = slot_[k];
    SurfacePoint sp;
    PointAt(beam_, beam0, q_[0][0][i], &sp);
    // Equilibrium overlap: Fn_el(xi) n_y = m g.
    const PairConst pc{beam_k0_[i], r_[i], m_[i], 1.0};
    const double xi =
        EquilibriumOverlap([&](double x) { return kernel_->normal(pc, mc_, x, 0).fn_el; },
                           m_[i] * g_ / std::max(sp.ny, 1e-12), 0.5 * kernel_->max_overlap(pc));
    if (xi < 0)
      throw std::runtime_error(Where(k, 0) +
                               ": its weight exceeds what the contact law carries "
                               "within its range of validity");
    const double off = beam_.half_thickness + r_[i] - xi;
    q_[0][0][i] = sp.cx + off * sp.nx;
    q_[1][0][i] = sp.cy + off * sp.ny;
    q_[1][1][i] = sp.w_dot;
  }
}

void DemSystem::CheckStartOnBeam(const BeamKinematics& beam0) {
  for (int k = 0; k < n_; ++k) {
    const int i = slot_[k];
    SurfacePoint sp;
    if (beam_.num_nodes() > 0 &&
        ClosestPoint(beam_, beam0, q_[0][0][i], q_[1][0][i], r_[i] + beam_.half_thickness, &sp)) {
      const double xi = beam_.half_thickness + r_[i] - sp.dist;
      if (xi > r_[i]) throw std::runtime_error(Where(k, 0) + " starts inside the beam");
      in_contact_[i] = xi > 0;
    }
  }
}

void DemSystem::SetInitialAccelerations() {
  for (int d = 0; d < 3; ++d)
    for (int k = 0; k < n_; ++k) {
      const int i = slot_[k];
      const double acc = f_[d][i] * (d == 2 ? iI_[i] : im_[i]);
      if (gear_) {  // q1 = h v already (PlaceInitial)
        q_[d][2][i] = acc * (h_ * h_ / 2);
        for (int k = 3; k < 6; ++k) q_[d][k][i] = 0;
      } else {
        q_[d][2][i] = acc;
      }
    }
}

DemSystem::PairConsts DemSystem::PairConstants(int i, int j) const {
  const double es = 1.0 / (a_[i] + a_[j]);
  return {r_[i] + r_[j], scene_.dem.max_overlap_fraction * std::min(r_[i], r_[j]),
          PairConst{M_PI * 0.5 * (thick_[i] + thick_[j]) * es, r_[i] * r_[j] / (r_[i] + r_[j]),
                    m_[i] * m_[j] / (m_[i] + m_[j]), (b_[i] + b_[j]) * es}};
}

void DemSystem::MaybeRebuild(int known) {
  if (n_ == 0) return;
  if (known == 0 || (known < 0 && !nl_.NeedsRebuild(q_[0][0].data(), q_[1][0].data(), slots())))
    return;
  nl_.Build(q_[0][0].data(), q_[1][0].data(), r_.data(), slots(), skin_,
            sched_.layout().gap_mask().data());
  // Wall candidates: no disk moves more than skin/2 before the next build, so a disk farther
  // than its radius + skin from a wall cannot touch it until then (its history is zero).
  const DemSpec& d = scene_.dem;
  const bool on[3] = {d.wall_left, d.wall_right, d.has_floor};
  wall_force_.assign(6 * static_cast<size_t>(slots()), 0.0);
  for (int w = 0; w < 3; ++w) {
    wall_cand_[w].clear();
    for (int k = 0; k < n_; ++k) {  // in disk order, so in slot order
      const int i = slot_[k];
      const double x = q_[0][0][i], y = q_[1][0][i];
      const double gap = w == 0 ? x : w == 1 ? scene_.domain_width() - x : y - d.floor_y;
      if (on[w] && gap - r_[i] < skin_)
        wall_cand_[w].push_back(i);
      else
        wall_hist_[w][i] = 0;
    }
  }
  const size_t np = nl_.j_.size();
  for (auto* v : {&nl_.rsum_, &nl_.xlim_, &nl_.k0_, &nl_.rstar_, &nl_.mstar_, &nl_.eog_})
    v->resize(uniform_ ? 0 : np);
  for (int i = 0; i < slots() && !uniform_; ++i)
    for (int k = nl_.start_[i]; k < nl_.start_[i + 1]; ++k) {
      const PairConsts c = PairConstants(i, nl_.j_[k]);
      nl_.rsum_[k] = c.rsum, nl_.xlim_[k] = c.xlim, nl_.k0_[k] = c.pc.k0;
      nl_.rstar_[k] = c.pc.rstar, nl_.mstar_[k] = c.pc.mstar, nl_.eog_[k] = c.pc.e_over_g;
    }
  for (auto* v : {&nl_.rsum_, &nl_.xlim_, &nl_.k0_, &nl_.rstar_, &nl_.mstar_, &nl_.eog_})
    for (size_t k = nl_.num_pairs(); k < v->size(); ++k) (*v)[k] = (*v)[nl_.num_pairs() - 1];
  for (auto* v : {&pfx_, &pfy_, &pft_, &pfn_}) v->assign(np, 0.0);
  Partition();
}

Eigen::VectorXd DemSystem::CurrentLoad(const BeamKinematics& beam) {
  Eigen::VectorXd load;
  int c;
  double mo;
  ComputeForces(0.0, &beam, &load, &c, &mo);
  return load;
}

void DemSystem::ComputeForces(double t, const BeamKinematics* beam, Eigen::VectorXd* load,
                              int* contacts, double* max_overlap) {
  // The forces of the current state, on one thread, without time integration.
  for (int id = 0; id < sched_.threads(); ++id) work_[id].cand = 0;
  if (beam) surf_.Prepare(beam_, *beam);
  if (PairRange(0, nl_.num_pairs())) ReportPairBlowUp(t);
  for (int id = 0; id < sched_.threads(); ++id) {  // the blocks, on this thread
    DiskForces(t, sched_.SlotBegin(id), sched_.SlotEnd(id), id, beam != nullptr, false);
    Finish(sched_.SlotBegin(id), sched_.SlotEnd(id));
  }
  Tally(load, contacts, max_overlap);
}

int DemSystem::PairRange(int kb, int ke) {
  NeighborList& nl = nl_;
  PairArgs a;
  a.pi = nl.i_.data();
  a.pj = nl.j_.data();
  a.x = q_[0][0].data();
  a.y = q_[1][0].data();
  a.vx = q_[0][1].data();
  a.vy = q_[1][1].data();
  a.w = q_[2][1].data();
  a.r = r_.data();
  a.vs = gear_ ? 1.0 / h_ : 1.0;
  a.dt = h_;
  a.rsum = nl.rsum_.data();
  a.xlim = nl.xlim_.data();
  a.k0 = nl.k0_.data();
  a.rstar = nl.rstar_.data();
  a.mstar = nl.mstar_.data();
  a.eog = nl.eog_.data();
  if (uniform_ && n_ > 0) {
    const PairConsts& c = uniform_pc_;
    a.u_rsum = c.rsum, a.u_xlim = c.xlim, a.u_pc = c.pc, a.u_r = r_[0];
  }
  a.mc = mc_;
  a.hist = nl.hist_.data();
  a.fx = pfx_.data();
  a.fy = pfy_.data();
  a.ft = pft_.data();
  a.fn = pfn_.data();
  // The padding (whole vectors only) goes with the one non-empty range that ends at the last
  // pair: with 3+ threads several (empty) blocks may end there too.
  if (ke == nl.num_pairs() && kb < ke) ke = nl.padded_pairs();
  return (uniform_ ? kernel_->range_uniform : kernel_->range)(a, kb, ke);
}

void DemSystem::ReportPairBlowUp(double t) const {
  const double lim = scene_.dem.max_overlap_fraction;
  for (int k = 0; k < nl_.num_pairs(); ++k) {
    const int i = nl_.i_[k], j = nl_.j_[k];
    const double dx = q_[0][0][i] - q_[0][0][j], dy = q_[1][0][i] - q_[1][0][j];
    const PairConsts c = PairConstants(i, j);
    const double xi = c.rsum - std::sqrt(dx * dx + dy * dy);
    if (xi > c.xlim)
      throw std::runtime_error("blow-up: disks " + std::to_string(disk_[i]) + " and " +
                               std::to_string(disk_[j]) + " overlap by " + Num(xi) +
                               " m at t = " + Num(t) + " s (limit " + Num(lim) + " of the radius)");
  }
  throw std::runtime_error("blow-up: a disk pair overlaps beyond its limit at t = " + Num(t) +
                           " s");
}

void DemSystem::Gather(int b, int e) {
  // Each disk sums its pair forces in a fixed order: first the pairs where it is i, then
  // those where it is j, each in pair order (any thread count gives the same numbers).
  const NeighborList& nl = nl_;
  const double* fxp = pfx_.data();
  const double* fyp = pfy_.data();
  const double* ftp = pft_.data();
  const double* fnp = pfn_.data();
  const bool roll = kernel_->roll;
  for (int i = b; i < e; ++i) {
    double fx = 0, fy = 0, ft = 0, fn = 0;
    for (int k = nl.start_[i]; k < nl.start_[i + 1]; ++k) {
      fx += fxp[k];
      fy += fyp[k];
      ft += ftp[k];
      if (roll) fn += fnp[k];
    }
    for (int q = nl.tstart_[i]; q < nl.tstart_[i + 1]; ++q) {
      const int k = nl.tpair_[q];
      fx -= fxp[k];
      fy -= fyp[k];
      ft += ftp[k];
      if (roll) fn += fnp[k];
    }
    f_[0][i] = fx;
    f_[1][i] = fy;
    f_[2][i] = -r_[i] * ft;  // torque -R Ft of every contact, on both disks
    fn_sum_[i] = fn;
  }
}

void DemSystem::Finish(int b, int e) {
  Gravity(f_[1].data(), m_.data(), g_step_, b, e);  // SPEC §1, paper eq. 1
  kernel_->rolling(f_[2].data(), q_[2][1].data(), r_.data(), fn_sum_.data(), iI_.data(), mc_.mu_r,
                   h_, gear_ ? 1.0 / h_ : 1.0, b, e);
}

void DemSystem::DiskForces(double t, int b, int e, int id, bool beam, bool implicit) {
  Gather(b, e);
  kernel_->walls(*this, t, b, e);
  work_[id].cand = 0;
  if (beam) BeamBlock(t, b, e, id, implicit);
}

void DemSystem::BeamBlock(double t, int b, int e, int id, bool implicit) {
  // The block's candidates (slots [b, e) of the scratch), their closest points in one batch,
  // then both laws in one vectorized batch; only the contacts are written back, per disk.
  Work& wk = work_[id];
  const double ht = beam_.half_thickness, top = surf_.top() + ht;
  const double* x = q_[0][0].data();
  const double* y = q_[1][0].data();
  std::fill(beam_touch_.begin() + b, beam_touch_.begin() + e, 0);
  int* idx = bc_.idx.data() + b;
  int m = 0;
  for (int i = b; i < e; ++i) {
    if (y[i] - r_[i] <= top)
      idx[m++] = i;
    else
      beam_hist_[i] = 0;  // far above the highest point of the beam
  }
  wk.cand = m;
  wk.base = b;
  if (m == 0) return;
  if (implicit) {  // the closest points only, for CompliantBeam
    const RawPoints raw{bc_.el.data() + b, bc_.s.data() + b,  bc_.d2.data() + b,
                        bc_.dx.data() + b, bc_.dy.data() + b, bc_.w.data() + b};
    int* fb = bc_.fb.data() + b;
    const int nf = surf_.ClosestBatch(idx, m, x, y, r_.data(), ht, raw, fb);
    for (int k = 0; k < nf; ++k) {
      const int i = idx[fb[k]];
      surf_.ClosestRaw(x[i], y[i], r_[i] + ht, raw, fb[k]);
    }
    return;
  }
  BeamArgs a;
  // The disks near the beam are usually a run of consecutive indices (the bottom rows).
  a.disk = idx[m - 1] - idx[0] == m - 1 ? nullptr : idx;
  a.i0 = idx[0];
  a.x = x, a.y = y, a.vx = q_[0][1].data(), a.vy = q_[1][1].data(), a.w = q_[2][1].data();
  a.r = r_.data(), a.m = m_.data(), a.k0 = beam_k0_.data(), a.eog = beam_eog_.data();
  a.vs = gear_ ? 1.0 / h_ : 1.0, a.dt = h_, a.half_thickness = ht;
  a.mc = mc_;
  a.g = surf_.lane_geometry();
  a.hist = beam_hist_.data();
  a.el = bc_.el.data() + b, a.s = bc_.s.data() + b, a.cw = bc_.w.data() + b;
  a.fx = bc_.fx.data() + b, a.fy = bc_.fy.data() + b, a.ft = bc_.ft.data() + b;
  a.fn = bc_.fn.data() + b, a.xi = bc_.xi.data() + b;
  a.nx = bc_.nx.data() + b, a.ny = bc_.ny.data() + b, a.on = bc_.on.data() + b;
  a.l0 = bc_.ld[0].data() + b, a.l1 = bc_.ld[1].data() + b;
  a.l2 = bc_.ld[2].data() + b, a.l3 = bc_.ld[3].data() + b;
  a.full = bc_.fb.data() + b;
  // The forces on the disks are added by the kernel (zero off contact); the sums for the beam
  // are Tally's.
  a.f0 = f_[0].data(), a.f1 = f_[1].data(), a.f2 = f_[2].data(), a.fns = fn_sum_.data();
  a.xmax = beam_max_overlap_.data(), a.lim = scene_.dem.max_overlap_fraction;
  const bool batch = a.g.ne > 0;  // a uniform mesh
  int bad = batch ? (a.disk ? kernel_->beam : kernel_->beam_contiguous)(a, m) : 0;
  for (int k = 0; k < m; ++k) {
    if (batch && !a.full[k]) continue;
    // The full search for this one (a neighbour element may be closer, ...).
    const int i = idx[k];
    int el;
    double s, d2, dx, dy, w;
    surf_.ClosestRaw(x[i], y[i], r_[i] + ht, RawPoints{&el, &s, &d2, &dx, &dy, &w}, 0);
    bad |= kernel_->beam_lane(a, k, el, s, w, d2, dx, dy);
  }
  for (int k = 0; k < m; ++k) beam_touch_[idx[k]] = static_cast<char>(a.on[k]);
  const double lim = scene_.dem.max_overlap_fraction;
  if (bad)
    for (int k = 0; k < m; ++k) {
      const int i = idx[k];
      if (a.on[k] && (a.xi[k] > r_[i] * lim || a.xi[k] >= beam_max_overlap_[i]))
        throw std::runtime_error("blow-up: " + Where(disk_[i], t) + " overlaps the beam by " +
                                 Num(a.xi[k]) + " m (limit " + Num(r_[i] * lim) + " m)");
    }
}

void DemSystem::SetCompliance(Eigen::MatrixXd G, double velocity_factor) {
  beam_.compliance = std::move(G);
  beam_.velocity_factor = velocity_factor;
  banded_ = std::make_unique<BandedCompliantSolver>(beam_.compliance);
  if (!banded_->ok()) banded_.reset();
}

void DemSystem::CompliantBeam(double t) {
  // Every block's candidates in disk order, with their surface points against the FEM's free
  // prediction; per contact also its slot and the slot in the candidate lists, and the slip.
  std::vector<CompliantContact> cs;
  struct Place {
    int disk, slot;
    double vt;
  };
  std::vector<Place> at;
  const double vs = gear_ ? 1.0 / h_ : 1.0, ht = beam_.half_thickness;
  for (int id = 0; id < sched_.threads(); ++id) {
    const int b = work_[id].base;
    const RawPoints raw{bc_.el.data() + b, bc_.s.data() + b,  bc_.d2.data() + b,
                        bc_.dx.data() + b, bc_.dy.data() + b, bc_.w.data() + b};
    for (int k = 0; k < work_[id].cand; ++k) {
      const int i = bc_.idx[b + k];
      bc_.on[b + k] = 0;
      if (raw.e[k] < 0) {
        beam_hist_[i] = 0;
        continue;
      }
      SurfacePoint& sp = bc_.points[i];
      surf_.Fill(raw, k, &sp);
      const double xi = ht + r_[i] - sp.dist;
      if (xi <= 0) {
        beam_hist_[i] = 0;
        continue;
      }
      const double vx = q_[0][1][i] * vs, vy = q_[1][1][i] * vs, w = q_[2][1][i] * vs;
      // Approach rate and slip: the beam surface moves with (0, w_dot(s)) (SPEC §2, eq. 11).
      const double xi_dot = sp.ny * sp.w_dot - (sp.nx * vx + sp.ny * vy);
      const double vt = (-vx * sp.ny + (vy - sp.w_dot) * sp.nx) - w * r_[i];
      cs.push_back({&sp, xi, xi_dot, PairConst{beam_k0_[i], r_[i], m_[i], beam_eog_[i]}});
      at.push_back({i, b + k, vt});
    }
  }
  if (cs.empty()) return;
  // One contact: the scalar solve (as ever). Several: Newton in the beam's banded stiffness,
  // else (not banded, or it did not settle) the dense solve with its Gauss–Seidel fallback.
  const double cv = mr_on_ ? mr_sv_ : beam_.velocity_factor, su = mr_on_ ? mr_su_ : 1.0;
  CompliantSolution sol;
  Eigen::VectorXd warm;
  if (cs.size() < 2 || !banded_ || !banded_->Solve(cs, cv, kernel_->normal, mc_, su, &sol, &warm))
    sol = CompliantContactSolver::Solve(cs, beam_.compliance, cv, kernel_->normal, mc_, t, su,
                                        warm.size() ? &warm : nullptr);
  for (size_t a = 0; a < cs.size(); ++a) {
    const CompliantContact& k = cs[a];
    const NormalOut& no = sol.normal[a];
    const int i = at[a].disk, sl = at[a].slot;
    const double xi = k.xi - sol.dxi[a];
    if (xi > r_[i] * scene_.dem.max_overlap_fraction || xi >= beam_max_overlap_[i])
      throw std::runtime_error("blow-up: " + Where(disk_[i], t) + " overlaps the beam by " +
                               Num(xi) + " m (limit " +
                               Num(r_[i] * scene_.dem.max_overlap_fraction) + " m)");
    bc_.on[sl] = no.fn > 0 || xi > 0;
    beam_touch_[i] = static_cast<char>(bc_.on[sl]);
    // Tangential force with the solved normal force, explicit (docs/coupling.md).
    const double ft =
        kernel_->tangential(k.pc, mc_, no, std::max(xi, 0.0), at[a].vt, h_, &beam_hist_[i]);
    const double fx = no.fn * k.sp->nx - ft * k.sp->ny, fy = no.fn * k.sp->ny + ft * k.sp->nx;
    f_[0][i] += fx;
    f_[1][i] += fy;
    f_[2][i] -= r_[i] * ft;
    if (kernel_->roll) fn_sum_[i] += std::fabs(no.fn);
    bc_.fx[sl] = fx, bc_.fy[sl] = fy, bc_.xi[sl] = xi;
    bc_.nx[sl] = k.sp->nx, bc_.ny[sl] = k.sp->ny;
    for (int q = 0; q < 4; ++q) bc_.ld[q][sl] = fy * k.sp->N[q];
    if (mr_on_)  // committed for the window's later substeps (as Tally sums it for the FEM)
      for (int q = 0; q < 4; ++q) mr_load_[2 * k.sp->element + q] -= bc_.ld[q][sl];
  }
}

void DemSystem::TouchEvents(double t, int b, int e, int id) {
  // Lift-off and touch-down at DEM-step resolution; a vectorized test first (rarely true).
  const char* now = beam_touch_.data();
  char* was = in_contact_.data();
  int diff = 0;
  for (int i = b; i < e; ++i) diff |= now[i] ^ was[i];
  if (!diff) return;
  for (int i = b; i < e; ++i)
    if (now[i] != was[i]) {
      work_[id].events.push_back({t, now[i] ? 2 : 1, disk_[i]});
      was[i] = now[i];
    }
}

void DemSystem::Tally(Eigen::VectorXd* load, int* contacts, double* max_overlap) {
  Reactions& re = react_;
  double rx[3] = {0, 0, 0}, ry[3] = {0, 0, 0};  // reactions on the walls, in disk order
  for (int wi = 0; wi < 3; ++wi)
    for (const int i : wall_cand_[wi]) {
      rx[wi] -= wall_force_[6 * i + 2 * wi];
      ry[wi] -= wall_force_[6 * i + 2 * wi + 1];
    }
  re.left_x = rx[0], re.left_y = ry[0], re.right_x = rx[1], re.right_y = ry[1];
  re.floor_x = rx[2], re.floor_y = ry[2];
  load->setZero(2 * beam_.num_nodes());
  // Locals: the compiler cannot tell that the load vector aliases none of the slot arrays.
  double* __restrict L = load->data();
  const int* __restrict on = bc_.on.data();
  const int* __restrict el = bc_.el.data();
  const double* __restrict xi = bc_.xi.data();
  const double* __restrict fy = bc_.fy.data();
  const double* __restrict l0 = bc_.ld[0].data();
  const double* __restrict l1 = bc_.ld[1].data();
  const double* __restrict l2 = bc_.ld[2].data();
  const double* __restrict l3 = bc_.ld[3].data();
  // A run of contacts on one element (consecutive disks of a row) is summed in registers
  // and added to the element's DOFs once: no chain through memory from contact to contact.
  double beam_y = 0, mo = 0, acc[4] = {0, 0, 0, 0};
  int c = 0, cur = -1;
  for (int id = 0; id < sched_.threads(); ++id)
    for (int sl = work_[id].base, se = sl + work_[id].cand; sl < se; ++sl) {
      if (!on[sl]) continue;
      ++c;
      mo = std::max(mo, xi[sl]);
      if (el[sl] != cur) {
        if (cur >= 0)
          for (int q = 0; q < 4; ++q) L[2 * cur + q] -= acc[q];
        cur = el[sl];
        acc[0] = acc[1] = acc[2] = acc[3] = 0;
      }
      acc[0] += l0[sl], acc[1] += l1[sl], acc[2] += l2[sl], acc[3] += l3[sl];
      beam_y -= fy[sl];
    }
  if (cur >= 0)
    for (int q = 0; q < 4; ++q) L[2 * cur + q] -= acc[q];
  re.beam_y = beam_y;
  *contacts = c;
  *max_overlap = mo;
}

void DemSystem::Predict(int b, int e) {
  for (auto& q : q_) {
    double* a[6] = {q[0].data(), q[1].data(), q[2].data(), q[3].data(), q[4].data(), q[5].data()};
    if (gear_)
      GearPredict(a, b, e);
    else
      VerletPredict(a, h_, b, e);
  }
}

int DemSystem::Correct(int b, int e, bool predict, double* moved) {
  // x, then the angle with rolling resistance (if the scene has it), then y with gravity and,
  // when predicting, the next step's displacement check on the predicted (x, y).
  PassExtras ex;
  ex.m = m_.data(), ex.g = g_step_, ex.x = q_[0][0].data(), ex.moved = moved;
  ex.x0 = nl_.x0(slots()), ex.y0 = nl_.y0(slots());
  ex.r = r_.data(), ex.fn_sum = fn_sum_.data(), ex.mu_r = mc_.mu_r, ex.h = h_;
  ex.vs = gear_ ? 1.0 / h_ : 1.0;
  double chk = 0;
  for (const int d : {0, 2, 1}) {
    auto& q = q_[d];
    const double* im = d == 2 ? iI_.data() : im_.data();
    double* a[6] = {q[0].data(), q[1].data(), q[2].data(), q[3].data(), q[4].data(), q[5].data()};
    const double* f = f_[d].data();
    const int kind = d == 1 ? kYPass : d == 2 ? kernel_->angle_pass : kPlain;
    chk += gear_ ? GearCorrect(a, f, im, 0.5 * h_ * h_, predict, kind, ex, b, e)
                 : VerletCorrect(a, f, im, h_, predict, kind, ex, b, e);
  }
  if (predict && !ex.x0) *moved = -1;  // no list for this count: rebuild
  return std::isfinite(chk) ? 0 : 1;
}

void DemSystem::PrepareMultirate(const BeamWindow& bw, int j, int n) {
  // docs/coupling.md, "Multi-rate compliant windows". The beam over the window of H = n h is
  // the cubic Hermite of (u_s, v_s) at tau = 0 and (u_e, v_e) at tau = 1, with
  // u_e = u_free + G F, v_e = v_free + cv G F: u(tau) = P(tau) + w(tau) G F,
  // w = h01 + H cv h11. At substep j the loads S_{j-1} are committed and the present force
  // f_j is assumed to hold to the window's end: F = (S_{j-1} + (n - j + 1) f_j) / n.
  const double tau = static_cast<double>(j) / n, H = n * h_, cv = beam_.velocity_factor;
  const double t2 = tau * tau, t3 = t2 * tau;
  const double h00 = 2 * t3 - 3 * t2 + 1, h10 = t3 - 2 * t2 + tau, h01 = 3 * t2 - 2 * t3,
               h11 = t3 - t2;
  const double d00 = 6 * t2 - 6 * tau, d10 = 3 * t2 - 4 * tau + 1, d01 = 6 * tau - 6 * t2,
               d11 = 3 * t2 - 2 * tau;
  const double w = h01 + H * cv * h11, wd = (d01 + H * cv * d11) / H;
  if (j == 1) mr_load_.setZero(2 * beam_.num_nodes());
  if (j == n) {  // tau = 1 exactly: the end state itself
    mr_beam_.u = bw.free_end.u;
    mr_beam_.v = bw.free_end.v;
  } else {
    mr_beam_.u =
        h00 * bw.start.u + (h10 * H) * bw.start.v + h01 * bw.free_end.u + (h11 * H) * bw.free_end.v;
    mr_beam_.v =
        (d00 / H) * bw.start.u + d10 * bw.start.v + (d01 / H) * bw.free_end.u + d11 * bw.free_end.v;
  }
  if (j > 1) {
    const Eigen::VectorXd c = beam_.compliance * mr_load_ / n;
    mr_beam_.u += w * c;
    mr_beam_.v += wd * c;
  }
  const double rest = static_cast<double>(n - j + 1) / n;
  mr_su_ = w * rest, mr_sv_ = wd * rest;
  surf_.Prepare(beam_, mr_beam_);
}

void DemSystem::PrepareBeam(const BeamWindow* bw, int j, int n) {
  if (bw && !bw->path.empty()) {  // the implicit scheme's iterate: the beam at t_s + j h
    mr_on_ = false;
    return surf_.Prepare(beam_, bw->path[j - 1]);
  }
  mr_on_ = bw && bw->compliant && bw->multirate && n > 1 && has_compliance();
  if (mr_on_) return PrepareMultirate(*bw, j, n);
  if (!bw || j > 1) {
    if (bw && !bw->compliant) surf_.SetTime(j * h_);
    return;
  }
  if (bw->compliant)  // the FEM's free prediction at the window's end, for every step
    surf_.Prepare(beam_, bw->free_end);
  else  // explicit: the start state carried on with its rates
    surf_.PrepareWindow(beam_, bw->start.u, bw->start.v, h_, n * h_), surf_.SetTime(h_);
}

void DemSystem::FinishStep(double t_start, int j, int n, WindowResult* res) {
  int c;
  double mo;
  Tally(&step_load_, &c, &mo);
  if (res) {
    res->load += step_load_;
    res->reactions.Add(react_, 1.0 / n);
    res->max_overlap = std::max(res->max_overlap, mo);
    res->beam_contacts = c;
    if (keep_step_loads_) res->step_loads.push_back(step_load_);
  }
  impulse_.Add(react_, h_);
  if (support_) {
    // The drive's force on disk i is -m_i a(t) (up); its work over the step, the rectangle
    // rule at the step's end (first order in h, like the guard's other sums).
    const double a = DriveValue(*support_, t_start + j * h_);
    double p = 0;
    for (int i = 0; i < n_; ++i) p += m_[slot_[i]] * velocity(1, i);
    drive_work_ -= a * p * h_;
  }
  ++steps_;
  if (steps_ % 256 == 0) CheckEnergy(t_start + j * h_);
}

int DemSystem::PairPhase(int id, int nt) {
  if (nt == 2)
    return sched_.ClaimPairs(id, nl_.num_pairs(),
                             [this](int kb, int ke) { return PairRange(kb, ke); });
  return PairRange(sched_.pair_blocks()[id], sched_.pair_blocks()[id + 1]);
}

void DemSystem::MergeEvents() {
  // Events in time order, within a step in disk order (the blocks are in disk order).
  const size_t e0 = events_.size();
  for (int id = 0; id < sched_.threads(); ++id)
    events_.insert(events_.end(), work_[id].events.begin(), work_[id].events.end());
  if (sched_.threads() > 1)
    std::stable_sort(events_.begin() + e0, events_.end(),
                     [](const ContactEvent& a, const ContactEvent& b) { return a.time < b.time; });
}

void DemSystem::PredictBlock(int id) {
  const int b = sched_.SlotBegin(id), e = sched_.SlotEnd(id);
  Predict(b, SlotLayout::PaddedEnd(b, e));
  work_[id].moved = nl_.MaxMoved2(q_[0][0].data(), q_[1][0].data(), slots(), b, e);
}

bool DemSystem::RebuildDue(int nt) const {
  bool rebuild = false;
  for (int q = 0; q < nt; ++q) rebuild |= work_[q].moved < 0 || work_[q].moved > nl_.Limit2();
  return rebuild;
}

bool DemSystem::DiskPhase(BlockScheduler::Member& me, double t, bool predict, bool beam,
                          bool implicit) {
  using Member = BlockScheduler::Member;
  const int id = me.id();
  me.Start();
  if (id == 0 && me.threads() == 2) sched_.ResetPairClaims(nl_.num_pairs());  // all are done
  const int b = sched_.SlotBegin(id), e = sched_.SlotEnd(id);
  auto correct = [&] {
    if (Correct(b, SlotLayout::PaddedEnd(b, e), predict, &work_[id].moved))
      ReportNonFinite(t, b, e);
  };
  if (!implicit) {
    me.Do([&] {
      DiskForces(t, b, e, id, beam, false);
      correct();
      if (beam) TouchEvents(t, b, e, id);
    });
    me.Charge(Member::kDisk);
    return true;
  }
  // The disk–beam contacts are coupled through the compliance: one thread solves them.
  me.Do([&] { DiskForces(t, b, e, id, true, true); });
  if (me.Sync()) return false;
  if (id == 0) me.Do([&] { CompliantBeam(t); });
  if (me.Sync()) return false;
  me.Do([&] {
    correct();
    TouchEvents(t, b, e, id);
  });
  return true;
}

void DemSystem::Run(double t_start, int n, const BeamWindow* bw, WindowResult* res) {
  const bool beam = bw != nullptr;
  const bool implicit = beam && bw->compliant && has_compliance();
  using Member = BlockScheduler::Member;
  for (int id = 0; id < sched_.threads(); ++id) work_[id].events.clear();
  // One thread's part of the n steps, three phases per step between barriers (the phase table
  // in docs/dem_step.md). The serial pieces overlap with the pair loop; every phase writes
  // only its own block, so the numbers do not depend on the thread count. An error stops every
  // thread at the next barrier (BlockScheduler::Member).
  auto body = [&](Member& me) {
    const int id = me.id(), nt = me.threads();
    for (int j = 1; j <= n; ++j) {
      const double t = t_start + j * h_;
      // A: its disks' predictor, first step only (later: in the previous step's corrector).
      me.Start();
      if (j == 1) me.Do([&] { PredictBlock(id); });
      me.Charge(Member::kDisk);
      if (me.Sync()) return;
      // B: the neighbour list if due (rare: one thread, the others wait), the beam of the
      // step (thread 0) and the previous step's sums (the last thread); its pairs.
      me.Start();
      if (RebuildDue(nt)) {
        if (id == 0)
          me.Do([&] {
            if (j > 1) FinishStep(t_start, j - 1, n, res);
            MaybeRebuild(1);
            sched_.ResetPairClaims(nl_.num_pairs());
            PrepareBeam(bw, j, n);
            if (support_) g_step_ = g_ + DriveValue(*support_, t);
          });
        if (me.Sync()) return;
      } else {
        if (id == 0)
          me.Do([&] {
            PrepareBeam(bw, j, n);
            if (support_) g_step_ = g_ + DriveValue(*support_, t);
          });
        if (id == nt - 1 && j > 1) me.Do([&] { FinishStep(t_start, j - 1, n, res); });
      }
      me.Do([&] {
        if (PairPhase(id, nt)) ReportPairBlowUp(t);
      });
      me.Charge(Member::kPair);
      if (me.Sync()) return;
      // C: its disks' forces, corrector and the next step's predictor.
      if (!DiskPhase(me, t, j < n, beam, implicit)) return;
    }
  };
  sched_.ResetPairClaims(nl_.num_pairs());
  ext_stale_ = true;
  sched_.Run(body);  // rethrows the earliest error
  if (n > 0) FinishStep(t_start, n, n, res);
  if (sched_.BalanceDue(n)) Rebalance();
  MergeEvents();
}

void DemSystem::ReportNonFinite(double t, int b, int e) const {
  for (int i = b; i < e; ++i)
    for (int d = 0; d < 3; ++d)
      if (!std::isfinite(q_[d][0][i]) || !std::isfinite(q_[d][1][i]))
        throw std::runtime_error("blow-up: non-finite state of " + Where(disk_[i], t));
  throw std::runtime_error("blow-up: non-finite state at t = " + Num(t) + " s");
}

void DemSystem::CheckEnergy(double t) {
  // A jump of the kinetic energy by 100x over 256 steps, above the energy scale of a fall of
  // one radius under gravity, is a blow-up.
  const double ke = KineticEnergy();
  double scale = 0;
  for (const int i : slot_) scale += m_[i] * std::max(g_, 1.0) * r_[i];
  if (ke_check_ >= 0 && ke > 100 * ke_check_ && ke > scale)
    throw std::runtime_error("blow-up: kinetic energy jumped from " + Num(ke_check_) + " J to " +
                             Num(ke) + " J by t = " + Num(t) + " s");
  ke_check_ = ke;
}

void DemSystem::Partition() {
  // Disk blocks balanced by an estimate of each disk's cost in the per-disk phase (integrator
  // and rolling, its pair forces to sum, walls, the beam), pair blocks by count. Any partition
  // gives the same numbers (every phase writes per disk or per pair).
  std::vector<double> cost;
  if (sched_.threads() > 1) {
    // Weights in ns on this machine's 2385-disk layer (bench/dem_bench, perf).
    constexpr double kDisk = 8.5, kRole = 1.0, kWall = 20, kBeam = 40;
    cost.resize(n_);
    const bool listed = static_cast<int>(nl_.start_.size()) == slots() + 1;
    for (int k = 0; k < n_; ++k) {
      const int i = slot_[k];
      cost[k] =
          kDisk +
          (listed
               ? kRole * (nl_.start_[i + 1] - nl_.start_[i] + nl_.tstart_[i + 1] - nl_.tstart_[i])
               : 0.0) +
          (beam_touch_[i] || in_contact_[i] ? kBeam : 0.0);
    }
    for (const auto& wc : wall_cand_)
      for (const int i : wc) cost[disk_[i]] += kWall;
  }
  Relayout(sched_.Partition(cost, nl_.num_pairs()));
}

void DemSystem::Rebalance() {
  SlotMoves mv;
  if (!sched_.Rebalance(nl_.num_pairs(), &mv)) return Partition();
  Relayout(mv);
}

void DemSystem::Relayout(const SlotMoves& mv) {
  ext_stale_ = true;
  if (mv.empty()) return;
  // Every per-disk array: the values of the disks that change slots (those between an old and
  // a new block edge) to their new slots, zeros in the slots they leave.
  auto move = [&](auto& v, int stride) {
    if (!v.empty()) MoveEntries(v.data(), mv.from, mv.to, stride);
  };
  for (auto& dof : q_)
    for (auto& v : dof) move(v, 1);
  for (auto& v : f_) move(v, 1);
  for (auto& v : wall_hist_) move(v, 1);
  for (auto* v : {&fn_sum_, &beam_hist_}) move(*v, 1);
  move(wall_force_, 6);
  for (auto* v : {&in_contact_, &beam_touch_}) move(*v, 1);
  for (auto* v :
       {&r_, &m_, &im_, &iI_, &thick_, &a_, &b_, &beam_k0_, &beam_eog_, &beam_max_overlap_})
    move(*v, 1);
  nl_.Move(mv.from, mv.to);
  for (auto& wc : wall_cand_)
    for (int& i : wc) i = mv.map[i];
  // The last step's disk–beam contacts stay in their lists (Contacts() reads them); the next
  // step writes new ones per block.
  for (int id = 0; id < sched_.threads(); ++id)
    for (int sl = work_[id].base, se = sl + work_[id].cand; sl < se; ++sl)
      bc_.idx[sl] = mv.map[bc_.idx[sl]];
}

void DemSystem::SetBlocks(const std::vector<int>& part) { Relayout(sched_.SetBlocks(part)); }

const Doubles& DemSystem::Positions(int d) const {
  if (slots() == n_) return q_[d][0];
  if (ext_stale_) {
    for (int c = 0; c < 3; ++c) {
      ext_pos_[c].resize(n_);
      for (int i = 0; i < n_; ++i) ext_pos_[c][i] = q_[c][0][slot_[i]];
    }
    ext_stale_ = false;
  }
  return ext_pos_[d];
}

double DemSystem::KineticEnergy() const {
  double e = 0;
  for (int k = 0; k < n_; ++k) {
    const int i = slot_[k];
    const double vx = velocity(0, k), vy = velocity(1, k), w = velocity(2, k);
    e += 0.5 * m_[i] * (vx * vx + vy * vy) + 0.5 / iI_[i] * w * w;
  }
  return e;
}

WindowResult DemSystem::Window(double t_start, const BeamWindow& bw) {
  WindowResult res;
  res.load = Eigen::VectorXd::Zero(2 * beam_.num_nodes());
  if (!bw.path.empty() && static_cast<int>(bw.path.size()) != scene_.substeps)
    throw std::invalid_argument("BeamWindow::path has " + std::to_string(bw.path.size()) +
                                " states for a window of " + std::to_string(scene_.substeps) +
                                " DEM steps");
  keep_step_loads_ = !bw.path.empty();
  if (keep_step_loads_) res.step_loads.reserve(scene_.substeps);
  Run(t_start, scene_.substeps, &bw, &res);
  res.load /= scene_.substeps;
  return res;
}

void DemSystem::Advance(double t_start, int n) { Run(t_start, n, nullptr, nullptr); }

std::vector<ContactRecord> DemSystem::Contacts() const {
  std::vector<ContactRecord> out;
  std::vector<int> slot(slots(), -1);  // each disk's disk–beam contact of the last step
  for (int id = 0; id < sched_.threads(); ++id)
    for (int sl = work_[id].base, se = sl + work_[id].cand; sl < se; ++sl)
      if (bc_.on[sl]) slot[bc_.idx[sl]] = sl;
  const double* x = q_[0][0].data();
  const double* y = q_[1][0].data();
  for (int a = 0; a < n_; ++a) {  // disk a in slot i
    const int i = slot_[a];
    for (int k = nl_.start_[i]; k < nl_.start_[i + 1]; ++k) {
      const int j = nl_.j_[k];
      const double dx = x[i] - x[j], dy = y[i] - y[j], rs = r_[i] + r_[j];
      const double d2 = dx * dx + dy * dy;
      if (d2 >= rs * rs) continue;
      const double d = std::sqrt(d2), nx = dx / d, ny = dy / d, xi = rs - d;
      const double fx = pfx_[k], fy = pfy_[k];
      out.push_back({a, disk_[j], x[j] + (r_[j] - 0.5 * xi) * nx, y[j] + (r_[j] - 0.5 * xi) * ny,
                     fx * nx + fy * ny, -fx * ny + fy * nx});
    }
    const DemSpec& d = scene_.dem;
    const double wn[3][2] = {{1, 0}, {-1, 0}, {0, 1}};
    const bool on[3] = {d.wall_left && x[i] - r_[i] < 0,
                        d.wall_right && x[i] + r_[i] > scene_.domain_width(),
                        d.has_floor && y[i] - r_[i] < d.floor_y};
    for (int w = 0; w < 3; ++w) {
      if (!on[w]) continue;
      const double fx = wall_force_[6 * i + 2 * w], fy = wall_force_[6 * i + 2 * w + 1];
      const double nx = wn[w][0], ny = wn[w][1];
      out.push_back(
          {a, -1 - w, x[i] - r_[i] * nx, y[i] - r_[i] * ny, fx * nx + fy * ny, -fx * ny + fy * nx});
    }
    if (const int sl = slot[i]; sl >= 0) {
      const double fx = bc_.fx[sl], fy = bc_.fy[sl], nx = bc_.nx[sl], ny = bc_.ny[sl];
      const double ht = beam_.half_thickness;
      out.push_back({a, -4, beam_.x[bc_.el[sl]] + bc_.s[sl] + ht * nx, bc_.w[sl] + ht * ny,
                     fx * nx + fy * ny, -fx * ny + fy * nx});
    }
  }
  return out;
}

std::vector<ContactEvent> DemSystem::TakeEvents() {
  std::vector<ContactEvent> e;
  e.swap(events_);
  return e;
}

}  // namespace gleb::dem
