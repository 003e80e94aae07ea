#pragma once
/// The energy guard (docs/coupling.md, "Energy guard", where it is derived): the coupled beam +
/// disks system is passive, so a run whose mechanical energy grows beyond what the contacts at
/// rest can hold is numerically unstable and is stopped, naming the FEM implementation and the
/// coupling scheme. It fires when
///   E(t) - E(0) > G xi_max + kTolerance (K_max(t) + kFloor sum_i m_i max(g, 1) R_i),
/// E = beam kinetic + potential - work of the beam loads + disks kinetic + potential,
/// G = sum_i m_i max(g, 1), xi_max = the largest disk-beam overlap so far, K_max(t) = the
/// largest kinetic energy (beam + disks) over [0, t].
#include <gleb/beam_state_t.hpp>
#include <optional>
#include <string>

namespace gleb::dem {

class DemSystem;

/// The energies of the beam and the disks at one time t (J).
struct EnergySample {
  double t = 0;                                                ///< s
  double beam_kinetic = 0, beam_potential = 0, load_work = 0;  ///< beam_state_t
  double disk_kinetic = 0;    ///< sum_i m_i |v_i|^2 / 2 + I_i omega_i^2 / 2
  double disk_potential = 0;  ///< sum_i m_i g y_i
  double max_overlap = 0;     ///< m, the largest disk-beam overlap of the last window
};

/// What the allowance and the floor scale with: sum_i m_i max(g, 1) (N) and
/// sum_i m_i max(g, 1) R_i (J).
struct DiskWeights {
  double weight = 0, weight_radius = 0;
};

class EnergyGuard {
 public:
  static constexpr double kTolerance = 0.05;  ///< of K_max + floor
  static constexpr double kFloor = 1e-4;      ///< of sum_i m_i max(g, 1) R_i

  /// Before the first Check: the disks' weights.
  void Start(const DiskWeights& w);
  bool started() const { return started_; }
  /// The first call fixes E(0). Throws std::runtime_error when the guard fires, with the
  /// energies, the implementation and the scheme by name.
  void Check(const EnergySample& e, const std::string& implementation, const std::string& scheme);
  /// True once E(0) is known.
  bool active() const { return e0_.has_value(); }
  /// Largest (E(t) - E(0) - allowance) / (K_max + floor) so far, and when.
  double worst() const { return worst_; }
  double worst_time() const { return worst_t_; }
  /// Its whole state (checkpoints).
  struct State {
    int started = 0, has_e0 = 0;
    double e0 = 0, weight = 0, floor = 0, ke_max = 0, overlap_max = 0, worst = 0, worst_t = 0;
  };
  State state() const {
    return {started_,     e0_.has_value(), e0_.value_or(0.0), weight_, floor_, ke_max_,
            overlap_max_, worst_,          worst_t_};
  }
  void set_state(const State& s) {
    started_ = s.started != 0;
    e0_ = s.has_e0 ? std::optional<double>(s.e0) : std::nullopt;
    weight_ = s.weight, floor_ = s.floor, ke_max_ = s.ke_max, overlap_max_ = s.overlap_max;
    worst_ = s.worst, worst_t_ = s.worst_t;
  }

 private:
  bool started_ = false;
  std::optional<double> e0_;
  double weight_ = 0, floor_ = 0, ke_max_ = 0, overlap_max_ = 0, worst_ = -1e300, worst_t_ = 0;
};

/// What the guard's message advises for a scene of this FEM implementation and coupling
/// scheme: never the implementation or scheme the scene already uses.
std::string EnergyGuardAdvice(const std::string& implementation, const std::string& scheme);

/// The sample of beam state b and the disks of d at the same time t (gravity g, m/s^2).
EnergySample SampleEnergy(double t, const beam_state_t& b, const DemSystem& d, double g,
                          double max_overlap);
DiskWeights WeightsOf(const DemSystem& d, double g);

}  // namespace gleb::dem
