#pragma once
/// coupling.scheme = "implicit" (docs/coupling.md, "Implicit windows"): every coupling window
/// of n DEM steps is iterated until the DEM and the FEM agree on it. The FEM takes the window as
/// n steps of dem.dt, each with the DEM's load of that step; the DEM meets the FEM's beam at the
/// end of each of its steps. Between iterations both are rolled back to the window's start
/// (the DEM from an in-memory checkpoint, the FEM from its integrator's history) and the loads
/// are accelerated (IQN-ILS with the columns of earlier windows, Aitken, or a constant
/// relaxation). Converged, a window satisfies the equations of `serial-compliant` at one DEM
/// step per window, at any n.
///
/// It runs in one process, here, without the bus: the nodes' protocol has no iterations, so
/// the launchers refuse the scheme and name build/launch/gleb_implicit.
#include <Eigen/Dense>
#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "common/scene.hpp"

namespace gleb {

/// The next iterate of a fixed point x = H(x) from x and H(x) (preCICE's acceleration of a
/// coupling iteration): "constant" x + w r, "aitken" x + w_k r with Aitken's w_k, "iqn-ils" the
/// interface quasi-Newton of Degroote, Bathe & Vierendeels (2009, Comput. Struct. 87:793) with
/// the columns of the `reuse` windows before (r = H(x) - x throughout). The vectors are
/// compared in the scaled space diag(weights) x; the columns that are nearly dependent on newer
/// ones are dropped (a pivot below 1e-10 of the column's squared norm).
class FixedPointAcceleration {
 public:
  FixedPointAcceleration(std::string kind, double relaxation, int reuse, Eigen::VectorXd weights);
  void BeginWindow();
  /// The next iterate after x, given h = H(x).
  Eigen::VectorXd Next(const Eigen::VectorXd& x, const Eigen::VectorXd& h);
  /// The window converged at x with h = H(x): IQN-ILS takes the last difference as a column
  /// too, and keeps the window's columns for the next `reuse` windows.
  void EndWindow(const Eigen::VectorXd& x, const Eigen::VectorXd& h);
  /// IQN-ILS: the columns held now.
  int columns() const { return static_cast<int>(dr_.size()); }

 private:
  void AddColumn(Eigen::VectorXd dr, Eigen::VectorXd dh);
  void DropColumn(int k);
  std::string kind_;
  double relaxation_;
  int reuse_;
  Eigen::VectorXd w_;
  int iteration_ = 0;  ///< Next() calls in this window
  Eigen::VectorXd r_prev_, h_prev_;
  double omega_ = 0;  ///< Aitken's last factor
  // IQN-ILS columns, oldest first, scaled: differences of residuals and of H's values; their
  // Gram matrix; how many each earlier window left (oldest first), and this window's count.
  std::vector<Eigen::VectorXd> dr_, dh_;
  Eigen::MatrixXd gram_;
  std::deque<int> window_columns_;
  int this_window_ = 0;
};

struct ImplicitStats {
  int64_t windows = 0;
  int64_t iterations = 0;     ///< over every window
  int most_iterations = 0;    ///< in one window
  double worst_residual = 0;  ///< the largest accepted relative residual
  /// The energy guard's largest (E - E(0) - allowance) / (K_max + floor), and when (it fires
  /// above 0.05; docs/coupling.md, "Energy guard").
  double energy_worst = 0, energy_worst_time = 0;
};

/// Runs the scene (coupling.scheme = "implicit", with [beam] and [dem]) in this thread and
/// writes its output file (the datasets of docs/hdf5_layout.md, "gleb_implicit files"). Throws
/// std::runtime_error naming the window when one does not converge in
/// coupling.max_iterations, or the state blows up. progress: a line on stderr every 10 %.
ImplicitStats RunImplicit(const Scene& s, bool progress);

}  // namespace gleb
