#include "dem_node/compliant_contact_solver.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace gleb::dem {

namespace {

/// The fallback for several contacts when projected Newton does not settle: it cycles when
/// contacts open and close between iterations, and it cannot converge where the root is a jump
/// of the law (the 2D Hertz dashpot coefficient cn(xi) tends to a positive value as xi -> 0+,
/// so a contact closing fast has a force that jumps from cn(0+) xi_dot to 0 at zero overlap).
/// With psi_a(g) the law at the overlap and rate that g = (gm F)_a leaves (non-increasing in
/// g), the forces solve gm F in psi^-1(F): they minimise the convex Q(F) = F^T gm F / 2 +
/// sum_a E_a(F_a), E_a' = -psi_a^-1 (set-valued at a jump), gm = B G B^T positive
/// semidefinite. Nonlinear Gauss–Seidel is exact coordinate descent on Q, which converges for
/// a smooth convex part plus a separable convex part (Tseng 2001, J. Optim. Theory Appl.
/// 109:475); each coordinate step is the scalar root of F_a - psi_a(gm_aa F_a + sum_b!=a gm_ab
/// F_b), increasing in F_a and bracketed by [0, psi_a(rest)] (at a jump: the jump itself),
/// found by Illinois false position from that bracket. Converged when a sweep changes no force by
/// more than 1e-13 of the largest; false after 1000 sweeps.
template <class Force>
bool GaussSeidel(const Eigen::MatrixXd& gm, const Force& force, Eigen::VectorXd* Fio) {
  const int m = static_cast<int>(gm.rows());
  Eigen::VectorXd F = Fio->cwiseMax(0.0);
  if (!F.allFinite()) F.setZero();
  Eigen::VectorXd g = gm * F;  // kept up to date
  for (int sweep = 0; sweep < 1000; ++sweep) {
    double change = 0;
    for (int a = 0; a < m; ++a) {
      const double rest = g[a] - gm(a, a) * F[a];
      auto r = [&](double x) { return x - force(a, rest + gm(a, a) * x); };
      // The root of r, increasing, in [0, psi_a(rest)], by a search that starts from that
      // bracket every time, so that the result is a function of `rest` alone (a secant search
      // started from the previous F ends where its path led, and the sweeps can then cycle at
      // the 1e-8 level).
      double lo = 0, hi = force(a, rest), x;
      double rlo = r(lo), rhi;
      if (rlo >= 0) {
        x = 0;
      } else if ((rhi = r(hi)) > 0) {
        // Illinois false position from the same bracket: as bisection, a function of `rest`
        // alone, in a few evaluations where the law is smooth (bisection's 50 at a jump).
        int side = 0;
        for (int it = 0; it < 200 && hi - lo > 1e-15 * hi; ++it) {
          double mid = lo - rlo * (hi - lo) / (rhi - rlo);
          if (!(mid > lo && mid < hi)) mid = 0.5 * (lo + hi);
          const double rm = r(mid);
          if (rm > 0) {
            hi = mid, rhi = rm;
            if (side == 1) rlo *= 0.5;
            side = 1;
          } else if (rm < 0) {
            lo = mid, rlo = rm;
            if (side == -1) rhi *= 0.5;
            side = -1;
          } else {
            lo = hi = mid;
          }
        }
        x = 0.5 * (lo + hi);
      } else {
        x = hi;
      }
      const double dx = x - F[a];
      if (dx != 0) {
        g += dx * gm.col(a);
        F[a] = x;
      }
      change = std::max(change, std::fabs(dx));
    }
    if (change <= 1e-13 * F.lpNorm<Eigen::Infinity>()) {
      *Fio = F;
      return true;
    }
  }
  *Fio = F;
  return false;
}

}  // namespace

CompliantSolution CompliantContactSolver::Solve(const std::vector<CompliantContact>& cs,
                                                const Eigen::MatrixXd& G, double velocity_factor,
                                                NormalLawFn law, const ModelConst& mc, double t,
                                                double displacement_scale,
                                                const Eigen::VectorXd* warm) {
  const int m = static_cast<int>(cs.size());
  CompliantSolution out;
  out.dxi.assign(m, 0.0);
  out.normal.resize(m);
  if (m == 0) return out;
  // g_cd = n_y,c n_y,d N_c^T G N_d (docs/coupling.md).
  Eigen::MatrixXd gm(m, m);
  for (int a = 0; a < m; ++a)
    for (int b = 0; b < m; ++b) {
      double s = 0;
      for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j)
          s += cs[a].sp->N[i] * cs[b].sp->N[j] *
               G(2 * cs[a].sp->element + i, 2 * cs[b].sp->element + j);
      gm(a, b) = s * cs[a].sp->ny * cs[b].sp->ny;
    }
  // The beam takes su (gm F) off the overlaps and cv (gm F) off their rates; su = 1 (one DEM
  // step per window) keeps the very operations of the single-rate scheme.
  const double cv = velocity_factor, su = displacement_scale;
  const bool unit = su == 1.0;
  auto eval = [&](const Eigen::VectorXd& F, Eigen::VectorXd* r, Eigen::MatrixXd* J) {
    const Eigen::VectorXd g = gm * F;
    r->resize(m);
    J->setIdentity(m, m);
    for (int a = 0; a < m; ++a) {
      const double d = unit ? g[a] : su * g[a];
      const double xi = cs[a].xi - d, xd = cs[a].xi_dot - cv * g[a];
      double fa = 0, slope = 0;
      if (xi > 0) {
        const NormalOut o = law(cs[a].pc, mc, xi, xd);
        fa = o.fn;
        if (fa > 0 || mc.attraction) slope = (unit ? o.kn : o.kn * su) + cv * o.cn;
      }
      (*r)[a] = F[a] - fa;
      J->row(a) += slope * gm.row(a);
    }
  };
  // The force law at the overlap and rate that forces F leave: psi_a(F) (contact a alone).
  auto force = [&](int a, double ga) {
    const double xi = cs[a].xi - (unit ? ga : su * ga);
    return xi > 0 ? law(cs[a].pc, mc, xi, cs[a].xi_dot - cv * ga).fn : 0.0;
  };
  Eigen::VectorXd F = Eigen::VectorXd::Zero(m), res;
  Eigen::MatrixXd J;
  if (m == 1) {
    // Scalar: the residual increases strictly with F; root in [0, F_trial].
    double lo = 0, hi = law(cs[0].pc, mc, cs[0].xi, cs[0].xi_dot).fn;
    eval(F, &res, &J);
    if (res[0] < 0) {
      F[0] = hi;
      for (int it = 0; it < 200; ++it) {
        eval(F, &res, &J);
        (res[0] > 0 ? hi : lo) = F[0];
        double Fn = F[0] - res[0] / J(0, 0);
        if (!(Fn > lo && Fn < hi)) Fn = 0.5 * (lo + hi);
        const bool done = std::fabs(Fn - F[0]) <= 1e-14 * std::fabs(Fn) || hi - lo <= 1e-15 * hi;
        F[0] = Fn;
        if (done) break;
      }
    }
  } else {
    bool ok = false;
    if (warm && warm->size() == m) F = *warm;
    for (int it = 0; it < 100 && !ok && !warm; ++it) {
      eval(F, &res, &J);
      const Eigen::VectorXd dF = J.partialPivLu().solve(res);
      F = (F - dF).cwiseMax(0.0);
      ok = dF.norm() <= 1e-12 * (F.norm() + 1e-300);
    }
    if (!ok) ok = GaussSeidel(gm, force, &F);
    if (!ok) {
      std::ostringstream o;
      o.precision(9);
      o << t;
      throw std::runtime_error("compliant contact solve did not converge at t = " + o.str() +
                               " s (" + std::to_string(m) + " disk-beam contacts)");
    }
  }
  const Eigen::VectorXd g = gm * F;
  for (int a = 0; a < m; ++a) {
    const double d = unit ? g[a] : su * g[a];
    out.dxi[a] = d;
    const double xi = cs[a].xi - d;
    out.normal[a] = xi > 0 ? law(cs[a].pc, mc, xi, cs[a].xi_dot - velocity_factor * g[a])
                           : NormalOut{0, 0, 0, 0};
    out.normal[a].fn = F[a];  // the solved force (equal to the law at the solved overlap)
  }
  return out;
}

BandedCompliantSolver::~BandedCompliantSolver() = default;

BandedCompliantSolver::BandedCompliantSolver(const Eigen::MatrixXd& G) {
  const int n = static_cast<int>(G.rows());
  if (n == 0 || G.cols() != n || !G.allFinite()) return;
  const double gmax = G.cwiseAbs().maxCoeff();
  if (!(gmax > 0) || (G - G.transpose()).cwiseAbs().maxCoeff() > 1e-12 * gmax) return;
  free_.assign(n, -1);
  std::vector<int> dofs;
  for (int i = 0; i < n; ++i)
    if (G(i, i) > 0) free_[i] = static_cast<int>(dofs.size()), dofs.push_back(i);
  nf_ = static_cast<int>(dofs.size());
  Eigen::MatrixXd Gf(nf_, nf_);
  for (int i = 0; i < nf_; ++i)
    for (int j = 0; j < nf_; ++j) Gf(i, j) = G(dofs[i], dofs[j]);
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(Gf);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return;
  const Eigen::MatrixXd A = ldlt.solve(Eigen::MatrixXd::Identity(nf_, nf_));
  if (!A.allFinite() || (A.diagonal().array() <= 0).any()) return;
  for (int j = 0; j < nf_; ++j)
    for (int i = j + 1; i < nf_; ++i)
      if (std::fabs(A(i, j)) > 1e-10 * std::sqrt(A(i, i) * A(j, j))) band_ = std::max(band_, i - j);
  if (band_ > 8) return;
  // The lower band, column by column; A + B^T S B keeps this pattern (a contact's 4 DOFs are
  // within 3 of each other, so the band is at least 3).
  band_ = std::max(band_, 3);
  col_.assign(nf_ + 1, 0);
  for (int j = 0; j < nf_; ++j) {
    col_[j] = static_cast<int>(a_.size());
    for (int i = j; i <= std::min(j + band_, nf_ - 1); ++i) a_.push_back(0.5 * (A(i, j) + A(j, i)));
  }
  col_[nf_] = static_cast<int>(a_.size());
  for (const double v : a_) amax_ = std::max(amax_, std::fabs(v));
  h_.resize(a_.size());
  ok_ = true;
}

bool BandedCompliantSolver::Factor() {
  // In place: h_ (lower band by columns) becomes L with H = L L^T; H(i, j) at
  // h_[col_[j] + i - j] for j <= i <= j + band_.
  double* L = h_.data();
  for (int j = 0; j < nf_; ++j) {
    double* cj = L + col_[j];
    for (int k = std::max(0, j - band_); k < j; ++k) {
      const double* ck = L + col_[k];
      const double ljk = ck[j - k];
      const int iend = std::min(k + band_, nf_ - 1);
      for (int i = j; i <= iend; ++i) cj[i - j] -= ck[i - k] * ljk;
    }
    if (!(cj[0] > 0)) return false;
    const double piv = std::sqrt(cj[0]);
    cj[0] = piv;
    for (int i = 1; i < col_[j + 1] - col_[j]; ++i) cj[i] /= piv;
  }
  return true;
}

void BandedCompliantSolver::Solve(const Eigen::VectorXd& r, Eigen::VectorXd* x) const {
  const double* L = h_.data();
  *x = r;
  double* z = x->data();
  for (int j = 0; j < nf_; ++j) {  // L z = r, by columns
    const double* cj = L + col_[j];
    z[j] /= cj[0];
    for (int i = 1; i < col_[j + 1] - col_[j]; ++i) z[j + i] -= cj[i] * z[j];
  }
  for (int j = nf_ - 1; j >= 0; --j) {  // L^T x = z
    const double* cj = L + col_[j];
    double v = z[j];
    for (int i = 1; i < col_[j + 1] - col_[j]; ++i) v -= cj[i] * z[j + i];
    z[j] = v / cj[0];
  }
}

void BandedCompliantSolver::MulA(const Eigen::VectorXd& x, Eigen::VectorXd* y) const {
  y->setZero(nf_);
  for (int j = 0; j < nf_; ++j) {
    const double* a = a_.data() + col_[j];
    (*y)[j] += a[0] * x[j];
    for (int k = 1; k < col_[j + 1] - col_[j]; ++k) {
      (*y)[j + k] += a[k] * x[j];
      (*y)[j] += a[k] * x[j + k];
    }
  }
}

bool BandedCompliantSolver::Solve(const std::vector<CompliantContact>& cs, double cv,
                                  NormalLawFn law, const ModelConst& mc, double su,
                                  CompliantSolution* out, Eigen::VectorXd* warm) {
  if (!ok_ || mc.attraction) return false;
  const int m = static_cast<int>(cs.size());
  // Contact a's row of B: b[a][q] = n_y N_q on free DOF idx[a][q] (-1: a clamped DOF).
  std::vector<std::array<int, 4>> idx(m);
  std::vector<std::array<double, 4>> b(m);
  for (int a = 0; a < m; ++a)
    for (int q = 0; q < 4; ++q) {
      const int d = 2 * cs[a].sp->element + q;
      idx[a][q] = d < static_cast<int>(free_.size()) ? free_[d] : -1;
      b[a][q] = cs[a].sp->ny * cs[a].sp->N[q];
    }
  auto rowdot = [&](int a, const Eigen::VectorXd& v) {
    double s = 0;
    for (int q = 0; q < 4; ++q)
      if (idx[a][q] >= 0) s += b[a][q] * v[idx[a][q]];
    return s;
  };
  // psi_a(g): the law at the overlap and rate that the beam's answer g leaves; slope -dpsi/dg.
  auto psi = [&](int a, double g, double* slope) {
    const double xi = cs[a].xi - su * g;
    if (!(xi > 0)) {
      if (slope) *slope = 0;
      return 0.0;
    }
    const NormalOut o = law(cs[a].pc, mc, xi, cs[a].xi_dot - cv * g);
    // -dpsi/dg: the stiffness, the dashpot, and the dashpot coefficient's own change with xi
    if (slope) *slope = o.fn > 0 ? su * (o.kn + o.dcn * (cs[a].xi_dot - cv * g)) + cv * o.cn : 0.0;
    return o.fn;
  };
  // A contact whose law jumps at zero overlap (psi(g0-) = J > 0, psi(g0+) = 0, g0 = xi / su)
  // may rest at the jump: xi = 0 with a force in [0, J] (the potential has a kink there and
  // Newton stalls against it). Such a contact is pinned: the constraint g = g0 with its force
  // lambda as the multiplier, found with the rest; unpinned when lambda leaves [0, J].
  std::vector<char> pinned(m, 0);
  std::vector<int> pins;
  Eigen::VectorXd lambda = Eigen::VectorXd::Zero(m);
  auto g0 = [&](int a) { return cs[a].xi / su; };
  auto jump = [&](int a) {  // the law just before zero overlap
    return law(cs[a].pc, mc, 1e-300 + 1e-16 * cs[a].xi, cs[a].xi_dot - cv * g0(a)).fn;
  };
  // Started from the last solve's beam answer: the loads change little from one DEM step to
  // the next (2 iterations instead of 5 on the layer).
  Eigen::VectorXd& y = y_;
  if (y.size() != nf_) y = Eigen::VectorXd::Zero(nf_);
  Eigen::VectorXd Ay(nf_), R(nf_), R0(nf_), d(nf_), Ad(nf_);
  Eigen::VectorXd F(m), Fold(m), g(m), gd(m), slope(m);
  double* hv = h_.data();
  for (int a = 0; a < m; ++a) g[a] = rowdot(a, y), F[a] = psi(a, g[a], &slope[a]);
  // Not settled: the last iterate's forces start the dense solve's Gauss–Seidel.
  auto fail = [&] {
    if (warm) *warm = F;
    return false;
  };
  auto addB = [&](int a, double f, Eigen::VectorXd* v) {
    for (int p = 0; p < 4; ++p)
      if (idx[a][p] >= 0) (*v)[idx[a][p]] += b[a][p] * f;
  };
  bool done = false;
  double r_prev = HUGE_VAL;
  for (int it = 0; it < 30 && !done; ++it) {
    // R0 = A y - B^T F over the free contacts, R = R0 - B^T lambda over the pinned;
    // H = A + B^T S B over the free contacts.
    MulA(y, &Ay);
    R0 = Ay;
    std::copy(a_.begin(), a_.end(), hv);
    for (int a = 0; a < m; ++a) {
      if (pinned[a]) continue;
      addB(a, -F[a], &R0);
      if (slope[a] == 0) continue;
      for (int p = 0; p < 4; ++p) {
        const int i = idx[a][p];
        if (i < 0) continue;
        for (int q = 0; q < 4; ++q) {
          const int j = idx[a][q];
          if (j < 0 || j > i) continue;  // the lower triangle: (i, j), i >= j
          hv[col_[j] + (i - j)] += slope[a] * b[a][p] * b[a][q];
        }
      }
    }
    R = R0;
    for (const int a : pins) addB(a, -lambda[a], &R);
    // Converged: the beam's equilibrium A y = B^T F holds to roundoff of the loads, and the
    // pinned contacts sit at zero overlap with a force within their jump.
    {
      // the size of the terms: the loads, and A y's products (its roundoff)
      const double scale =
          std::max(F.lpNorm<Eigen::Infinity>(), amax_ * y.lpNorm<Eigen::Infinity>());
      bool pins_ok = true;
      for (const int a : pins)
        pins_ok = pins_ok && std::fabs(g[a] - g0(a)) <= 1e-13 * std::fabs(g0(a)) && lambda[a] >= 0;
      // or, stagnating (no halving) at the roundoff floor of a contact near zero overlap, where
      // the law's slope is unbounded: within 1e-10 after the third iteration.
      const double rn = R.lpNorm<Eigen::Infinity>();
      const bool floor = it >= 3 && rn >= 0.5 * r_prev && rn <= 1e-10 * scale;
      r_prev = rn;
      if (pins_ok && (rn <= 1e-13 * scale || floor)) {
        done = true;
        break;
      }
    }
    if (!Factor()) return fail();
    Solve(R0, &d);
    d = -d;
    if (!pins.empty()) {
      // d = d0 + Z lambda with Z = H^-1 Bk^T, and Bk (y + d) = g0 for the pinned rows.
      const int k = static_cast<int>(pins.size());
      Eigen::MatrixXd Z(nf_, k), C(k, k);
      Eigen::VectorXd rhs(k), col(nf_);
      for (int c = 0; c < k; ++c) {
        col.setZero();
        addB(pins[c], 1.0, &col);
        Eigen::VectorXd z;
        Solve(col, &z);
        Z.col(c) = z;
      }
      for (int r = 0; r < k; ++r) {
        rhs[r] = g0(pins[r]) - rowdot(pins[r], y) - rowdot(pins[r], d);
        for (int c = 0; c < k; ++c) C(r, c) = rowdot(pins[r], Z.col(c));
      }
      const Eigen::VectorXd lam = C.ldlt().solve(rhs);
      d += Z * lam;
      for (int c = 0; c < k; ++c) lambda[pins[c]] = lam[c];
    }
    // phi(alpha) = d^T R(y + alpha d), non-decreasing along the step; phi(0) < 0.
    MulA(d, &Ad);
    const double dAy = d.dot(Ay), dAd = d.dot(Ad);
    for (int a = 0; a < m; ++a) gd[a] = rowdot(a, d);
    auto phi = [&](double al) {
      double s = dAy + al * dAd;
      for (int a = 0; a < m; ++a)
        if (gd[a] != 0) s -= gd[a] * (pinned[a] ? lambda[a] : psi(a, g[a] + al * gd[a], nullptr));
      return s;
    };
    const double p0 = phi(0.0);
    double alpha = 1;
    if (!(p0 < 0)) {
      if (p0 != 0 || d.lpNorm<Eigen::Infinity>() != 0) return fail();
    } else if (const double p1 = phi(1.0); p1 > 0.1 * -p0) {
      // The last point where the potential still falls: Illinois false position on [0, 1].
      double lo = 0, hi = 1, plo = p0, phi_hi = p1;
      int side = 0;
      alpha = 0;
      for (int k = 0; k < 60; ++k) {
        const double x = lo - plo * (hi - lo) / (phi_hi - plo);
        const double px = phi(x);
        if (px <= 0) {
          lo = x, plo = px, alpha = x;
          if (side == -1) phi_hi *= 0.5;
          side = -1;
          if (px >= 0.1 * p0) break;  // within a tenth of the start's slope
        } else {
          hi = x, phi_hi = px;
          if (side == 1) plo *= 0.5;
          side = 1;
        }
        if (hi - lo <= 1e-9) {
          // Stalled against a jump between lo and hi: pin the contacts that cross zero
          // overlap there and whose law jumps.
          for (int a = 0; a < m; ++a) {
            if (pinned[a] || gd[a] == 0) continue;
            const double xl = cs[a].xi - su * (g[a] + lo * gd[a]);
            const double xh = cs[a].xi - su * (g[a] + hi * gd[a]);
            if ((xl > 0) != (xh > 0) && jump(a) > 0) {
              pinned[a] = 1, pins.push_back(a);
              lambda[a] = 0.5 * jump(a);
            }
          }
          break;
        }
      }
      if (!(alpha > 0) && pins.empty()) return fail();
    }
    y += alpha * d;
    Fold = F;
    // Unpin where the multiplier turned negative: the contact opens. Not where it exceeds J:
    // the 2D Hertz dashpot has no true jump (cn ~ 1 / sqrt(ln(4 R / xi)) vanishes as xi -> 0,
    // but only logarithmically), so J depends on how near zero it is taken, and a pinned force
    // above it means a contact at an overlap inside the stalled bracket (<= 1e-9 of the step's
    // change of that overlap) rather than at zero; unpinning it there only cycles.
    for (size_t c = 0; c < pins.size();) {
      const int a = pins[c];
      if (lambda[a] < 0) {
        pinned[a] = 0;
        pins.erase(pins.begin() + static_cast<long>(c));
      } else {
        ++c;
      }
    }
    for (int a = 0; a < m; ++a) {
      g[a] = rowdot(a, y);
      F[a] = pinned[a] ? lambda[a] : psi(a, g[a], &slope[a]);
    }
  }
  if (!done) {
    y.setZero();  // the next solve starts afresh
    return fail();
  }
  out->dxi.assign(m, 0.0);
  out->normal.assign(m, NormalOut{0, 0, 0, 0});
  for (int a = 0; a < m; ++a) {
    const double xi = pinned[a] ? 0.0 : cs[a].xi - su * g[a];
    out->dxi[a] = pinned[a] ? cs[a].xi : su * g[a];
    if (xi > 0) out->normal[a] = law(cs[a].pc, mc, xi, cs[a].xi_dot - cv * g[a]);
    out->normal[a].fn = F[a];
  }
  return true;
}

}  // namespace gleb::dem
