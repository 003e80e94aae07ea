#include "dem_node/beam_surface.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "dem_node/beam_lane.hpp"
#include "dem_node/isa.hpp"

namespace gleb::dem {

void Hermite(double s, double l, double N[4], double dN[4], double ddN[4]) {
  HermiteN(s, l, N);
  const double x = s / l, x2 = x * x;
  dN[0] = (-6 * x + 6 * x2) / l;
  dN[1] = 1 - 4 * x + 3 * x2;
  dN[2] = (6 * x - 6 * x2) / l;
  dN[3] = -2 * x + 3 * x2;
  ddN[0] = (-6 + 12 * x) / (l * l);
  ddN[1] = (-4 + 6 * x) / l;
  ddN[2] = (6 - 12 * x) / (l * l);
  ddN[3] = (-2 + 6 * x) / l;
}

namespace {
struct Local {
  double w, dw, ddw;
};
Local Eval(const Eigen::VectorXd& u, int e, double s, double l, double N[4]) {
  double dN[4], ddN[4];
  Hermite(s, l, N, dN, ddN);
  Local r{0, 0, 0};
  for (int i = 0; i < 4; ++i) {
    const double q = u[2 * e + i];
    r.w += N[i] * q;
    r.dw += dN[i] * q;
    r.ddw += ddN[i] * q;
  }
  return r;
}
}  // namespace

void PointAt(const BeamGeometry& g, const BeamKinematics& k, double x, SurfacePoint* out) {
  const int ne = g.num_nodes() - 1;
  auto it = std::upper_bound(g.x.begin(), g.x.end(), x);
  const int e = std::clamp(static_cast<int>(it - g.x.begin()) - 1, 0, ne - 1);
  const double l = g.x[e + 1] - g.x[e];
  const double s = std::clamp(x - g.x[e], 0.0, l);
  double N[4];
  Local c = Eval(k.u, e, s, l, N);
  const double norm = std::sqrt(1 + c.dw * c.dw);
  out->element = e;
  out->s = s;
  std::copy(N, N + 4, out->N);
  out->cx = g.x[e] + s;
  out->cy = c.w;
  out->nx = -c.dw / norm;
  out->ny = 1 / norm;
  out->dist = 0;
  double wd = 0;
  for (int i = 0; i < 4; ++i) wd += N[i] * k.v[2 * e + i];
  out->w_dot = wd;
}

namespace {
// Hermite cubics in powers of s for elements [0, ne): N0 = 1 - 3 s^2/l^2 + 2 s^3/l^3,
// N1 = s - 2 s^2/l + s^3/l^2, N2 = 3 s^2/l^2 - 2 s^3/l^3, N3 = -s^2/l + s^3/l^2; coefficients
// 4 per element, `stride` apart.
void Cubics(const double* __restrict ils, const double* __restrict q, double* __restrict c,
            int stride, int ne) {
  for (int e = 0; e < ne; ++e) {
    const double il = ils[e], il2 = il * il;
    const double w0 = q[2 * e], t0 = q[2 * e + 1], w1 = q[2 * e + 2], t1 = q[2 * e + 3];
    double* ce = c + stride * e;
    ce[0] = w0;
    ce[1] = t0;
    ce[2] = 3 * (w1 - w0) * il2 - (2 * t0 + t1) * il;
    ce[3] = 2 * (w0 - w1) * il2 * il + (t0 + t1) * il2;
  }
}
}  // namespace

void BeamSurface::SetGeometry(const BeamGeometry& g) {
  const int ne = g.num_nodes() - 1;
  if (g_ == &g && static_cast<int>(wmax_.size()) == std::max(ne, 0) &&
      (ne <= 0 || (g.x[0] == x0_ && g.x[ne] == xn_)))
    return;  // the same geometry
  g_ = &g;
  x0_ = ne > 0 ? g.x[0] : 0, xn_ = ne > 0 ? g.x[ne] : 0;
  c_.resize(8 * static_cast<size_t>(std::max(ne, 0)));
  il_.resize(std::max(ne, 0));
  for (int e = 0; e < ne; ++e) il_[e] = 1 / (g.x[e + 1] - g.x[e]);
  wmax_.resize(std::max(ne, 0));
  wn_.resize(std::max(ne, 0));
  // A uniform mesh finds its first element by division instead of a binary search.
  uniform_l_ = ne > 0 ? (g.x[ne] - g.x[0]) / ne : 0;
  for (int e = 0; e < ne && uniform_l_ > 0; ++e)
    if (std::fabs(g.x[e + 1] - g.x[e] - uniform_l_) > 1e-12 * uniform_l_) uniform_l_ = 0;
}

namespace {
/// Upper bounds of w over elements [0, ne) into wm, and their maximum: the largest Bezier
/// control value of each cubic (convex hull), w0, w0 + l t0 / 3, w1 - l t1 / 3, w1, of the
/// state q, or (q2 not null) of whichever of q and q2 is higher; a margin covers rounding
/// (the bounds only serve to skip elements that cannot hold the closest point).
double Bounds(const double* __restrict x, const double* __restrict q, const double* __restrict q2,
              double* __restrict wm, double* __restrict wn, int ne) {
  for (int e = 0; e < ne; ++e) {
    const double l3 = (x[e + 1] - x[e]) * (1.0 / 3), l = x[e + 1] - x[e];  // (no division)
    const double w0 = q[2 * e], t0 = q[2 * e + 1], w1 = q[2 * e + 2], t1 = q[2 * e + 3];
    double hi = std::max(std::max(w0, w1), std::max(w0 + l3 * t0, w1 - l3 * t1));
    if (q2) {
      const double v0 = q2[2 * e], s0 = q2[2 * e + 1], v1 = q2[2 * e + 2], s1 = q2[2 * e + 3];
      hi = std::max(hi, std::max(std::max(v0, v1), std::max(v0 + l3 * s0, v1 - l3 * s1)));
    }
    wm[e] = hi + 1e-9 * l;
  }
  // And per element the higher bound of its neighbours (its own where it has none).
  for (int e = 0; e < ne; ++e) wn[e] = std::max(wm[e > 0 ? e - 1 : e], wm[e + 1 < ne ? e + 1 : e]);
  double top = wm[0];
  for (int e = 1; e < ne; ++e) top = std::max(top, wm[e]);
  return top;
}
}  // namespace

void BeamSurface::Prepare(const BeamGeometry& g, const BeamKinematics& k) {
  PrepareWindow(g, k.u, k.v, 0, 0);
}

void BeamSurface::PrepareWindow(const BeamGeometry& g, const Eigen::VectorXd& u0,
                                const Eigen::VectorXd& v, double tau_a, double tau_b) {
  SetGeometry(g);
  const int ne = g.num_nodes() - 1;
  if (ne < 1) {
    top_ = -std::numeric_limits<double>::infinity();
    return;
  }
  const double* x = g.x.data();
  Cubics(il_.data(), u0.data(), c_.data(), 8, ne);
  Cubics(il_.data(), v.data(), c_.data() + 4, 8, ne);
  tau_ = tau_a;
  // The control values are linear in tau: the bound of the window is the higher of its ends.
  ua_ = u0 + tau_a * v, ub_ = u0 + tau_b * v;
  top_ = Bounds(x, ua_.data(), ub_.data(), wmax_.data(), wn_.data(), ne);
}

void BeamSurface::SetTime(double tau) { tau_ = tau; }

namespace {

// The closest points of ClosestBatch over candidates [0, m), one BatchLane each (vectorized);
// built for the generic ISA, AVX2 and AVX-512 like the pair loop (same numbers: no FMA
// contraction in this file).
struct BatchArgs {
  const int* idx;
  const double *px, *py, *r;
  double r_add;
  LaneGeometry g;
  RawPoints out;
  int* full;
};

inline __attribute__((always_inline)) void BatchNewton(const BatchArgs& a, int m) {
  const int* __restrict idx = a.idx;
  const double* __restrict px = a.px;
  const double* __restrict py = a.py;
  const double* __restrict rr = a.r;
  int* __restrict eo = a.out.e;
  double* __restrict so = a.out.s;
  double* __restrict d2o = a.out.d2;
  double* __restrict dxo = a.out.dx;
  double* __restrict dyo = a.out.dy;
  double* __restrict wo = a.out.w;
  int* __restrict fo = a.full;
  const LaneGeometry g = a.g;
  const double r_add = a.r_add;
#pragma GCC ivdep
  for (int k = 0; k < m; ++k) {
    const int i = idx[k];
    const LanePoint lp = BatchLane(g, px[i], py[i], rr[i] + r_add);
    fo[k] = lp.full;
    eo[k] = lp.e;
    so[k] = lp.s;
    d2o[k] = lp.d2;
    dxo[k] = lp.dx;
    dyo[k] = lp.dy;
    wo[k] = lp.w;
  }
}
GLEB_ISA_VARIANTS(void, Batch, (const BatchArgs& a, int m), BatchNewton(a, m))

}  // namespace

LaneGeometry BeamSurface::lane_geometry() const {
  const int nn = g_ ? g_->num_nodes() : 0;
  if (nn < 2) return {nullptr, nullptr, nullptr, 0, 0, 0, 0, 0};
  const bool u = uniform_l_ > 0;
  return {g_->x.data(),           c_.data(), wn_.data(),    g_->x[0], g_->x[nn - 1],
          u ? 1 / uniform_l_ : 0, tau_,      u ? nn - 1 : 0};
}

int BeamSurface::ClosestBatch(const int* idx, int m, const double* px, const double* py,
                              const double* r, double r_add, const RawPoints& out,
                              int* fallback) const {
  const BeamGeometry& g = *g_;
  const int ne = g.num_nodes() - 1;
  int nf = 0;
  if (uniform_l_ <= 0 || ne < 1) {
    for (int k = 0; k < m; ++k) fallback[nf++] = k;
    return nf;
  }
  // The flags go into `fallback` itself, which is then compacted in place (nf <= k).
  const BatchArgs a{idx, px, py, r, r_add, lane_geometry(), out, fallback};
  static const auto batch = PickIsa(Batch_generic, Batch_avx2, Batch_avx512);
  batch(a, m);
  for (int k = 0; k < m; ++k)
    if (fallback[k]) fallback[nf++] = k;
  return nf;
}

bool BeamSurface::Closest(double px, double py, double reach, SurfacePoint* out) const {
  int e;
  double s, d2, dx, dy, w;
  const RawPoints p{&e, &s, &d2, &dx, &dy, &w};
  if (!ClosestRaw(px, py, reach, p, 0)) return false;
  Fill(p, 0, out);
  return true;
}

bool BeamSurface::ClosestRaw(double px, double py, double reach, const RawPoints& out,
                             int k) const {
  const BeamGeometry& g = *g_;
  const int ne = g.num_nodes() - 1;
  const double lo = px - reach, hi = px + reach;
  // Elements are sorted by x: find the first one that can be in reach (the one holding lo).
  int e0;
  if (uniform_l_ > 0) {
    e0 = std::clamp(static_cast<int>(std::floor((lo - g.x[0]) / uniform_l_)), 0, ne - 1);
    // Rounding at a node: step to the element upper_bound would give.
    while (e0 > 0 && g.x[e0] > lo) --e0;
    while (e0 + 1 < ne && g.x[e0 + 1] <= lo) ++e0;
  } else {
    auto it = std::upper_bound(g.x.begin(), g.x.end(), lo);
    e0 = std::max(0, static_cast<int>(it - g.x.begin()) - 1);
  }
  int best_e = -1;
  double best_s = 0, best_d2 = 0, best_dx = 0, best_dy = 0, best_w = 0;
  for (int e = e0; e < ne && g.x[e] <= hi; ++e) {
    const double xa = g.x[e], l = g.x[e + 1] - xa;
    // The element's points are no closer than its horizontal gap to px and (for a centre above
    // it) the height of the centre over its highest point: skip it if that bound is no better
    // than the best so far (ties go to the lower element).
    const double gap = px < xa ? xa - px : px > xa + l ? px - xa - l : 0.0;
    const double up = std::max(py - wmax_[e], 0.0);
    if (best_e >= 0 && gap * gap + up * up >= best_d2) continue;
    const double* ce = &c_[8 * e];
    const double c[4] = {ce[0] + tau_ * ce[4], ce[1] + tau_ * ce[5], ce[2] + tau_ * ce[6],
                         ce[3] + tau_ * ce[7]};
    double s = std::clamp(px - xa, 0.0, l);
    for (int it = 0; it < 20; ++it) {
      const double sn = NewtonStep(c[0], c[1], c[2], c[3], xa, l, px, py, s);
      // (sn == s where the distance is not convex: the search stops.) Quadratic convergence: after
      // a step below 1e-8 l the next one would be below 1e-16 l^2 / (radius of curvature), far
      // under the rounding of the position.
      const bool done = std::fabs(sn - s) < 1e-8 * l;
      s = sn;
      if (done) break;
    }
    const double w = c[0] + s * (c[1] + s * (c[2] + s * c[3]));
    const double dx = px - (xa + s), dy = py - w, d2 = dx * dx + dy * dy;
    if (best_e < 0 || d2 < best_d2) {
      best_e = e, best_s = s, best_d2 = d2;
      best_dx = dx, best_dy = dy, best_w = w;
    }
  }
  out.e[k] = best_e;
  out.s[k] = best_s, out.d2[k] = best_d2, out.dx[k] = best_dx, out.dy[k] = best_dy;
  out.w[k] = best_w;
  return best_e >= 0;
}

void BeamSurface::Fill(const RawPoints& p, int k, SurfacePoint* out) const {
  const int e = p.e[k];
  const double s = p.s[k], dx = p.dx[k], dy = p.dy[k];
  const double xa = g_->x[e], l = g_->x[e + 1] - xa, d = std::sqrt(p.d2[k]);
  out->element = e;
  out->s = s;
  HermiteN(s, l, out->N);
  out->cx = xa + s;
  out->cy = p.w[k];
  out->dist = d;
  out->nx = d > 0 ? dx / d : 0.0;
  out->ny = d > 0 ? dy / d : 1.0;
  const double* v = &c_[8 * e + 4];
  out->w_dot = v[0] + s * (v[1] + s * (v[2] + s * v[3]));
}

bool ClosestPoint(const BeamGeometry& g, const BeamKinematics& k, double px, double py,
                  double reach, SurfacePoint* out) {
  BeamSurface b;
  b.Prepare(g, k);
  return b.Closest(px, py, reach, out);
}

}  // namespace gleb::dem
