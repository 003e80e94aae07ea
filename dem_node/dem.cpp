#include "dem_node/dem.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace gleb::dem {

namespace {
std::string Where(int disk, double t) {
  std::ostringstream o;
  o.precision(9);
  o << "disk " << disk << " at t = " << t << " s";
  return o.str();
}
// Gear 5th-order corrector coefficients for second-order equations with velocity-dependent
// forces (SPEC §4; Allen & Tildesley, Poschel & Schwager).
constexpr double kGear[6] = {3.0 / 16, 251.0 / 360, 1.0, 11.0 / 18, 1.0 / 6, 1.0 / 60};
}  // namespace

DemSystem::DemSystem(const Scene& scene, BeamGeometry beam)
    : scene_(scene),
      beam_(std::move(beam)),
      h_(scene.dem.dt),
      substeps_(scene.substeps),
      gear_(scene.dem.integrator == "gear5"),
      g_(scene.gravity) {
  const auto& b = scene.beam;
  const double zeta = ZetaFromRestitution(scene.dem.restitution);
  const int n = static_cast<int>(scene.dem.disks.size());
  for (const auto& d : scene.dem.disks) {
    Disk k;
    k.radius = d.radius;
    k.thickness = d.thickness;
    k.mass = d.density * M_PI * d.radius * d.radius * d.thickness;  // SPEC §1
    k.inertia = 0.5 * k.mass * d.radius * d.radius;
    const double Es =
        EffectiveModulus(d.youngs_modulus, d.poisson_ratio, b.youngs_modulus, b.poisson_ratio);
    // Disk–beam: R* = R_disk (beam radius infinite), m* = disk mass (documented choice:
    // the beam's share of mass is not known to the DEM; SPEC §2 leaves it open).
    k.beam_law =
        Hertz2D{M_PI * Es * d.thickness, d.radius, zeta, k.mass, scene.dem.allow_attraction};
    disks_.push_back(k);
  }
  for (auto& r : r_) r = Eigen::VectorXd::Zero(3 * n);
  acc_ = Eigen::VectorXd::Zero(3 * n);
  for (int i = 0; i < n; ++i) {
    const auto& d = scene.dem.disks[i];
    r_[0].segment<3>(3 * i) << d.x, d.y, 0.0;
    r_[1].segment<3>(3 * i) << d.vx, d.vy, d.omega;
  }
  in_contact_.assign(n, 0);
}

Eigen::VectorXd DemSystem::velocity() const { return gear_ ? Eigen::VectorXd(r_[1] / h_) : r_[1]; }

void DemSystem::PlaceInitial(const BeamKinematics& beam0) {
  for (int i = 0; i < num_disks(); ++i) {
    const Disk& d = disks_[i];
    const auto& spec = scene_.dem.disks[i];
    SurfacePoint sp;
    const double px = r_[0][3 * i];
    if (spec.rest_on_beam) {
      // The centreline point under the disk; the disk goes on its normal.
      PointAt(beam_, beam0, px, &sp);
      // Equilibrium overlap: Fn_el(xi) * n_y = m g (bisection: Fn_el is increasing).
      const double W = d.mass * g_ / std::max(sp.ny, 1e-12);
      double lo = 0, hi = 0.5 * d.beam_law.MaxOverlap();
      if (W > 0) {
        if (d.beam_law.Elastic(hi) < W)
          throw std::runtime_error(Where(i, 0) +
                                   ": the disk's weight exceeds what the Hertz law "
                                   "carries within its range of validity");
        for (int it = 0; it < 200; ++it) {
          const double mid = 0.5 * (lo + hi);
          (d.beam_law.Elastic(mid) < W ? lo : hi) = mid;
        }
      }
      const double xi = W > 0 ? 0.5 * (lo + hi) : 0.0;
      // Place along the normal through the closest centreline point under x.
      const double off = beam_.half_thickness + d.radius - xi;
      r_[0][3 * i] = sp.cx + off * sp.nx;
      r_[0][3 * i + 1] = sp.cy + off * sp.ny;
      // Velocity of the beam surface under the disk (normally zero).
      r_[1][3 * i + 1] = sp.w_dot;
    }
    if (ClosestPoint(beam_, beam0, r_[0][3 * i], r_[0][3 * i + 1], 2 * d.radius, &sp)) {
      const double xi = beam_.half_thickness + d.radius - sp.dist;
      if (xi > d.radius)
        throw std::runtime_error(Where(i, 0) + " starts inside the beam by more than its radius");
      in_contact_[i] = xi > 0;
    }
  }
  // Initial accelerations (Verlet) / scaled derivatives (Gear).
  Eigen::VectorXd load;
  int c;
  double mo;
  ComputeForces(r_[0], r_[1], beam0, false, 0.0, &acc_, &load, &c, &mo);
  if (gear_) {
    r_[1] *= h_;
    r_[2] = acc_ * (h_ * h_ / 2);
    for (int k = 3; k < 6; ++k) r_[k].setZero();
  }
}

Eigen::VectorXd DemSystem::CurrentLoad(const BeamKinematics& beam) {
  Eigen::VectorXd acc, load;
  int c;
  double mo;
  ComputeForces(r_[0], velocity(), beam, false, 0.0, &acc, &load, &c, &mo);
  return load;
}

void DemSystem::ComputeForces(const Eigen::VectorXd& X, const Eigen::VectorXd& V,
                              const BeamKinematics& beam, bool compliant, double t,
                              Eigen::VectorXd* acc, Eigen::VectorXd* load, int* contacts,
                              double* max_overlap) {
  const int n = num_disks();
  acc->setZero(3 * n);
  load->setZero(2 * beam_.num_nodes());
  *contacts = 0;
  *max_overlap = 0;
  struct C {
    int disk;
    SurfacePoint sp;
    double xi, xi_dot;
  };
  std::vector<C> cs;
  for (int i = 0; i < n; ++i) {
    const Disk& d = disks_[i];
    (*acc)[3 * i + 1] = -g_;  // gravity (SPEC §1, paper eq. 1)
    SurfacePoint sp;
    if (!ClosestPoint(beam_, beam, X[3 * i], X[3 * i + 1], d.radius + beam_.half_thickness, &sp))
      continue;
    const double xi = beam_.half_thickness + d.radius - sp.dist;
    if (xi <= 0) continue;
    // Approach rate: normal velocity of the beam surface minus that of the disk (SPEC §2,
    // paper eq. 11; the normal component of w x r vanishes for a disk).
    const double xi_dot = sp.ny * sp.w_dot - (sp.nx * V[3 * i] + sp.ny * V[3 * i + 1]);
    cs.push_back({i, sp, xi, xi_dot});
  }
  std::vector<double> f(cs.size(), 0.0);
  if (!compliant || beam_.compliance.size() == 0) {
    for (size_t c = 0; c < cs.size(); ++c)
      f[c] = disks_[cs[c].disk].beam_law.Force(cs[c].xi, cs[c].xi_dot);
  } else if (!cs.empty()) {
    // Implicit in the beam: xi_c(f) = xi_free_c - sum_d g_cd f_d, rates likewise with the
    // integrator's velocity factor. g_cd = n_y,c n_y,d N_c^T G N_d.
    const int m = static_cast<int>(cs.size());
    Eigen::MatrixXd gm(m, m);
    for (int a = 0; a < m; ++a)
      for (int b = 0; b < m; ++b) {
        double s = 0;
        for (int i = 0; i < 4; ++i)
          for (int j = 0; j < 4; ++j)
            s += cs[a].sp.N[i] * cs[b].sp.N[j] *
                 beam_.compliance(2 * cs[a].sp.element + i, 2 * cs[b].sp.element + j);
        gm(a, b) = s * cs[a].sp.ny * cs[b].sp.ny;
      }
    const double cv = beam_.velocity_factor;
    auto residual = [&](const Eigen::VectorXd& F, Eigen::VectorXd* r, Eigen::MatrixXd* J) {
      Eigen::VectorXd dxi = gm * F;
      r->resize(m);
      J->setIdentity(m, m);
      for (int a = 0; a < m; ++a) {
        const Hertz2D& law = disks_[cs[a].disk].beam_law;
        const double xi = cs[a].xi - dxi[a];
        const double xd = cs[a].xi_dot - cv * dxi[a];
        double fa = 0, dfdxi = 0, dfdxd = 0;
        if (xi > 0) {
          fa = law.Force(xi, xd);
          if (fa > 0 || law.attraction) {
            dfdxi = law.Stiffness(xi);
            dfdxd = law.Damping(xi);
          }
        }
        (*r)[a] = F[a] - fa;
        J->row(a) += (dfdxi + cv * dfdxd) * gm.row(a);
      }
    };
    if (m == 1) {
      // Scalar: r(F) is strictly increasing, root in [0, F_trial]: safeguarded Newton.
      Eigen::VectorXd F(1), r;
      Eigen::MatrixXd J;
      double lo = 0, hi = disks_[cs[0].disk].beam_law.Force(cs[0].xi, cs[0].xi_dot);
      F[0] = 0;
      residual(F, &r, &J);
      if (r[0] < 0) {
        F[0] = hi;
        for (int it = 0; it < 200; ++it) {
          residual(F, &r, &J);
          if (r[0] > 0)
            hi = F[0];
          else
            lo = F[0];
          double Fn = F[0] - r[0] / J(0, 0);
          if (!(Fn > lo && Fn < hi)) Fn = 0.5 * (lo + hi);
          if (std::fabs(Fn - F[0]) <= 1e-14 * std::fabs(Fn) || hi - lo <= 1e-15 * hi) {
            F[0] = Fn;
            break;
          }
          F[0] = Fn;
        }
      } else {
        F[0] = 0;
      }
      f[0] = F[0];
    } else {
      Eigen::VectorXd F = Eigen::VectorXd::Zero(m), r;
      Eigen::MatrixXd J;
      bool ok = false;
      for (int it = 0; it < 100 && !ok; ++it) {
        residual(F, &r, &J);
        Eigen::VectorXd dF = J.partialPivLu().solve(r);
        F = (F - dF).cwiseMax(0.0);
        ok = dF.norm() <= 1e-12 * (F.norm() + 1e-300);
      }
      if (!ok)
        throw std::runtime_error("compliant contact solve did not converge at t = " +
                                 std::to_string(t) + " s (" + std::to_string(m) + " contacts)");
      for (int a = 0; a < m; ++a) f[a] = F[a];
    }
  }
  for (size_t c = 0; c < cs.size(); ++c) {
    const C& k = cs[c];
    const Disk& d = disks_[k.disk];
    double xi = k.xi;
    if (compliant && beam_.compliance.size() != 0) {
      double s = 0;  // overlap actually reached with the beam's response
      for (size_t e = 0; e < cs.size(); ++e) {
        double ge = 0;
        for (int i = 0; i < 4; ++i)
          for (int j = 0; j < 4; ++j)
            ge += k.sp.N[i] * cs[e].sp.N[j] *
                  beam_.compliance(2 * k.sp.element + i, 2 * cs[e].sp.element + j);
        s += ge * k.sp.ny * cs[e].sp.ny * f[e];
      }
      xi -= s;
    }
    if (xi > d.radius * scene_.dem.max_overlap_fraction || xi >= d.beam_law.MaxOverlap())
      throw std::runtime_error("blow-up: " + Where(k.disk, t) + " overlaps the beam by " +
                               std::to_string(xi) + " m (limit " +
                               std::to_string(d.radius * scene_.dem.max_overlap_fraction) + " m)");
    *max_overlap = std::max(*max_overlap, xi);
    if (f[c] > 0 || xi > 0) ++*contacts;
    // Force on the disk along n; reaction on the beam, vertical component, as consistent
    // nodal loads with the Hermite shape functions (SPEC §2). The horizontal component has
    // no beam DOF to go to (no axial DOF) and is taken by the supports.
    (*acc)[3 * k.disk] += f[c] * k.sp.nx / d.mass;
    (*acc)[3 * k.disk + 1] += f[c] * k.sp.ny / d.mass;
    const double fy = -f[c] * k.sp.ny;
    for (int i = 0; i < 4; ++i) (*load)[2 * k.sp.element + i] += fy * k.sp.N[i];
  }
}

void DemSystem::StepVerlet(double t, const BeamKinematics& beam, bool compliant,
                           Eigen::VectorXd* load, int* contacts, double* max_overlap) {
  r_[0] += h_ * r_[1] + (0.5 * h_ * h_) * acc_;
  Eigen::VectorXd vpred = r_[1] + h_ * acc_, acc;
  ComputeForces(r_[0], vpred, beam, compliant, t, &acc, load, contacts, max_overlap);
  r_[1] += (0.5 * h_) * (acc_ + acc);
  acc_ = acc;
}

void DemSystem::StepGear(double t, const BeamKinematics& beam, bool compliant,
                         Eigen::VectorXd* load, int* contacts, double* max_overlap) {
  // Predictor: Taylor series in the scaled derivatives (Pascal triangle).
  for (int k = 0; k < 5; ++k)
    for (int j = 5; j > k; --j) r_[j - 1] += r_[j];
  Eigen::VectorXd acc;
  ComputeForces(r_[0], r_[1] / h_, beam, compliant, t, &acc, load, contacts, max_overlap);
  const Eigen::VectorXd corr = acc * (0.5 * h_ * h_) - r_[2];
  for (int k = 0; k < 6; ++k) r_[k] += kGear[k] * corr;
}

WindowResult DemSystem::Window(double t_start, const BeamWindow& bw) {
  WindowResult res;
  res.load = Eigen::VectorXd::Zero(2 * beam_.num_nodes());
  Eigen::VectorXd load;
  BeamKinematics k;
  for (int j = 1; j <= substeps_; ++j) {
    const double tau = j * h_, t = t_start + tau;
    const bool compliant = bw.compliant;
    if (compliant) {
      k = bw.free_end;
    } else {  // explicit: the start state carried on with its velocity
      k.u = bw.start.u + tau * bw.start.v;
      k.v = bw.start.v;
    }
    int c = 0;
    double mo = 0;
    if (gear_)
      StepGear(t, k, compliant, &load, &c, &mo);
    else
      StepVerlet(t, k, compliant, &load, &c, &mo);
    res.load += load;
    res.max_overlap = std::max(res.max_overlap, mo);
    res.beam_contacts = c;
    CheckFinite(t);
    // Contact events, at DEM-step resolution.
    for (int i = 0; i < num_disks(); ++i) {
      SurfacePoint sp;
      bool now = false;
      if (ClosestPoint(beam_, k, r_[0][3 * i], r_[0][3 * i + 1], disks_[i].radius, &sp))
        now = beam_.half_thickness + disks_[i].radius - sp.dist > 0;
      if (compliant && c == 0) now = false;
      if (now != static_cast<bool>(in_contact_[i])) {
        events_.push_back({t, now ? 2 : 1, i});
        in_contact_[i] = now;
      }
    }
  }
  res.load /= substeps_;
  return res;
}

void DemSystem::CheckFinite(double t) const {
  for (int i = 0; i < num_disks(); ++i)
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(r_[0][3 * i + k]) || !std::isfinite(r_[1][3 * i + k]))
        throw std::runtime_error("blow-up: non-finite state of " + Where(i, t));
}

std::vector<ContactEvent> DemSystem::TakeEvents() {
  std::vector<ContactEvent> e;
  e.swap(events_);
  return e;
}

}  // namespace gleb::dem
