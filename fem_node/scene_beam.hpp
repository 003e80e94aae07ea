#pragma once
/// The scene's beam as the FEM builds it (fem_node, and the one-process implicit coupling in
/// launch/implicit.hpp): the discretisation, the loads it applies and its initial state.
#include <Eigen/Dense>
#include <vector>

#include "common/scene.hpp"
#include "fem_node/beam.hpp"

namespace gleb::fem {

BeamParams BeamParamsOf(const BeamSpec& b);

/// The scene's loads as the FEM applies them. The support drive (the supports' acceleration
/// a(t), up) is, in the supports' frame, the uniform inertial load -rho A a(t) (docs/forced.md,
/// "Support motion"); rho_a = the beam's mass per length.
std::vector<Load> SceneLoads(const std::vector<LoadSpec>& in, double rho_a);

/// The beam of a scene: model, loads, gravity and the initial displacement (full DOFs).
struct SceneBeam {
  explicit SceneBeam(const Scene& s);
  BeamModel model;
  std::vector<Load> loads;
  Eigen::VectorXd gravity, u0;
  /// Gravity and the scene's loads at t (full DOFs).
  Eigen::VectorXd External(double t) const { return gravity + model.LoadVector(loads, t); }
};

}  // namespace gleb::fem
