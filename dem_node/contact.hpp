#pragma once
/// Contact laws (SPEC §2). The normal law is evaluated per contact: keep it small and inline.
#include <cmath>

namespace gleb::dem {

/// Damping ratio from the normal restitution coefficient (SPEC §2, paper eq. 9):
/// zeta = -ln(e) / sqrt(pi^2 + ln^2(e)); e = 0.6 gives 0.1605.
inline double ZetaFromRestitution(double e) {
  const double l = std::log(e);
  return -l / std::sqrt(M_PI * M_PI + l * l);
}

/// 1/E* = (1 - nu_i^2)/E_i + (1 - nu_j^2)/E_j (SPEC §2, paper eq. 5).
inline double EffectiveModulus(double E1, double nu1, double E2, double nu2) {
  return 1.0 / ((1 - nu1 * nu1) / E1 + (1 - nu2 * nu2) / E2);
}

/// 2D Hertz normal force of Gerl & Zippelius as simplified in the paper (SPEC §2) with the
/// restitution dashpot c = 2 zeta sqrt(m* Kn):
///   Fn_el = pi E* h xi / ln(4 R* / xi),  Kn = pi E* h (1/L + 1/L^2),  L = ln(4 R*/xi).
struct Hertz2D {
  double k0 = 0;            ///< pi E* h, N/m
  double rstar = 0;         ///< effective radius R*, m
  double zeta = 0;          ///< damping ratio
  double mstar = 0;         ///< effective mass, kg
  bool attraction = false;  ///< allow a net attractive force while separating fast

  /// Largest overlap for which the law holds: ln(4 R*/xi) > 1.
  double MaxOverlap() const { return 4.0 * rstar / M_E; }
  double Elastic(double xi) const { return k0 * xi / std::log(4.0 * rstar / xi); }
  double Stiffness(double xi) const {
    const double L = std::log(4.0 * rstar / xi);
    return k0 * (1.0 / L + 1.0 / (L * L));
  }
  double Damping(double xi) const { return 2.0 * zeta * std::sqrt(mstar * Stiffness(xi)); }
  /// Total normal force for overlap xi > 0 and approach rate xi_dot (> 0 compressing).
  double Force(double xi, double xi_dot) const {
    const double f = Elastic(xi) + Damping(xi) * xi_dot;
    return attraction ? f : std::max(f, 0.0);
  }
};

}  // namespace gleb::dem
