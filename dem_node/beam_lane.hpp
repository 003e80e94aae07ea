#pragma once
/// The closest point of the beam's centreline to one disk centre, as one lane of a vectorized
/// loop: branch-free, with every load unconditional (indices are computed, never chosen
/// between loads), so that GCC vectorizes the loops that inline it (BeamSurface::ClosestBatch
/// and the disk–beam contact kernel, dem_node/pair_kernel.hpp). The files that use it are
/// built without FMA contraction, so every instruction set gives the same numbers.
#include <algorithm>
#include <cmath>

namespace gleb::dem {

/// One Newton step on d/ds |p - c(s)|^2 / 2 = -(px - X) - (py - w) w' = 0 for the cubic
/// w = c0 + c1 s + c2 s^2 + c3 s^3 of the element [xa, xa + l], clamped to it; s unchanged
/// where the distance is not convex (then the search stops there).
inline double NewtonStep(double c0, double c1, double c2, double c3, double xa, double l, double px,
                         double py, double s) {
  const double w = c0 + s * (c1 + s * (c2 + s * c3));
  const double dw = c1 + s * (2 * c2 + s * 3 * c3);
  const double ddw = 2 * c2 + s * 6 * c3;
  const double gs = -(px - xa - s) - (py - w) * dw;
  const double hs = 1 + dw * dw - (py - w) * ddw;
  const double t = s - gs / (hs > 0 ? hs : 1.0);
  const double sn = t < 0 ? 0.0 : t > l ? l : t;
  return hs > 0 ? sn : s;
}

/// A prepared beam on a uniform mesh, as the lanes see it (BeamSurface::lane_geometry).
struct LaneGeometry {
  const double* gx;  ///< node positions
  /// Per element (stride 8): the 4 coefficients of w at tau = 0, the 4 of w_dot; w at tau is
  /// their sum with tau times the rates' (BeamSurface::SetTime).
  const double* c;
  const double* wn;   ///< per element: an upper bound of w over its neighbours
  double x0, xn, il;  ///< the beam's ends, 1 / element length
  double tau;
  int ne;  ///< elements
};

/// The raw closest point of one centre: element, local coordinate, centreline height, offset
/// of the centre and its square; full: the full search must decide instead.
struct LanePoint {
  int e;
  double xa, l, s, w, dx, dy, d2;
  double v0, v1, v2, v3;  ///< the element's w_dot cubic
  bool full;
};

inline __attribute__((always_inline)) LanePoint BatchLane(const LaneGeometry& g, double p, double q,
                                                          double reach) {
  const double* __restrict gx = g.gx;
  const double* __restrict cc = g.c;
  const double* __restrict wn = g.wn;
  const int ne = g.ne;
  // The element holding p (clamped in double, then in int: a select feeding the conversion
  // does not vectorize). A centre on a node or beyond the ends (where rounding could pick
  // another element than upper_bound would) goes to the full search.
  const double f = (p - g.x0) * g.il;
  const int et = static_cast<int>(std::min(std::max(f, -1.0), static_cast<double>(ne - 1)));
  const int e = et < 0 ? 0 : et;
  const double xa = gx[e], xb = gx[e + 1], l = xb - xa;
  const bool off = !(xa < p) | !(p < xb);
  const int k = 8 * e;
  const double v0 = cc[k + 4], v1 = cc[k + 5], v2 = cc[k + 6], v3 = cc[k + 7];
  const double tau = g.tau;
  const double c0 = cc[k] + tau * v0, c1 = cc[k + 1] + tau * v1, c2 = cc[k + 2] + tau * v2,
               c3 = cc[k + 3] + tau * v3;
  // Newton from the vertical projection with the full search's stopping test
  // (BeamSurface::ClosestRaw): where the second step still moves s by 1e-8 l or more, the full
  // search decides. On a beam of small slopes (the layers) that never happens: from the
  // vertical projection the first step already lands within rounding. The second step is a
  // chord step (the first step's 1 / h, no second division), and w at its end is w + w' ds:
  // the step is below 1e-8 l, so the chord's error (|1 - h1 / h0| times the first step's
  // error) and the Taylor remainder (w'' ds^2 / 2) are far under the rounding of the position.
  // The chord step does not test convexity again at s1 (the full search would stop there if
  // h(s1) <= 0): where h changes sign between s0 and s1, a centre near the centre of curvature,
  // the closest point is ill-conditioned and the two may differ by the last step, < 1e-8 l.
  // (Testing h(s1) too, as a fallback to the full search, cost ~1 % of the 159-disk step.)
  const double s0 = std::clamp(p - xa, 0.0, l);
  const double w0 = c0 + s0 * (c1 + s0 * (c2 + s0 * c3));
  const double dw0 = c1 + s0 * (2 * c2 + s0 * 3 * c3);
  const double ddw0 = 2 * c2 + s0 * 6 * c3;
  const double h0 = 1 + dw0 * dw0 - (q - w0) * ddw0;
  const bool convex = h0 > 0;  // otherwise the search stops at s0, as the full search does
  const double ih = 1.0 / (convex ? h0 : 1.0);
  const double g0 = -(p - xa - s0) - (q - w0) * dw0;
  const double t1 = s0 - g0 * ih;
  const double s1 = convex ? (t1 < 0 ? 0.0 : t1 > l ? l : t1) : s0;
  const double w1 = c0 + s1 * (c1 + s1 * (c2 + s1 * c3));
  const double dw1 = c1 + s1 * (2 * c2 + s1 * 3 * c3);
  const double g1 = -(p - xa - s1) - (q - w1) * dw1;
  const double t2 = s1 - g1 * ih;
  const double s = convex ? (t2 < 0 ? 0.0 : t2 > l ? l : t2) : s1;
  const double w = w1 + dw1 * (s - s1);
  const bool slow = !(std::fabs(s - s1) < 1e-8 * l);
  const double dx = p - (xa + s), dy = q - w, d2 = dx * dx + dy * dy;
  // A neighbour element in reach whose bound beats d2 might hold a closer point, and a reach
  // longer than an element (more than the two neighbours in reach) is unusual: both go to the
  // full search.
  const double gl = p - xa, gr = xb - p, u = std::max(q - wn[e], 0.0);
  const bool left = (e > 0) & (p - reach < xa) & (gl * gl + u * u < d2);
  const bool right = (e + 1 < ne) & (p + reach >= xb) & (gr * gr + u * u < d2);
  const bool full = left | right | off | slow | (reach >= l);
  return {e, xa, l, s, w, dx, dy, d2, v0, v1, v2, v3, full};
}

}  // namespace gleb::dem
