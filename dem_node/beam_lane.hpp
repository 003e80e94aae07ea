#pragma once
/// The closest point of the beam's centreline to one disk centre, as one lane of a vectorized
/// loop: branch-free, with every load unconditional (indices are computed, never chosen
/// between loads), so that GCC vectorizes the loops that inline it (BeamSurface::ClosestBatch
/// and the disk–beam contact kernel, dem_node/pair_kernel.hpp). The files that use it are
/// built without FMA contraction, so every instruction set gives the same numbers.
#include <algorithm>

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
  const double* gx;   ///< node positions
  const double* c;    ///< per element: 4 coefficients of w, 4 of w_dot (stride 8)
  const double* wm;   ///< per element: an upper bound of w
  double x0, xn, il;  ///< the beam's ends, 1 / element length
  int ne;             ///< elements
};

/// The raw closest point of one centre: element, local coordinate, centreline height, offset
/// of the centre and its square; full: the full search must decide instead.
struct LanePoint {
  int e;
  double xa, l, s, w, dx, dy, d2;
  bool full;
};

inline __attribute__((always_inline)) LanePoint BatchLane(const LaneGeometry& g, double p, double q,
                                                          double reach) {
  const double* __restrict gx = g.gx;
  const double* __restrict cc = g.c;
  const double* __restrict wm = g.wm;
  const int ne = g.ne;
  // The element holding p (as upper_bound would pick it; clamped in double, then in int: a
  // select feeding the conversion does not vectorize), then Newton from the vertical
  // projection, a fixed three iterations: from that start the error after two is already far
  // below rounding (quadratic convergence; see BeamSurface::ClosestRaw).
  const double f = (p - g.x0) * g.il;
  const int et = static_cast<int>(std::min(std::max(f, -1.0), static_cast<double>(ne - 1)));
  const int e0 = et < 0 ? 0 : et;
  const int e1 = e0 - ((e0 > 0) & (gx[e0] > p));  // rounding at a node
  const int e = e1 + ((e1 + 1 < ne) & (gx[e1 + 1] <= p));
  const double xa = gx[e], l = gx[e + 1] - xa;
  const double c0 = cc[8 * e], c1 = cc[8 * e + 1], c2 = cc[8 * e + 2], c3 = cc[8 * e + 3];
  // Written out, not a loop. Two iterations are not enough on a strongly bent beam
  // (tests/unit/contact_test.cpp: BatchedClosestPointAgreesWithTheFullSearch fails with two).
  const double s0 = std::clamp(p - xa, 0.0, l);
  const double s = NewtonStep(
      c0, c1, c2, c3, xa, l, p, q,
      NewtonStep(c0, c1, c2, c3, xa, l, p, q, NewtonStep(c0, c1, c2, c3, xa, l, p, q, s0)));
  const double w = c0 + s * (c1 + s * (c2 + s * c3));
  const double dx = p - (xa + s), dy = q - w, d2 = dx * dx + dy * dy;
  // A neighbour element in reach whose bound beats d2 might hold a closer point; a centre
  // beyond the beam's ends, or a reach longer than an element (more than the two neighbours
  // in reach), is unusual: all of these go to the full search.
  const double gl = p - xa, gr = xa + l - p;
  const double ul = std::max(q - wm[e - (e > 0)], 0.0);
  const double ur = std::max(q - wm[e + (e + 1 < ne)], 0.0);
  const bool left = (e > 0) & (p - reach < xa) & (gl * gl + ul * ul < d2);
  const bool right = (e + 1 < ne) & (p + reach >= xa + l) & (gr * gr + ur * ur < d2);
  const bool full = left | right | (p < g.x0) | (p > g.xn) | (reach >= l);
  return {e, xa, l, s, w, dx, dy, d2, full};
}

}  // namespace gleb::dem
