#pragma once
/// The coupling scheme (docs/coupling.md), parsed once from the scene's coupling.scheme into
/// what each side needs to know; the nodes ask these properties, never the name.
#include <string>
#include <vector>

namespace gleb {

struct CouplingScheme {
  enum class Kind { kSerial, kParallel, kSerialCompliant, kImplicit };
  Kind kind = Kind::kSerial;
  /// Its name: the scene's value, in messages and the HDF5 attribute /coupling_scheme.
  const char* name = "serial";
  /// BEAM_STATE s carries the FEM step's free prediction of state s+1 (beam_state_t.*_free),
  /// and BEAM_MODEL the step's compliance: the FEM implementation must have one.
  bool fem_publishes_prediction = false;
  /// The DEM solves the disk–beam contact against the FEM step's compliance (free prediction +
  /// G F; a window of n DEM steps meets the beam interpolated in time between the window's
  /// start and end states, docs/coupling.md), instead of meeting a beam that moves on from t_s
  /// with its velocity (the explicit schemes, where the contact is a wall of the beam's
  /// material and enters the DEM's stable step).
  bool compliant_contact = false;
  /// The FEM's STEP s applies CONTACT_LOAD s - load_lag: 0 this window's load (the serial
  /// schemes), 1 the previous window's (parallel: both nodes compute at once; STEP 0 takes
  /// CONTACT_LOAD -1, the load at t = 0).
  int load_lag = 0;
  /// One line for docs and messages.
  const char* summary = "";
  /// Each window is iterated to convergence (DEM and FEM rolled back to the window's start
  /// between iterations, the loads accelerated by IQN-ILS or Aitken; docs/coupling.md,
  /// "Implicit windows"): the FEM takes the window's n DEM steps as n steps of its own with the
  /// DEM's load of each, the DEM meets the FEM's beam at the end of each of its steps. Runs in
  /// one process (build/launch/gleb_implicit); the bus protocol does not carry iterations.
  bool implicit_window = false;

  bool operator==(const CouplingScheme& o) const { return kind == o.kind; }
};

/// Every scheme, in the order of docs/coupling.md.
const std::vector<CouplingScheme>& CouplingSchemes();
/// Their names, for scene errors ("allowed: ...").
std::vector<std::string> CouplingSchemeNames();
/// The scheme of that name, or nullptr.
const CouplingScheme* FindCouplingScheme(const std::string& name);

}  // namespace gleb
