#include "fem_node/scene_beam.hpp"

namespace gleb::fem {

BeamParams BeamParamsOf(const BeamSpec& b) {
  BeamParams p;
  p.length = b.length;
  p.thickness = b.thickness;
  p.depth = b.depth;
  p.density = b.density;
  p.youngs_modulus = b.youngs_modulus;
  p.poisson_ratio = b.poisson_ratio;
  p.elements = b.elements;
  p.boundary = b.boundary;
  p.k_trans_left = b.k_trans_left;
  p.k_rot_left = b.k_rot_left;
  p.k_trans_right = b.k_trans_right;
  p.k_rot_right = b.k_rot_right;
  p.theory = b.theory;
  p.shear_coefficient = b.shear_coefficient;
  p.rayleigh_alpha = b.rayleigh_alpha;
  p.rayleigh_beta = b.rayleigh_beta;
  return p;
}

std::vector<Load> SceneLoads(const std::vector<LoadSpec>& in, double rho_a) {
  std::vector<Load> out;
  for (const auto& l : in) {
    Load o;
    const bool support = l.type == "support";
    o.kind = l.type == "uniform" || support ? Load::Kind::kUniform : Load::Kind::kPoint;
    o.x = l.x;
    o.offset = support ? -rho_a * l.offset : l.offset;
    o.envelope = l.envelope;
    if (support)
      for (auto& [t, v] : o.envelope) v *= -rho_a;
    o.frequency = l.frequency;
    o.phase = l.phase;
    o.sweep_frequencies = l.sweep_frequencies;
    o.sweep_start = l.sweep_start;
    out.push_back(o);
  }
  return out;
}

SceneBeam::SceneBeam(const Scene& s)
    : model(BeamParamsOf(s.beam)), loads(SceneLoads(s.beam.loads, model.mass_per_length())) {
  gravity = s.beam.gravity ? model.UniformLoad(-model.mass_per_length() * s.gravity)
                           : Eigen::VectorXd::Zero(model.num_full_dof());
  gravity_free = model.ToFree(gravity);
  u0 = Eigen::VectorXd::Zero(model.num_full_dof());
  if (s.beam.initial_state == "static")
    u0 = model.StaticSolve(
        gravity + model.LoadVector(SceneLoads(s.beam.initial_loads, model.mass_per_length()), 0.0));
}

}  // namespace gleb::fem
