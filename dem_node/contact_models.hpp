#pragma once
/// Contact sub-models (SPEC §2), composed per scene and resolved once at start (LAMMPS
/// GRANULAR style): the force loops are templates over <Normal, Tangential, Rolling>, so a
/// scene pays for no term it does not use. Each model has the keyword kName it is chosen by;
/// the registry (dem_node/contact_registry.hpp) lists them.
#include <algorithm>
#include <cmath>

#include "dem_node/contact.hpp"
#include "dem_node/fastmath.hpp"

namespace gleb::dem {

/// What a contact needs of the two bodies, computed per contact (cheap) or per body type.
struct PairConst {
  double k0;        ///< Hertz: pi E* h (N/m);  linear: unused
  double rstar;     ///< effective radius (m)
  double mstar;     ///< effective mass (kg)
  double e_over_g;  ///< E*/G* (Mindlin cut-off delta_max = mu xi E*/(4 G*))
};

/// Shared model constants of a scene.
struct ModelConst {
  double zeta = 0;  ///< damping ratio from the restitution coefficient
  double mu = 0;    ///< sliding friction
  double mu_r = 0;  ///< rolling friction
  bool attraction = false;
  // linear spring–dashpot: kn = m* (pi^2 + ln^2 e) / tc^2, cn = -2 m* ln(e) / tc
  double tc = 0;  ///< contact time (s)
  double ln_e = 0;
  double kt_ratio = 2.0 / 7.0;
};

struct NormalOut {
  double fn_el;    ///< elastic part (N)
  double fn;       ///< total, clamped >= 0 unless attraction (N)
  double kn;       ///< tangent stiffness (N/m)
  double cn;       ///< dashpot coefficient used (N s/m)
  double dcn = 0;  ///< d cn / d xi (N s/m^2): the compliant solve's exact slope (unused elsewhere)
};

// The laws below are branch-free (selects, no early returns) and call no libm function but
// sqrt, so that the disk–disk loop vectorizes (dem_node/pair_kernel.hpp).

/// 2D Hertz (Gerl & Zippelius as simplified in the paper), SPEC §2. Needs xi > 0.
struct HertzNormal {
  static constexpr const char* kName = "hertz2d";
  static NormalOut Eval(const PairConst& p, const ModelConst& m, double xi, double xi_dot) {
    const double iL = 1.0 / LogPos(4.0 * p.rstar / xi);
    const double fel = p.k0 * xi * iL;
    const double kn = p.k0 * iL * (1.0 + iL);
    const double cn = 2.0 * m.zeta * std::sqrt(p.mstar * kn);
    const double f = fel + cn * xi_dot;
    const double fn = (!m.attraction & (f < 0)) ? 0.0 : f;
    // d kn / d xi = k0 (1 + 2 iL) iL^2 / xi; cn ~ sqrt(kn): d cn = cn / (2 kn) d kn
    const double dcn = cn * (1.0 + 2.0 * iL) * iL / ((1.0 + iL) * 2.0 * xi);
    return {fel, fn, kn, cn, dcn};
  }
  static double MaxOverlap(const PairConst& p) { return 4.0 * p.rstar / M_E; }
};

/// Linear spring–dashpot (Cundall & Strack 1979), stiffness and damping from e_n and a contact
/// time, so that the restitution is exactly e_n (with attraction allowed).
struct LinearNormal {
  static constexpr const char* kName = "linear";
  static NormalOut Eval(const PairConst& p, const ModelConst& m, double xi, double xi_dot) {
    const double kn = p.mstar * (M_PI * M_PI + m.ln_e * m.ln_e) / (m.tc * m.tc);
    const double cn = -2.0 * p.mstar * m.ln_e / m.tc;
    const double fel = kn * xi;
    const double f = fel + cn * xi_dot;
    const double fn = (!m.attraction & (f < 0)) ? 0.0 : f;
    return {fel, fn, kn, cn};
  }
  static double MaxOverlap(const PairConst& p) { return p.rstar; }
};

/// No tangential force.
struct NoTangential {
  static constexpr const char* kName = "none";
  static constexpr bool kHistory = false;
  static double Eval(const PairConst&, const ModelConst&, const NormalOut&, double, double, double,
                     double*) {
    return 0.0;
  }
};

/// Simplified Mindlin–Deresiewicz with cut-off (SPEC §2): delta is the accumulated tangential
/// displacement (history); sticking: Ft = -(Ft_el sign(delta) + c_t v_t), c_t = 2 zeta
/// sqrt(m* Kt), |Ft| <= mu Fn; sliding (|delta| >= delta_max): |Ft| = mu Fn against the slip
/// velocity, no damping, delta held at delta_max. Returns Ft along t.
struct MindlinTangential {
  static constexpr const char* kName = "mindlin";
  static constexpr bool kHistory = true;
  static double Eval(const PairConst& p, const ModelConst& m, const NormalOut& n, double xi,
                     double vt, double dt, double* delta) {
    const double dmax = m.mu * xi * p.e_over_g * 0.25;
    const bool on = std::min(dmax, n.fn) > 0;  // otherwise: no force, no history
    const double d = *delta + vt * dt;
    const double ad = std::fabs(d);
    const double limit = m.mu * n.fn;
    const bool stick = ad < dmax;
    const double idmax = 1.0 / (on ? dmax : 1.0);
    const double s = stick ? 1.0 - ad * idmax : 0.0, rs = std::sqrt(s);
    const double ftel = m.mu * n.fn_el * (1.0 - s * rs);
    const double kt = 1.5 * m.mu * n.fn_el * idmax * rs;
    const double fs = -(std::copysign(ftel, d) + 2.0 * m.zeta * std::sqrt(p.mstar * kt) * vt);
    const double ft_stick = std::fabs(fs) > limit ? std::copysign(limit, fs) : fs;
    const double ft_slide = -std::copysign(limit, vt != 0 ? vt : d);
    *delta = on ? (stick ? d : std::copysign(dmax, d)) : 0.0;
    return on ? (stick ? ft_stick : ft_slide) : 0.0;
  }
};

/// Linear tangential spring kt = kt_ratio kn with a dashpot and the Coulomb cut-off.
struct LinearTangential {
  static constexpr const char* kName = "linear";
  static constexpr bool kHistory = true;
  static double Eval(const PairConst& p, const ModelConst& m, const NormalOut& n, double, double vt,
                     double dt, double* delta) {
    const double kt = m.kt_ratio * n.kn;
    const double limit = m.mu * n.fn;
    const double d = *delta + vt * dt;
    const double f = -kt * d - 2.0 * m.zeta * std::sqrt(p.mstar * kt) * vt;
    const bool slide = std::fabs(f) > limit;  // slide: hold the spring at the cut-off
    const double fsl = -std::copysign(limit, vt != 0 ? vt : -f);
    *delta = slide ? (kt > 0 ? -fsl / (kt > 0 ? kt : 1.0) : 0.0) : d;
    return slide ? fsl : f;
  }
};

/// No rolling resistance.
struct RollNone {
  static constexpr const char* kName = "none";
  static constexpr bool kNeedsNormalSum = false;  ///< needs sum |Fn| per disk (fn_sum)
  static double Torque(double tq, double, double, double, double, double, double, double) {
    return tq;
  }
};

/// Constant rolling resistance (SPEC §2, paper eq. 10): the torque tq of a disk of radius r
/// with sum |Fn| = fns over its contacts gets mu_r r fns against the spin w (times vs: the
/// rate's scale), capped so that it cannot reverse the spin within one step h (with inverse
/// inertia iI it brings w to zero at most): no chatter at rest, no reversal.
struct RollConstant {
  static constexpr const char* kName = "constant";
  static constexpr bool kNeedsNormalSum = true;
  static double Torque(double tq, double w, double r, double fns, double iI, double mu_r, double h,
                       double vs) {
    const double wi = w * vs;
    const double mr = mu_r * r * fns;
    const double cap = std::fabs(wi) / (iI * h);
    return tq - (wi != 0 ? std::copysign(std::min(mr, cap), wi) : 0.0);
  }
};

}  // namespace gleb::dem
