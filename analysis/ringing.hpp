#pragma once
/// Does a recorded signal ring, and at what frequency? The amplitude spectrum's peak and a
/// damped-sine fit (analysis/damped_sine.hpp) of the same samples; the signal is said to ring
/// when the fit converged and explains most of its variance. A chattering disk, creep, or a
/// beam at rest have a spectrum peak too, but no damped sine describes them: tools print no
/// "dominant frequency" for those (gleb_summary).
#include <vector>

#include "analysis/damped_sine.hpp"
#include "analysis/spectrum.hpp"

namespace gleb::analysis {

struct Ringing {
  Spectrum spectrum;     ///< of the signal (Hann window, zero-padded)
  DampedSineFit fit;     ///< y = A e^{-sigma (t - t0)} sin(2 pi f (t - t0) + phi) + c
  double explained = 0;  ///< 1 - SSR / SST of the fit (SST about the signal's mean)
  double cycles = 0;     ///< periods of the fitted frequency in the signal
  /// fit converged, explained >= min_explained, at least 3 cycles (a slow sine fits a drift:
  /// a random walk is "explained" to ~90 % by one period over its length)
  bool rings = false;
};

/// Analyses `signal` sampled every `dt` from `t0`. min_explained: the share of the variance the
/// damped sine must explain (0.8 by default: a ring-down with 10 % noise explains ~0.99, a
/// random chatter ~0.01–0.1). Throws std::invalid_argument as FitDampedSine does.
Ringing AnalyseRinging(const std::vector<double>& signal, double dt, double t0 = 0,
                       double min_explained = 0.8);

}  // namespace gleb::analysis
