#include "dem_node/integrator.hpp"

#include <algorithm>
#include <cmath>

#include "dem_node/isa.hpp"

namespace gleb::dem {

namespace {

// Gear 5th-order corrector coefficients for second-order equations with velocity-dependent
// forces (SPEC §4; Allen & Tildesley, Poschel & Schwager).
constexpr double kGear[6] = {3.0 / 16, 251.0 / 360, 1.0, 11.0 / 18, 1.0 / 6, 1.0 / 60};

// The loops over one DOF of disks [b, e); restrict parameters (not locals), so that GCC
// vectorizes them.
inline __attribute__((always_inline)) void GearPredictLoop(
    double* __restrict q0, double* __restrict q1, double* __restrict q2, double* __restrict q3,
    double* __restrict q4, const double* __restrict q5, int b, int e) {
  // Taylor series in the scaled derivatives (Pascal triangle).
  for (int i = b; i < e; ++i) {
    const double r1 = q1[i], r2 = q2[i], r3 = q3[i], r4 = q4[i], r5 = q5[i];
    q0[i] += r1 + r2 + r3 + r4 + r5;
    q1[i] = r1 + (2 * r2 + 3 * r3 + 4 * r4 + 5 * r5);
    q2[i] = r2 + (3 * r3 + 6 * r4 + 10 * r5);
    q3[i] = r3 + (4 * r4 + 10 * r5);
    q4[i] = r4 + 5 * r5;
  }
}
// The force of disk i with gravity (SPEC §1, paper eq. 1), and its torque with rolling
// resistance (paper eq. 10) against the rate w (times vs, the rate's scale), capped so that it
// cannot reverse the spin within one step h.
inline __attribute__((always_inline)) double WithGravity(double fy, double m, double g) {
  return fy - m * g;
}
inline __attribute__((always_inline)) double WithRolling(double tq, double w, double r, double fns,
                                                         double iI, double mu_r, double h,
                                                         double vs) {
  const double wi = w * vs;
  const double mr = mu_r * r * fns;
  const double cap = std::fabs(wi) / (iI * h);
  return tq - (wi != 0 ? std::copysign(std::min(mr, cap), wi) : 0.0);
}
// The extras' arrays as restrict locals (GCC vectorizes the loops then) and the force of disk i
// in a pass of kind kKind: f, WithGravity, or WithRolling on the pass's own rate w = q1 (the
// functions Gravity and RollingResistance apply, so the same numbers).
#define GLEB_EXTRAS_LOCALS                 \
  const double* __restrict m = x.m;        \
  const double* __restrict xp = x.x;       \
  const double* __restrict x0 = x.x0;      \
  const double* __restrict y0 = x.y0;      \
  const double* __restrict rr = x.r;       \
  const double* __restrict fns = x.fn_sum; \
  const double g = x.g, mu_r = x.mu_r, rh = x.h, vs = x.vs;
#define GLEB_EXTRAS_ARGS m, g, rr, fns, mu_r, rh, vs
template <int kKind>
inline __attribute__((always_inline)) double Force(
    const double* __restrict f, const double* __restrict im, const double* __restrict q1, int i,
    const double* __restrict m, double g, const double* __restrict r, const double* __restrict fns,
    double mu_r, double h, double vs) {
  if constexpr (kKind == kYPass) return WithGravity(f[i], m[i], g);
  if constexpr (kKind == kRollPass)
    return WithRolling(f[i], q1[i], r[i], fns[i], im[i], mu_r, h, vs);
  return f[i];
}

// Returns a sum of 0 * (every position and velocity): not finite iff one of them is. The
// omp simd reductions let the loop vectorize (the order of adding zeros or of taking a maximum
// does not matter).
// kPredict: then the next step's predictor on the corrected values, in the same pass (the
// same operations as GearPredict, so the same numbers, with the arrays streamed once).
// kKind: what the pass adds (PassExtras): kYPass gravity and, with kPredict, the displacement
// check; kRollPass rolling resistance on the torque. Three passes fewer over the disks per step.
template <bool kPredict, int kKind>
inline __attribute__((always_inline)) double GearCorrectLoop(
    double* __restrict q0, double* __restrict q1, double* __restrict q2, double* __restrict q3,
    double* __restrict q4, double* __restrict q5, const double* __restrict f,
    const double* __restrict im, double s, const PassExtras& x, int b, int e) {
  GLEB_EXTRAS_LOCALS
  double c = 0, worst = 0;
#pragma omp simd reduction(+ : c) reduction(max : worst)
  for (int i = b; i < e; ++i) {
    const double fi = Force<kKind>(f, im, q1, i, GLEB_EXTRAS_ARGS);
    const double corr = fi * im[i] * s - q2[i];
    const double r0 = q0[i] + kGear[0] * corr, r1 = q1[i] + kGear[1] * corr;
    const double r2 = q2[i] + kGear[2] * corr, r3 = q3[i] + kGear[3] * corr;
    const double r4 = q4[i] + kGear[4] * corr, r5 = q5[i] + kGear[5] * corr;
    c += r0 * 0.0 + r1 * 0.0;
    if constexpr (kPredict) {
      const double p0 = r0 + (r1 + r2 + r3 + r4 + r5);
      q0[i] = p0;
      q1[i] = r1 + (2 * r2 + 3 * r3 + 4 * r4 + 5 * r5);
      q2[i] = r2 + (3 * r3 + 6 * r4 + 10 * r5);
      q3[i] = r3 + (4 * r4 + 10 * r5);
      q4[i] = r4 + 5 * r5;
      if constexpr (kKind == kYPass) {
        const double dx = xp[i] - x0[i], dy = p0 - y0[i];
        worst = std::max(worst, dx * dx + dy * dy);
      }
    } else {
      q0[i] = r0, q1[i] = r1, q2[i] = r2, q3[i] = r3, q4[i] = r4;
    }
    q5[i] = r5;
  }
  if constexpr (kKind == kYPass && kPredict) *x.moved = worst;
  return c;
}
// Velocity Verlet; velocity-dependent forces see the predicted velocity v + a h.
inline __attribute__((always_inline)) void VerletPredictLoop(double* __restrict q0,
                                                             double* __restrict q1,
                                                             const double* __restrict q2,
                                                             double* __restrict q3, double h, int b,
                                                             int e) {
  const double hh = 0.5 * h * h;
  for (int i = b; i < e; ++i) {
    q0[i] += h * q1[i] + hh * q2[i];
    q3[i] = q1[i];  // keep v_n
    q1[i] += h * q2[i];
  }
}
template <bool kPredict, int kKind>  // kKind: as for GearCorrectLoop
inline __attribute__((always_inline)) double VerletCorrectLoop(
    double* __restrict q0, double* __restrict q1, double* __restrict q2, double* __restrict q3,
    const double* __restrict f, const double* __restrict im, double h, const PassExtras& x, int b,
    int e) {
  GLEB_EXTRAS_LOCALS
  const double hh = 0.5 * h * h;
  double c = 0, worst = 0;
#pragma omp simd reduction(+ : c) reduction(max : worst)
  for (int i = b; i < e; ++i) {
    const double fi = Force<kKind>(f, im, q1, i, GLEB_EXTRAS_ARGS);
    const double a = fi * im[i];
    const double v = q3[i] + 0.5 * h * (q2[i] + a);
    c += q0[i] * 0.0 + v * 0.0;
    q2[i] = a;
    if constexpr (kPredict) {  // as VerletPredict
      const double p0 = q0[i] + (h * v + hh * a);
      q0[i] = p0;
      q3[i] = v;
      q1[i] = v + h * a;
      if constexpr (kKind == kYPass) {
        const double dx = xp[i] - x0[i], dy = p0 - y0[i];
        worst = std::max(worst, dx * dx + dy * dy);
      }
    } else {
      q1[i] = v;
    }
  }
  if constexpr (kKind == kYPass && kPredict) *x.moved = worst;
  return c;
}

inline __attribute__((always_inline)) void GravityLoop(double* __restrict fy,
                                                       const double* __restrict m, double g, int b,
                                                       int e) {
  for (int i = b; i < e; ++i) fy[i] = WithGravity(fy[i], m[i], g);
}
inline __attribute__((always_inline)) void RollingLoop(double* __restrict tq,
                                                       const double* __restrict w,
                                                       const double* __restrict r,
                                                       const double* __restrict fns,
                                                       const double* __restrict iI, double mu_r,
                                                       double h, double vs, int b, int e) {
  for (int i = b; i < e; ++i) tq[i] = WithRolling(tq[i], w[i], r[i], fns[i], iI[i], mu_r, h, vs);
}

// Each loop for the generic ISA, AVX2 and AVX-512 (the arithmetic is inlined into each).
#define GLEB_Q6 double *q0, double *q1, double *q2, double *q3, double *q4, double *q5
#define GLEB_Q4 double *q0, double *q1, double *q2, double *q3
GLEB_ISA_VARIANTS(void, GearP, (GLEB_Q6, int b, int e),
                  GearPredictLoop(q0, q1, q2, q3, q4, q5, b, e))
GLEB_ISA_VARIANTS(void, VerletP, (GLEB_Q4, double h, int b, int e),
                  VerletPredictLoop(q0, q1, q2, q3, h, b, e))
// The correctors: predicting or not, times the three kinds of pass.
#define GLEB_GEAR_C(NAME, PREDICT, KIND)                                                         \
  GLEB_ISA_VARIANTS(                                                                             \
      double, NAME,                                                                              \
      (GLEB_Q6, const double* f, const double* im, double s, const PassExtras& x, int b, int e), \
      (GearCorrectLoop<PREDICT, KIND>(q0, q1, q2, q3, q4, q5, f, im, s, x, b, e)))
#define GLEB_VERLET_C(NAME, PREDICT, KIND)                                                       \
  GLEB_ISA_VARIANTS(                                                                             \
      double, NAME,                                                                              \
      (GLEB_Q4, const double* f, const double* im, double h, const PassExtras& x, int b, int e), \
      (VerletCorrectLoop<PREDICT, KIND>(q0, q1, q2, q3, f, im, h, x, b, e)))
GLEB_GEAR_C(GearC0, false, kPlain)
GLEB_GEAR_C(GearC1, true, kPlain)
GLEB_GEAR_C(GearC0Y, false, kYPass)
GLEB_GEAR_C(GearC1Y, true, kYPass)
GLEB_GEAR_C(GearC0R, false, kRollPass)
GLEB_GEAR_C(GearC1R, true, kRollPass)
GLEB_VERLET_C(VerletC0, false, kPlain)
GLEB_VERLET_C(VerletC1, true, kPlain)
GLEB_VERLET_C(VerletC0Y, false, kYPass)
GLEB_VERLET_C(VerletC1Y, true, kYPass)
GLEB_VERLET_C(VerletC0R, false, kRollPass)
GLEB_VERLET_C(VerletC1R, true, kRollPass)
#undef GLEB_GEAR_C
#undef GLEB_VERLET_C
GLEB_ISA_VARIANTS(void, Grav, (double* fy, const double* m, double g, int b, int e),
                  GravityLoop(fy, m, g, b, e))
GLEB_ISA_VARIANTS(void, Roll,
                  (double* tq, const double* w, const double* r, const double* fns,
                   const double* iI, double mu_r, double h, double vs, int b, int e),
                  RollingLoop(tq, w, r, fns, iI, mu_r, h, vs, b, e))
#undef GLEB_Q4
#undef GLEB_EXTRAS_LOCALS
#undef GLEB_EXTRAS_ARGS
#undef GLEB_Q6

}  // namespace

void GearPredict(double* const q[6], int b, int e) {
  static const auto fn = PickIsa(GearP_generic, GearP_avx2, GearP_avx512);
  fn(q[0], q[1], q[2], q[3], q[4], q[5], b, e);
}

void VerletPredict(double* const q[4], double h, int b, int e) {
  static const auto fn = PickIsa(VerletP_generic, VerletP_avx2, VerletP_avx512);
  fn(q[0], q[1], q[2], q[3], h, b, e);
}

#define GLEB_PICK(NAME) PickIsa(NAME##_generic, NAME##_avx2, NAME##_avx512)
double GearCorrect(double* const q[6], const double* f, const double* im, double s, bool predict,
                   int kind, const PassExtras& x, int b, int e) {
  using Fn = decltype(&GearC0_generic);
  static const Fn fn[3][2] = {{GLEB_PICK(GearC0), GLEB_PICK(GearC1)},
                              {GLEB_PICK(GearC0Y), GLEB_PICK(GearC1Y)},
                              {GLEB_PICK(GearC0R), GLEB_PICK(GearC1R)}};
  return fn[kind][predict](q[0], q[1], q[2], q[3], q[4], q[5], f, im, s, x, b, e);
}

double VerletCorrect(double* const q[4], const double* f, const double* im, double h, bool predict,
                     int kind, const PassExtras& x, int b, int e) {
  using Fn = decltype(&VerletC0_generic);
  static const Fn fn[3][2] = {{GLEB_PICK(VerletC0), GLEB_PICK(VerletC1)},
                              {GLEB_PICK(VerletC0Y), GLEB_PICK(VerletC1Y)},
                              {GLEB_PICK(VerletC0R), GLEB_PICK(VerletC1R)}};
  return fn[kind][predict](q[0], q[1], q[2], q[3], f, im, h, x, b, e);
}
#undef GLEB_PICK

void Gravity(double* fy, const double* m, double g, int b, int e) {
  static const auto fn = PickIsa(Grav_generic, Grav_avx2, Grav_avx512);
  fn(fy, m, g, b, e);
}

void RollingResistance(double* tq, const double* w, const double* r, const double* fn_sum,
                       const double* inv_inertia, double mu_r, double h, double vs, int b, int e) {
  static const auto fn = PickIsa(Roll_generic, Roll_avx2, Roll_avx512);
  fn(tq, w, r, fn_sum, inv_inertia, mu_r, h, vs, b, e);
}

}  // namespace gleb::dem
