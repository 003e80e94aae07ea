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
  Eigen::VectorXd gravity, u0;   ///< full DOFs
  Eigen::VectorXd gravity_free;  ///< gravity on the free DOFs
  /// Gravity and the scene's loads at t (full DOFs).
  Eigen::VectorXd External(double t) const { return gravity + model.LoadVector(loads, t); }
  /// The scene's loads without gravity at t on the free DOFs (they do work; gravity is
  /// potential).
  Eigen::VectorXd Applied(double t) const { return model.ToFree(model.LoadVector(loads, t)); }
  /// The energy guard's beam terms of a state on the free DOFs (J): v^T M v / 2, and
  /// u^T K u / 2 less gravity's work (gravity as potential energy).
  double Kinetic(const Eigen::VectorXd& v) const { return 0.5 * v.dot(model.M() * v); }
  double Potential(const Eigen::VectorXd& u) const {
    return 0.5 * u.dot(model.K() * u) - gravity_free.dot(u);
  }
};

}  // namespace gleb::fem
