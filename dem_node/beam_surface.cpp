#include "dem_node/beam_surface.hpp"

#include <algorithm>
#include <cmath>

namespace gleb::dem {

void Hermite(double s, double l, double N[4], double dN[4], double ddN[4]) {
  const double x = s / l, x2 = x * x, x3 = x2 * x;
  N[0] = 1 - 3 * x2 + 2 * x3;
  N[1] = l * (x - 2 * x2 + x3);
  N[2] = 3 * x2 - 2 * x3;
  N[3] = l * (-x2 + x3);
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

bool ClosestPoint(const BeamGeometry& g, const BeamKinematics& k, double px, double py,
                  double reach, SurfacePoint* out) {
  const int ne = g.num_nodes() - 1;
  const double lo = px - reach, hi = px + reach;
  // Elements are sorted by x: find the first one that can be in reach.
  auto it = std::upper_bound(g.x.begin(), g.x.end(), lo);
  int e0 = std::max(0, static_cast<int>(it - g.x.begin()) - 1);
  bool found = false;
  double best = 0;
  for (int e = e0; e < ne && g.x[e] <= hi; ++e) {
    const double xa = g.x[e], l = g.x[e + 1] - xa;
    double s = std::clamp(px - xa, 0.0, l), N[4];
    // Newton on d/ds |p - c(s)|^2 / 2 = -(px - X) - (py - w) w' = 0, clamped to the element.
    for (int it2 = 0; it2 < 20; ++it2) {
      Local c = Eval(k.u, e, s, l, N);
      const double gs = -(px - xa - s) - (py - c.w) * c.dw;
      const double hs = 1 + c.dw * c.dw - (py - c.w) * c.ddw;
      if (hs <= 0) break;
      const double sn = std::clamp(s - gs / hs, 0.0, l);
      const bool done = std::fabs(sn - s) < 1e-15 * l + 1e-300;
      s = sn;
      if (done) break;
    }
    Local c = Eval(k.u, e, s, l, N);
    const double dx = px - (xa + s), dy = py - c.w;
    const double d = std::hypot(dx, dy);
    if (!found || d < best) {
      found = true;
      best = d;
      out->element = e;
      out->s = s;
      std::copy(N, N + 4, out->N);
      out->cx = xa + s;
      out->cy = c.w;
      out->dist = d;
      if (d > 0) {
        out->nx = dx / d;
        out->ny = dy / d;
      } else {
        out->nx = 0;
        out->ny = 1;
      }
      double wd = 0;
      for (int i = 0; i < 4; ++i) wd += N[i] * k.v[2 * e + i];
      out->w_dot = wd;
    }
  }
  return found;
}

}  // namespace gleb::dem
