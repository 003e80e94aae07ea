#pragma once
/// The value of a time-dependent drive (a beam load, the supports' acceleration) at time t,
/// shared by fem_node (beam loads) and dem_node (the support drive on the disks) so both sides
/// evaluate the same numbers:
///   value(t) = offset + envelope(t) * s(t),
///   s(t) = sin(2 pi frequency t + phase) if frequency > 0, else 1; with a stepped-sine sweep
///   s(t) = sin(2 pi f_i (t - start_i) + phase) in dwell i, the last frequency held after it.
/// The envelope is piecewise linear through (time, value) points, constant outside them; an
/// empty envelope means 0. L: any struct with offset, envelope, frequency, phase,
/// sweep_frequencies and sweep_start (LoadSpec, fem's Load).
#include <algorithm>
#include <cmath>
#include <numbers>

namespace gleb {

template <class L>
double DriveValue(const L& l, double t) {
  double env = 0.0;
  const auto& envelope = l.envelope;
  if (!envelope.empty()) {
    if (t <= envelope.front().first) {
      env = envelope.front().second;
    } else if (t >= envelope.back().first) {
      env = envelope.back().second;
    } else {
      // First point with time > t; t lies in [it-1, it).
      auto it = std::upper_bound(envelope.begin(), envelope.end(), t,
                                 [](double tt, const auto& p) { return tt < p.first; });
      const auto& b = *it;
      const auto& a = *(it - 1);
      const double span = b.first - a.first;
      env = span > 0 ? a.second + (b.second - a.second) * (t - a.first) / span : b.second;
    }
  }
  double s = l.frequency > 0 ? std::sin(2.0 * std::numbers::pi * l.frequency * t + l.phase) : 1.0;
  if (!l.sweep_frequencies.empty()) {
    // The dwell t lies in (each starts at a whole number of periods: the drive is continuous).
    const auto& start = l.sweep_start;
    const size_t i =
        static_cast<size_t>(std::upper_bound(start.begin(), start.end(), t) - start.begin());
    const size_t d = i == 0 ? 0 : i - 1;
    s = std::sin(2.0 * std::numbers::pi * l.sweep_frequencies[d] * (t - start[d]) + l.phase);
  }
  return l.offset + env * s;
}

}  // namespace gleb
