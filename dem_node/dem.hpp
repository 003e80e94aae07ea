#pragma once
/// The discrete-element system (SPEC §1, §2, §4): disks, their contacts with each other, the
/// rigid walls and floor, and the beam; Gear 5th-order predictor–corrector or velocity Verlet
/// for translation and rotation. The contact-model combination is resolved once at
/// construction into one force-loop instantiation (no per-contact branches on model choice).
#include <Eigen/Dense>
#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/scene.hpp"
#include "dem_node/aligned.hpp"
#include "dem_node/beam_surface.hpp"
#include "dem_node/block_scheduler.hpp"
#include "dem_node/compliant_contact_solver.hpp"
#include "dem_node/contact.hpp"
#include "dem_node/contact_models.hpp"
#include "dem_node/neighbor.hpp"
#include "dem_node/pair_kernel.hpp"

// (ckpt::Writer and ckpt::Reader: declared in dem_node/neighbor.hpp.)
namespace gleb::dem {

struct ContactEvent {
  double time;
  int kind;  ///< 1 lift-off, 2 touch-down
  int disk;
};

/// Forces the rigid boundaries and the beam took (N, on the boundary).
struct Reactions {
  double left_x = 0, left_y = 0, right_x = 0, right_y = 0, floor_x = 0, floor_y = 0;
  double beam_y = 0;
  void Add(const Reactions& o, double w) {
    left_x += w * o.left_x, left_y += w * o.left_y, right_x += w * o.right_x;
    right_y += w * o.right_y, floor_x += w * o.floor_x, floor_y += w * o.floor_y;
    beam_y += w * o.beam_y;
  }
};

/// One open contact, for force-chain snapshots.
struct ContactRecord {
  int a, b;       ///< disk a; disk b >= 0, or -1 left wall, -2 right wall, -3 floor, -4 beam
  double x, y;    ///< contact point (m)
  double fn, ft;  ///< normal and tangential force on a (N), ft along t = (-n_y, n_x)
};

/// Result of one coupling window.
struct WindowResult {
  Reactions reactions;   ///< averaged over the window's DEM steps
  Eigen::VectorXd load;  ///< window-averaged nodal load on the beam, full DOFs
  int beam_contacts = 0;
  double max_overlap = 0;  ///< largest disk–beam overlap in the window (m)
  /// With BeamWindow::path: the nodal load of each of the window's DEM steps (full DOFs).
  std::vector<Eigen::VectorXd> step_loads;
};

/// Beam as seen during a window: explicit schemes use the start state carried on with its
/// velocity; the compliant scheme uses the FEM's free prediction at the window's end plus the
/// compliance (docs/coupling.md).
struct BeamWindow {
  BeamKinematics start;
  bool compliant = false;
  BeamKinematics free_end;
  /// Compliant windows of n > 1 DEM steps (docs/coupling.md, "Multi-rate compliant windows"):
  /// substep j meets the cubic-Hermite interpolation in time between `start` and the end state
  /// free_end + G F (F the window-averaged load), solving its contact against the compliance
  /// w(tau_j) (n-j+1)/n G on top of the loads already committed. false: every substep meets
  /// free_end with the whole G (the single-rate scheme; n = 1 is the same either way).
  bool multirate = false;
  /// The implicit scheme's iterate (docs/coupling.md, "Implicit windows"): the beam at the end
  /// of each of the window's n DEM steps, which step j meets: an explicit contact, as the
  /// serial scheme's; with `compliant` (and the compliance set) the state is the beam without
  /// step j's own load, and the contact is solved against the compliance as the single-rate
  /// compliant scheme's. `start`, `free_end` and `multirate` are then unused, and
  /// WindowResult::step_loads returns each step's load. Empty: the schemes above.
  std::vector<BeamKinematics> path;
};

/// The beam of scene `s` on a uniform mesh of s.beam.elements elements, as fem_node lays it out,
/// without compliance: for stepping a scene's DEM alone (benchmarks, tools).
BeamGeometry UniformBeamGeometry(const Scene& s);

class DemSystem {
 public:
  /// `beam` may have no nodes: a DEM-only system (walls and floor only).
  DemSystem(const Scene& scene, BeamGeometry beam);
  ~DemSystem();

  /// Places disks with rest_on_beam on the initial beam surface with the overlap that carries
  /// their weight; sets initial accelerations. Call once before stepping.
  void PlaceInitial(const BeamKinematics& beam0);
  /// Contact load on the beam at the current state (no time integration): the load at t = 0.
  Eigen::VectorXd CurrentLoad(const BeamKinematics& beam);
  /// Advances one window of n = scene.substeps DEM steps from t_start. Throws
  /// std::runtime_error on blow-up, naming the particle or contact and the time.
  WindowResult Window(double t_start, const BeamWindow& beam);
  /// DEM-only stepping (no beam): n steps from t_start.
  void Advance(double t_start, int n);

  int num_disks() const { return n_; }
  /// Positions and angles of the disks, in disk order.
  const Doubles& x() const { return Positions(0); }
  const Doubles& y() const { return Positions(1); }
  const Doubles& phi() const { return Positions(2); }
  /// Velocity of DOF d (0 x, 1 y, 2 rotation) of disk i.
  double velocity(int d, int i) const {
    const int s = slot_[i];
    return gear_ ? q_[d][1][s] / h_ : q_[d][1][s];
  }
  double mass(int i) const { return m_[slot_[i]]; }
  double radius(int i) const { return r_[slot_[i]]; }
  /// Where disk i's values are stored (see `slot_`); neighbors() is in slots.
  int slot(int i) const { return slot_[i]; }
  /// The disk stored in slot s, or -1 for a slot of the gap between two threads' blocks.
  int disk_at(int s) const { return disk_[s]; }
  double KineticEnergy() const;
  /// Reactions of the last DEM step (Window() also returns their window average).
  const Reactions& reactions() const { return react_; }
  /// Time integral of the reactions since t = 0 (N s).
  const Reactions& impulses() const { return impulse_; }
  /// Work of the support drive on the disks since t = 0 (J; 0 without one): the energy
  /// guard's balance counts it with the beam loads' work.
  double drive_work() const { return drive_work_; }
  /// The computed stable DEM step (s): contact period / 20 and the integrator's stability on
  /// the damped modes of a packing, at 1 % overlap (docs/dem_step.md, "The stable step").
  double StableStep() const { return dt_stable_; }
  /// The neighbour list, over slots (slot(), disk_at()).
  const NeighborList& neighbors() const { return nl_; }
  /// Sets the first disk of each thread's block (part[0] = 0, part[threads] = number of disks,
  /// increasing, multiples of 8), as Partition and Rebalance do: for tests, which check that
  /// moving the blocks changes no number. Rebalance moves them on from there.
  void SetBlocks(const std::vector<int>& part);

  std::vector<ContactEvent> TakeEvents();
  /// Every open contact with the forces of the last DEM step, in a fixed order.
  std::vector<ContactRecord> Contacts() const;
  void SetCompliance(Eigen::MatrixXd G, double velocity_factor);
  /// The whole state between two windows (checkpoints, dem_checkpoint.cpp): a system built
  /// from the same scene and beam (with its compliance set) that loads it steps on bitwise as
  /// this one would. Constants the constructor derives from the scene are not saved.
  void Save(ckpt::Writer& w) const;
  void Load(ckpt::Reader& r);
  bool has_compliance() const { return beam_.compliance.size() > 0; }

  /// The force loop of one model combination (defined in dem.cpp).
  struct Kernel;

 private:
  struct Work;  // per-thread scratch (dem.cpp)
  void ComputeForces(double t, const BeamKinematics* beam, Eigen::VectorXd* load, int* contacts,
                     double* max_overlap);
  /// n steps from t_start: one thread runs the phases below in order; several run them on
  /// their blocks in one parallel region for all n steps, two barriers per step (dem.cpp).
  /// `bw` null: no beam; `res` null: nothing accumulated (DEM-only stepping).
  void Run(double t_start, int n, const BeamWindow* bw, WindowResult* res);
  // The phases of a step over the slots [b, e) of a block (slot_) or pairs [kb, ke).
  void Predict(int b, int e);
  int PairRange(int kb, int ke);  ///< nonzero: some pair overlaps beyond its limit
  /// Thread id's pairs (nt threads; two: claimed from both ends, BlockScheduler::ClaimPairs).
  int PairPhase(int id, int nt);
  void Gather(int b, int e);
  /// Pair sums, walls and disk–beam contacts of slots [b, e) by thread `id` (per-disk outputs
  /// only; Tally sums them). implicit: only the beam search (CompliantBeam does the rest).
  void DiskForces(double t, int b, int e, int id, bool beam, bool implicit);
  void BeamBlock(double t, int b, int e, int id, bool implicit);
  /// The disk–beam contacts against the FEM's compliance (CompliantContactSolver).
  void CompliantBeam(double t);
  /// Gravity and rolling resistance on the forces (ComputeForces; Run has them in Correct).
  void Finish(int b, int e);
  /// The corrector of slots [b, e) with gravity and rolling resistance on the forces; nonzero
  /// iff some position or velocity is not finite. predict: then the next step's predictor in the
  /// same pass (Run: for every step of a window but the last), and *moved =
  /// NeighborList::MaxMoved2 of the predicted positions (-1 if the list is for another count).
  int Correct(int b, int e, bool predict, double* moved);
  void TouchEvents(double t, int b, int e, int id);
  /// Run's pieces: the beam surface of step j of n (`bw` null: no beam); the sums of step j of
  /// the window from t_start (into res if any), one thread; the threads' events, merged.
  void PrepareBeam(const BeamWindow* bw, int j, int n);
  void PredictBlock(int id);      ///< phase A of thread id
  bool RebuildDue(int nt) const;  ///< some thread's disks moved more than skin/2
  /// Phase C of member me: forces and correction of its block; false: stop (an error).
  bool DiskPhase(BlockScheduler::Member& me, double t, bool predict, bool beam, bool implicit);
  void FinishStep(double t_start, int j, int n, WindowResult* res);
  void MergeEvents();
  /// The constructor's pieces: per-disk and disk–beam constants in the slots (and skin_,
  /// uniform_); the state arrays, the disks at their scene positions and velocities.
  void SetDiskConstants();
  void SetInitialState();
  /// PlaceInitial's pieces: the rest_on_beam disks placed with the overlap that carries their
  /// weight (EquilibriumOverlap); every disk checked not to start inside the beam (throws,
  /// naming it) and its contact state set; the accelerations of the current forces.
  void RestOnBeam(const BeamKinematics& beam0);
  void CheckStartOnBeam(const BeamKinematics& beam0);
  void SetInitialAccelerations();
  /// The step's reactions, nodal load on the beam, beam contacts and largest overlap, summed
  /// from the per-disk outputs in disk order (the same numbers for any thread count).
  void Tally(Eigen::VectorXd* load, int* contacts, double* max_overlap);
  [[noreturn]] void ReportPairBlowUp(double t) const;
  [[noreturn]] void ReportNonFinite(double t, int b, int e) const;
  /// Rebuilds the neighbour list if needed: known = 1 rebuild, 0 do not, -1 check here.
  void MaybeRebuild(int known = -1);
  /// r_i + r_j, the overlap limit and the law constants of disks i and j.
  struct PairConsts {
    double rsum, xlim;
    PairConst pc;
  };
  PairConsts PairConstants(int i, int j) const;
  PairConsts uniform_pc_{};  ///< PairConstants(0, 0), for uniform_ (set once at start)
  /// Blocks of disks and of pairs per thread, balanced by an estimate of their cost
  /// (BlockScheduler::Partition).
  void Partition();
  /// Moves the block edges toward equal measured times of the threads (Run, now and then).
  void Rebalance();
  void CheckEnergy(double t);
  double StableStepEstimate() const;
  /// Every per-disk array, the neighbour list and the slot lists moved as `mv` says (the
  /// blocks moved: Partition, Rebalance, SetBlocks).
  void Relayout(const SlotMoves& mv);
  int slots() const { return sched_.layout().slots(); }
  const Doubles& Positions(int d) const;

  const Scene& scene_;
  BeamGeometry beam_;
  int n_ = 0;
  // The threads' blocks and the storage: disk i's per-disk values sit in slot_[i] = i + gap *
  // (its thread block), so that no 4 KB page holds data of two threads: the corrector's streams
  // scale ×1.85 on two threads instead of ×1.35 (bench/corrector_layout_bench; SlotLayout).
  BlockScheduler sched_;
  // The layout's maps under their names of old (the Kernel's loops use disk_).
  const std::vector<int>& slot_ = sched_.layout().slot();  ///< disk -> slot
  const std::vector<int>& disk_ = sched_.layout().disk();  ///< slot -> disk (-1: a gap slot)
  mutable std::array<Doubles, 3> ext_pos_;  ///< x(), y(), phi() in disk order (slots() > n_)
  mutable bool ext_stale_ = true;
  double h_;
  bool gear_;
  double g_;
  /// The support drive (scene.beam.support(), docs/forced.md): the disks feel gravity
  /// g_ + a(t) in the supports' frame, g_step_ at the current step (set by thread 0 in
  /// phase B, read in phase C); drive_work_: its work on the disks since t = 0 (J).
  std::optional<LoadSpec> support_;
  double g_step_;
  double drive_work_ = 0.0;
  ModelConst mc_;
  double skin_;
  bool uniform_ = false;  ///< every disk alike: one set of pair constants
  // Per disk, in its slot (slot_; the gap slots copy disk 0 but for zero mass and inverse
  // mass, and a slot a disk leaves is all zero: MoveEntries).
  std::vector<double> r_, m_, im_, iI_, thick_, a_ /* (1-nu^2)/E */, b_ /* (2-nu)/G */;
  // q_[d][k][i]: DOF d (x, y, phi), derivative k: Verlet k = 0 value, 1 rate, 2 acceleration;
  // Gear: scaled derivatives r_k = h^k / k! d^k q / dt^k.
  std::array<std::array<Doubles, 6>, 3> q_;
  std::array<Doubles, 3> f_;  ///< force x, y, torque
  Doubles fn_sum_;            ///< sum of |Fn| per disk (rolling resistance)
  // Pair forces of the neighbour list (on i): x, y, tangential along t, |Fn|.
  Doubles pfx_, pfy_, pft_, pfn_;
  NeighborList nl_;
  std::unique_ptr<Kernel> kernel_;
  // Walls (left, right, floor): tangential history per disk.
  std::array<Doubles, 3> wall_hist_;
  Doubles wall_force_;  ///< per disk and wall: fx, fy on the disk
  /// The slots of the disks near each wall at the last build.
  std::array<std::vector<int>, 3> wall_cand_;
  Doubles beam_hist_;
  Chars in_contact_, beam_touch_;
  BeamSurface surf_;  ///< the beam of the current DEM step
  // Disk–beam law constants per disk (R* = R, m* = m) and where the law ends.
  std::vector<double> beam_k0_, beam_eog_, beam_max_overlap_;
  /// Disk–beam candidate lists, one entry per slot (a block [b, e) lists its own from b), kept
  /// until the next step: the candidates, their raw closest points (RawPoints) and the contacts
  /// (BeamArgs: forces, overlap, normal, whether it touches, nodal loads fy N_q).
  struct BeamCandidates {
    Ints idx, el, fb, on;
    Doubles s, d2, dx, dy, w;
    Doubles fx, fy, ft, fn, xi, nx, ny;
    std::array<Doubles, 4> ld;
    std::vector<SurfacePoint> points;  ///< per slot: compliant scheme, its surface point
    void Assign(int slots);            ///< all zero, `slots` entries
  } bc_;
  std::unique_ptr<Work[]> work_;
  std::vector<ContactEvent> events_;
  Reactions react_, impulse_;
  Eigen::VectorXd step_load_;  ///< Run's scratch: one step's nodal load
  /// Multi-rate compliant window (BeamWindow::multirate): the sum S_j of the committed
  /// substeps' contact loads on the beam (full DOFs), the beam of the current substep and the
  /// scale of G its contact solve uses (1 otherwise).
  Eigen::VectorXd mr_load_;
  BeamKinematics mr_beam_;
  double mr_su_ = 1.0, mr_sv_ = 0.0;
  /// The many-contact solve in the beam's banded stiffness (null without a compliance, or
  /// where it is not banded: then the dense CompliantContactSolver).
  std::unique_ptr<BandedCompliantSolver> banded_;
  bool mr_on_ = false;
  bool keep_step_loads_ = false;  ///< Window with a BeamWindow::path: res->step_loads
  /// Prepares substep j of n of a multi-rate compliant window (thread 0, phase B).
  void PrepareMultirate(const BeamWindow& bw, int j, int n);
  double dt_stable_ = 0;
  double ke_check_ = -1;
  int64_t steps_ = 0;
};

}  // namespace gleb::dem
