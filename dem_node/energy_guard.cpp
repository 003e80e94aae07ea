#include "dem_node/energy_guard.hpp"

#include <algorithm>
#include <cstdio>
#include <stdexcept>

#include "dem_node/dem.hpp"

namespace gleb::dem {

namespace {
std::string Sci(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3e", v);
  return b;
}
}  // namespace

void EnergyGuard::Start(const DiskWeights& w) {
  weight_ = w.weight;
  floor_ = kFloor * w.weight_radius;
  started_ = true;
}

void EnergyGuard::Check(const EnergySample& s, const std::string& implementation,
                        const std::string& scheme) {
  const double ke = s.beam_kinetic + s.disk_kinetic;
  const double e = ke + s.beam_potential + s.disk_potential - s.load_work;
  if (!e0_) e0_ = e;
  ke_max_ = std::max(ke_max_, ke);
  overlap_max_ = std::max(overlap_max_, s.max_overlap);
  const double gain = e - *e0_, allowance = weight_ * overlap_max_, scale = ke_max_ + floor_;
  const double ratio = (gain - allowance) / scale;
  if (ratio > worst_) {
    worst_ = ratio;
    worst_t_ = s.t;
  }
  if (ratio > kTolerance)
    throw std::runtime_error(
        "energy guard: the coupled system gained " + Sci(gain) + " J since t = 0 by t = " +
        std::to_string(s.t) + " s (E = " + Sci(e) + " J: beam kinetic " + Sci(s.beam_kinetic) +
        " + potential " + Sci(s.beam_potential) + ", disks kinetic " + Sci(s.disk_kinetic) +
        " + potential " + Sci(s.disk_potential) + ", minus the beam loads' work " +
        Sci(s.load_work) + "; E(0) = " + Sci(*e0_) + " J). Less an allowance of " + Sci(allowance) +
        " J for the energy of the contacts at rest, that is " + Sci(ratio) +
        " x the largest kinetic energy so far (" + Sci(scale) +
        " J, floor included); the guard fires above " + Sci(kTolerance) +
        ". Beam, disks and contacts are passive, so this is a numerical instability, likely "
        "of beam.implementation = \"" +
        implementation + "\" with coupling.scheme = \"" + scheme + "\"; " +
        EnergyGuardAdvice(implementation, scheme) +
        " (coupling.energy_guard = false turns this check off)");
}

std::string EnergyGuardAdvice(const std::string& implementation, const std::string& scheme) {
  // Stable on stiff contacts (docs/coupling.md, "Energy guard"): the compliant scheme with a
  // dissipative implementation. The advice names only what the scene does not already use.
  const bool dissipative =
      implementation == "galerkin-newmark" || implementation == "generalized-alpha";
  const std::string smaller = "or a smaller coupling.window";
  // The implicit scheme solves the compliant scheme's equations (docs/coupling.md, "Implicit
  // windows"): the same advice, keeping it.
  if (scheme != "serial-compliant" && scheme != "implicit") {
    if (dissipative)
      return "keep beam.implementation = \"" + implementation +
             "\" and set coupling.scheme = \"serial-compliant\" (stiff contacts), " + smaller;
    return "set coupling.scheme = \"serial-compliant\" (stiff contacts) with "
           "beam.implementation = \"galerkin-newmark\" or \"generalized-alpha\", " +
           smaller;
  }
  if (dissipative) return "try a smaller coupling.window or dem.dt";
  return "set beam.implementation = \"galerkin-newmark\" or \"generalized-alpha\" "
         "(dissipative; keep coupling.scheme = \"" +
         scheme + "\"), " + smaller;
}

EnergySample SampleEnergy(double t, const beam_state_t& b, const DemSystem& d, double g,
                          double max_overlap) {
  EnergySample s;
  s.t = t;
  s.beam_kinetic = b.kinetic_energy;
  s.beam_potential = b.potential_energy;
  s.load_work =
      b.load_work + d.drive_work();  // the beam loads' and the support drive's on the disks
  s.disk_kinetic = d.KineticEnergy();
  for (int i = 0; i < d.num_disks(); ++i) s.disk_potential += d.mass(i) * g * d.y()[i];
  s.max_overlap = max_overlap;
  return s;
}

DiskWeights WeightsOf(const DemSystem& d, double g) {
  DiskWeights w;
  for (int i = 0; i < d.num_disks(); ++i) {
    w.weight += d.mass(i) * std::max(g, 1.0);
    w.weight_radius += d.mass(i) * std::max(g, 1.0) * d.radius(i);
  }
  return w;
}

}  // namespace gleb::dem
