#pragma once
/// Lock-in detection at a known drive frequency and a steady-state detector, for forced
/// vibration (stepped-sine sweeps, issue 16). The response y(t) is sampled every dt from t0.
///   - LockIn: the least-squares fit y = c + a cos(w t) + b sin(w t), w = 2 pi f, over the
///     samples of [t_from, t_to]; amplitude sqrt(a^2 + b^2) and phase phi with
///     y ~ c + A cos(w t - phi), i.e. phi the lag of the response behind cos(w t) (for a drive
///     F cos(w t), the phase of the frequency response). Exact for a sinusoid plus an offset on
///     any window (not only whole periods, unlike a plain Fourier sum), so the window need not
///     hold a whole number of samples per period.
///   - DetectSteadyState: the lock-in of each whole drive period from t0 on; steady at the first
///     period from which `consecutive` successive periods agree in their complex amplitude
///     A e^{-i phi} to `tolerance` (relative to the latest): amplitude and phase, since a
///     transient near the drive frequency beats slowly and leaves the amplitude stationary for
///     several periods at each extremum of the beat while its phase still moves. The result is
///     the lock-in over those periods.
#include <vector>

namespace gleb::analysis {

struct LockInResult {
  double amplitude = 0;  ///< A, units of the signal
  double phase = 0;      ///< phi in (-pi, pi], rad: y ~ c + A cos(w t - phi)
  double offset = 0;     ///< c
  double t_from = 0, t_to = 0;
  int samples = 0;
};

/// Lock-in of samples y[k] at t = t0 + k dt, over the samples with t in [t_from, t_to], at f
/// (Hz). Throws std::invalid_argument if fewer than 8 samples fall in the window, dt <= 0,
/// f <= 0, or a sample is not finite.
LockInResult LockIn(const std::vector<double>& y, double dt, double t0, double f, double t_from,
                    double t_to);

struct SteadyStateResult {
  bool steady = false;
  int first_period = -1;  ///< the first of the agreeing periods (0: the one from t0)
  LockInResult lockin;    ///< over the agreeing periods (or the last ones if not steady)
  std::vector<double> period_amplitudes;  ///< the lock-in amplitude of each whole period
};

/// Steady when `consecutive` successive whole periods' complex amplitudes all lie within
/// `tolerance` (relative) of the last of them. Not steady (steady = false, stated by the caller) if
/// the signal ends first. Throws std::invalid_argument for consecutive < 2 or tolerance <= 0.
SteadyStateResult DetectSteadyState(const std::vector<double>& y, double dt, double t0, double f,
                                    double tolerance = 1e-3, int consecutive = 3);

}  // namespace gleb::analysis
