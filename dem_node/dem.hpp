#pragma once
/// The discrete-element system: disks, their contact with the beam, time integration.
/// Built so that disk–disk and wall contacts (granular layers) add force terms in
/// ComputeForces() without changing the integrators or the coupling.
#include <Eigen/Dense>
#include <memory>
#include <string>
#include <vector>

#include "common/scene.hpp"
#include "dem_node/beam_surface.hpp"
#include "dem_node/contact.hpp"

namespace gleb::dem {

struct Disk {
  double radius, thickness, mass, inertia;
  Hertz2D beam_law;  ///< disk–beam normal law (m* = the disk's mass: documented choice)
};

struct ContactEvent {
  double time;
  int kind;  ///< 1 lift-off, 2 touch-down
  int disk;
};

/// Result of one coupling window.
struct WindowResult {
  Eigen::VectorXd load;  ///< window-averaged nodal load on the beam, full DOFs
  int beam_contacts = 0;
  double max_overlap = 0;
};

/// Beam as seen during a window: explicit schemes use the start state extrapolated with its
/// velocity; the compliant scheme uses the FEM's free prediction at the window's end plus the
/// compliance (SPEC reconstruction, docs/coupling.md).
struct BeamWindow {
  BeamKinematics start;  ///< state at t_s
  bool compliant = false;
  BeamKinematics free_end;  ///< compliant: state at t_{s+1} without contact load
};

class DemSystem {
 public:
  DemSystem(const Scene& scene, BeamGeometry beam);
  /// Places disks with rest_on_beam on the initial beam surface with the overlap that carries
  /// their weight; checks that no disk starts inside the beam beyond the law's validity.
  void PlaceInitial(const BeamKinematics& beam0);
  /// Contact load on the beam at the current state and the given beam kinematics (no time
  /// integration): the load at t = 0 that the FEM needs for its initial acceleration.
  Eigen::VectorXd CurrentLoad(const BeamKinematics& beam);
  /// Advances t_s -> t_s + n h. Throws std::runtime_error on blow-up, naming disk and time.
  WindowResult Window(double t_start, const BeamWindow& beam);

  /// The FEM's step compliance can arrive after the geometry (the FEM factors once it has
  /// the DEM's load at t = 0).
  void SetCompliance(Eigen::MatrixXd G, double velocity_factor) {
    beam_.compliance = std::move(G);
    beam_.velocity_factor = velocity_factor;
  }
  bool has_compliance() const { return beam_.compliance.size() > 0; }
  int num_disks() const { return static_cast<int>(disks_.size()); }
  const Eigen::VectorXd& x() const { return r_[0]; }  ///< [x0, y0, phi0, x1, ...]
  Eigen::VectorXd velocity() const;                   ///< same layout
  /// Events since the last call.
  std::vector<ContactEvent> TakeEvents();

 private:
  /// Forces on the disks at positions X, velocities V; the nodal load on the beam goes to
  /// `load`. Beam kinematics fixed (explicit) or answering with the compliance (compliant).
  void ComputeForces(const Eigen::VectorXd& X, const Eigen::VectorXd& V, const BeamKinematics& beam,
                     bool compliant, double t, Eigen::VectorXd* acc, Eigen::VectorXd* load,
                     int* contacts, double* max_overlap);
  void StepVerlet(double t, const BeamKinematics& beam, bool compliant, Eigen::VectorXd* load,
                  int* contacts, double* max_overlap);
  void StepGear(double t, const BeamKinematics& beam, bool compliant, Eigen::VectorXd* load,
                int* contacts, double* max_overlap);
  void CheckFinite(double t) const;

  const Scene& scene_;
  BeamGeometry beam_;
  std::vector<Disk> disks_;
  double h_;
  int substeps_;
  bool gear_;
  double g_;
  // r_[0] positions, r_[1] velocities (Verlet) or scaled derivatives r_k = h^k/k! d^k x/dt^k
  // (Gear); acc_ accelerations (Verlet).
  Eigen::VectorXd r_[6];
  Eigen::VectorXd acc_;
  std::vector<char> in_contact_;
  std::vector<ContactEvent> events_;
};

}  // namespace gleb::dem
