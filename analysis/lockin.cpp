#include "analysis/lockin.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <complex>
#include <stdexcept>
#include <string>

namespace gleb::analysis {

LockInResult LockIn(const std::vector<double>& y, double dt, double t0, double f, double t_from,
                    double t_to) {
  if (!(dt > 0) || !(f > 0)) throw std::invalid_argument("LockIn: dt and f must be > 0");
  const double w = 2 * M_PI * f;
  // Normal equations of the 3-parameter fit, accumulated over the window; the times are taken
  // from the window's middle so that the sums stay well conditioned.
  const double tm = 0.5 * (t_from + t_to);
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d r = Eigen::Vector3d::Zero();
  int n = 0;
  const long k0 = std::max(0L, static_cast<long>(std::ceil((t_from - t0) / dt - 1e-9)));
  for (long k = k0; k < static_cast<long>(y.size()); ++k) {
    const double t = t0 + static_cast<double>(k) * dt;
    if (t > t_to + 1e-9 * dt) break;
    if (!std::isfinite(y[k]))
      throw std::invalid_argument("LockIn: sample " + std::to_string(k) + " is not finite");
    const Eigen::Vector3d g(1.0, std::cos(w * (t - tm)), std::sin(w * (t - tm)));
    A += g * g.transpose();
    r += g * y[k];
    ++n;
  }
  if (n < 8)
    throw std::invalid_argument("LockIn: " + std::to_string(n) +
                                " samples in the window, at least 8 needed");
  const Eigen::Vector3d c = A.ldlt().solve(r);
  LockInResult out;
  out.offset = c[0];
  out.amplitude = std::hypot(c[1], c[2]);
  // y - c = a cos(w (t - tm)) + b sin(w (t - tm)) = A cos(w t - w tm - atan2(b, a)).
  out.phase = std::remainder(w * tm + std::atan2(c[2], c[1]), 2 * M_PI);
  out.t_from = t_from;
  out.t_to = t_to;
  out.samples = n;
  return out;
}

SteadyStateResult DetectSteadyState(const std::vector<double>& y, double dt, double t0, double f,
                                    double tolerance, int consecutive) {
  if (consecutive < 2 || !(tolerance > 0))
    throw std::invalid_argument("DetectSteadyState: consecutive >= 2 and tolerance > 0");
  const double T = 1.0 / f, t_end = t0 + dt * static_cast<double>(y.size() - 1);
  SteadyStateResult out;
  // The complex amplitude A e^{-i phi} of each period: a transient at another frequency moves
  // its phase even where it leaves the amplitude stationary (at an extremum of a beat), so
  // the periods must agree in both.
  std::vector<std::complex<double>> z;
  for (int p = 0; t0 + (p + 1) * T <= t_end + 1e-9 * dt; ++p) {
    const LockInResult r = LockIn(y, dt, t0, f, t0 + p * T, t0 + (p + 1) * T);
    out.period_amplitudes.push_back(r.amplitude);
    z.push_back(std::polar(r.amplitude, -r.phase));
    const int m = static_cast<int>(z.size());
    if (m < consecutive) continue;
    const std::complex<double> last = z.back();
    bool agree = true;
    for (int q = m - consecutive; q < m && agree; ++q)
      agree = std::abs(z[q] - last) <= tolerance * std::abs(last);
    if (agree) {
      out.steady = true;
      out.first_period = m - consecutive;
      out.lockin = LockIn(y, dt, t0, f, t0 + out.first_period * T, t0 + m * T);
      return out;
    }
  }
  const int m = static_cast<int>(out.period_amplitudes.size());
  if (m >= 1) {
    const int from = std::max(0, m - consecutive);
    out.lockin = LockIn(y, dt, t0, f, t0 + from * T, t0 + m * T);
  }
  return out;
}

}  // namespace gleb::analysis
