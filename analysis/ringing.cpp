#include "analysis/ringing.hpp"

#include <cmath>

namespace gleb::analysis {

Ringing AnalyseRinging(const std::vector<double>& y, double dt, double t0, double min_explained) {
  Ringing r;
  r.fit = FitDampedSine(y, dt, t0);
  r.spectrum = AmplitudeSpectrum(y, dt);
  double mean = 0;
  for (const double v : y) mean += v;
  mean /= static_cast<double>(y.size());
  double sst = 0;
  for (const double v : y) sst += (v - mean) * (v - mean);
  const double ssr = r.fit.rms_residual * r.fit.rms_residual * static_cast<double>(y.size());
  r.explained = sst > 0 ? 1.0 - ssr / sst : 0.0;
  r.cycles = r.fit.frequency * dt * static_cast<double>(y.size());
  r.rings = r.fit.converged && std::isfinite(r.fit.decay_rate) && r.fit.frequency > 0 &&
            r.explained >= min_explained && r.cycles >= 3;
  return r;
}

}  // namespace gleb::analysis
