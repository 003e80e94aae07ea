#pragma once
/// Compares a recorded validation run (HDF5 from logger_node) with the independent rigid
/// point-mass solution: the disk centre's vertical displacement against the modal midspan
/// displacement, for the balanced forcing F(t) = W + A(t) sin(2 pi 5 t).
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "common/h5.hpp"
#include "tests/reference/point_mass_modal.hpp"

namespace gleb::reference {

struct Comparison {
  double max_error;     ///< m
  double peak_to_peak;  ///< of the reference, m
  double relative() const { return max_error / peak_to_peak; }
};

/// `weight` = the constant part of the midspan force (N); disk mass from the validation disk.
inline Comparison CompareBalanced(const std::string& h5_path, double weight, int modes = 16) {
  auto f = h5::File::Open(h5_path);
  const std::vector<double> t = h5::Read(f.id(), "/dem/time");
  const std::vector<double> y = h5::Read(f.id(), "/dem/y");
  PointMassBeamParams p;
  p.point_mass = 1600 * M_PI * 0.02 * 0.02 * 2.5e-4;
  p.modes = modes;
  auto F = [weight](double tt) {
    return weight + 0.02465 * std::min(tt / 0.5, 1.0) * std::sin(2 * M_PI * 5 * tt);
  };
  const std::vector<double> ref = SimulateMidspan(p, F, t.back(), 1e-5, t);
  double lo = 1e300, hi = -1e300, err = 0;
  for (size_t i = 0; i < t.size(); ++i) {
    lo = std::min(lo, ref[i]);
    hi = std::max(hi, ref[i]);
    err = std::max(err, std::fabs((y[i] - y[0]) - ref[i]));
  }
  return {err, hi - lo};
}

}  // namespace gleb::reference
