#include "common/coupling_scheme.hpp"

namespace gleb {

const std::vector<CouplingScheme>& CouplingSchemes() {
  using K = CouplingScheme::Kind;
  static const std::vector<CouplingScheme> kSchemes = {
      {K::kSerial, "serial", false, false, 0,
       "the DEM meets the beam of t_s moving on with its velocity; the FEM applies this "
       "window's load"},
      {K::kParallel, "parallel", false, false, 1,
       "as serial, but the FEM applies the previous window's load (both compute at once)"},
      {K::kSerialCompliant, "serial-compliant", true, true, 0,
       "the DEM solves the contact against the FEM step's free prediction and compliance; "
       "windows of any whole number of DEM steps (the beam interpolated in time)"},
      {K::kImplicit, "implicit", false, false, 0,
       "each window iterated to convergence (IQN-ILS or Aitken on the DEM's step loads, DEM "
       "and FEM rolled back between iterations), the FEM stepping with the DEM; one process "
       "only (build/launch/gleb_implicit)",
       true},
  };
  return kSchemes;
}

std::vector<std::string> CouplingSchemeNames() {
  std::vector<std::string> v;
  for (const auto& s : CouplingSchemes()) v.emplace_back(s.name);
  return v;
}

const CouplingScheme* FindCouplingScheme(const std::string& name) {
  for (const auto& s : CouplingSchemes())
    if (name == s.name) return &s;
  return nullptr;
}

}  // namespace gleb
