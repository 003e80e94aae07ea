// Deterministic layer generation (issue 3): hexagonal close-packed monodisperse rows between
// the side walls on the straight beam, a seeded random polydisperse layer on a loose
// lattice that settles under gravity, or a given list of disks of one material (issue 16:
// a packing settled by an earlier run, scenes/size/).
#include <cmath>
#include <random>
#include <stdexcept>

#include "common/scene.hpp"

namespace gleb {

std::vector<DiskSpec> GenerateLayer(const LayerSpec& l, double width, double base_y) {
  std::vector<DiskSpec> out;
  auto add = [&](double x, double y, double r) {
    DiskSpec d;
    d.x = x;
    d.y = y;
    d.radius = r;
    d.thickness = l.thickness;
    d.density = l.density;
    d.youngs_modulus = l.youngs_modulus;
    d.poisson_ratio = l.poisson_ratio;
    out.push_back(d);
  };
  if (l.packing == "list") {  // given disks (e.g. a packing settled by an earlier run),
    // checked by the scene reader (inside the walls, on or above the support)
    for (size_t i = 0; i < l.xs.size(); ++i) add(l.xs[i], l.ys[i], l.radii[i]);
  } else if (l.packing == "hexagonal") {
    const double R = l.radius;
    const int n_even = static_cast<int>(std::floor(width / (2 * R) + 1e-9));
    if (n_even < 2) throw std::invalid_argument("radius too large for the width between walls");
    // Rows touch the walls (even rows) and each other; odd rows sit in the hollows.
    const double x0 = 0.5 * (width - 2 * R * n_even) + R;
    for (int row = 0; static_cast<int>(out.size()) < l.count; ++row) {
      const bool odd = row % 2;
      const int m = odd ? n_even - 1 : n_even;
      const double y = base_y + R + row * std::sqrt(3.0) * R;
      for (int k = 0; k < m && static_cast<int>(out.size()) < l.count; ++k)
        add(x0 + (odd ? R : 0.0) + 2 * R * k, y, R);
    }
  } else {  // random polydisperse on a square lattice with clearance
    std::mt19937_64 rng(l.seed);
    std::uniform_real_distribution<double> U(0.0, 1.0);
    const double pitch = 2 * l.radius_max + l.gap;
    const int per_row = static_cast<int>(std::floor(width / pitch + 1e-9));
    if (per_row < 1) throw std::invalid_argument("radius_max too large for the width");
    const double x0 = 0.5 * (width - pitch * per_row) + 0.5 * pitch;
    for (int i = 0; i < l.count; ++i) {
      const double r = l.radius_min + (l.radius_max - l.radius_min) * U(rng);
      const int row = i / per_row, col = i % per_row;
      add(x0 + col * pitch, base_y + 0.5 * pitch + row * pitch + 0.5 * l.gap, r);
    }
  }
  return out;
}

}  // namespace gleb
