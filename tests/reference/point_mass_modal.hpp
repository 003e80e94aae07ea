// Independent reference solution (verification only): clamped-clamped Euler-Bernoulli beam with
// a rigid point mass at midspan, computed by modal superposition with the analytic
// clamped-clamped mode shapes. Uses no code from the FEM implementation.
//
// Units SI, +y up. Only the symmetric modes (n = 1, 3, 5, ...) couple to a midspan
// load/mass and to a uniform load; the antisymmetric ones stay at rest and are omitted.
#pragma once

#include <functional>
#include <optional>
#include <vector>

namespace gleb::reference {

struct PointMassBeamParams {
  double length = 0.1;
  double thickness = 2.5e-4;
  double depth = 2.5e-4;
  double density = 8575;
  double youngs_modulus = 103e9;
  double point_mass = 0.0;
  double gravity = 9.81;
  bool beam_gravity = true;
  int modes = 8;  // number of SYMMETRIC modes used
};

// Data of the `modes` symmetric clamped-clamped modes, with the normalisation
// phi_n(x) = cosh(b x) - cos(b x) - sigma_n (sinh(b x) - sin(b x)).
struct ModalData {
  std::vector<double> beta_l;        // b_n L, n = 1, 3, 5, ... (roots of cos cosh = 1)
  std::vector<double> modal_mass;    // rho A int phi_n^2 dx (analytically rho A L)
  std::vector<double> modal_stiff;   // omega_n^2 m_n
  std::vector<double> phi_mid;       // phi_n(L/2)
  std::vector<double> gravity_load;  // -rho A g int phi_n dx (0 if !beam_gravity)
};

// n-th root (n >= 1) of cos(x) cosh(x) = 1, found numerically (bisection + Newton).
double ClampedClampedRoot(int n);

// phi_n(x) for b = beta_l / L, evaluated in a cancellation-free form.
double ClampedClampedMode(double beta_l, double length, double x);

ModalData BuildModalData(const PointMassBeamParams& p);

// Midspan (point-mass) displacement at the sample times (each in [0, t_end]).
// The state starts straight and at rest, or, if initial_static_force is given, at the
// static equilibrium under that constant midspan force plus gravity, at rest.
// Each decoupled oscillator of the coupled (modal M, K) system is integrated exactly for
// the piecewise-linear interpolant of force on the grid k*dt, so dt only enters through
// the interpolation of the force.
// gravity_of_t (optional): gravity as a function of time, on the beam and the mass alike (the
// supports' frame of a support drive a(t): g + a(t)); empty: p.gravity throughout. It is
// interpolated piecewise linearly on the grid like the force.
std::vector<double> SimulateMidspan(const PointMassBeamParams& p,
                                    const std::function<double(double)>& force, double t_end,
                                    double dt, const std::vector<double>& sample_times,
                                    std::optional<double> initial_static_force = std::nullopt,
                                    const std::function<double(double)>& gravity_of_t = {});

// Lowest natural frequency of the coupled beam/point-mass system, Hz.
double FundamentalFrequency(const PointMassBeamParams& p);

// Static midspan deflection under a constant upward midspan force P0 plus gravity.
double StaticMidspan(const PointMassBeamParams& p, double P0);

}  // namespace gleb::reference
