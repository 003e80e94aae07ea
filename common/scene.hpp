#pragma once
/// A scene: one TOML file read by every node, validated whole before any node starts.
/// Errors name the file, line, key, value and what is allowed (SceneError).
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "common/coupling_scheme.hpp"

namespace gleb {

/// Bad user input in a scene file.
class SceneError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct LoadSpec {
  std::string type =
      "point";          ///< "point" | "uniform" | "support" (m/s^2, the supports' acceleration)
  double x = 0.0;       ///< m (point)
  double offset = 0.0;  ///< N or N/m
  std::vector<std::pair<double, double>> envelope;  ///< (t, amplitude), piecewise linear
  double frequency = 0.0;                           ///< Hz; 0: no sine factor
  double phase = 0.0;                               ///< rad
  /// A stepped-sine sweep instead of `frequency` (docs/forced.md): the drive dwells
  /// sweep_periods whole periods at each frequency in turn, phase-continuous (every dwell
  /// starts at `phase`), and holds the last one after; sweep_start[i] is when dwell i starts.
  std::vector<double> sweep_frequencies;
  int sweep_periods = 0;
  std::vector<double> sweep_start;
  /// The end of the sweep's last dwell (s), 0 without a sweep.
  double sweep_end() const {
    return sweep_frequencies.empty()
               ? 0.0
               : sweep_start.back() + sweep_periods / sweep_frequencies.back();
  }
};

struct BeamSpec {
  std::string implementation = "galerkin-newmark";
  double length = 0.1, thickness = 2.5e-4, depth = 2.5e-4;
  int elements = 50;
  double density = 8575.0, youngs_modulus = 103e9, poisson_ratio = 0.34;
  std::string boundary =
      "clamped-clamped";  ///< clamped-clamped | pinned-pinned | cantilever | springs
  double k_trans_left = 0, k_rot_left = 0, k_trans_right = 0, k_rot_right = 0;  ///< springs
  std::string theory = "euler-bernoulli";  ///< euler-bernoulli | timoshenko
  double shear_coefficient = 5.0 / 6.0;
  double rayleigh_alpha = 0, rayleigh_beta = 0;  ///< C = alpha M + beta K
  double rho_infinity = 0.8;                     ///< generalized-alpha
  int modes = 10;                                ///< modal
  bool gravity = true;                           ///< beam self-weight as a uniform load
  std::string initial_state = "straight";        ///< "straight" | "static"
  std::vector<LoadSpec> initial_loads;           ///< constant loads defining the "static" start
  std::vector<LoadSpec> loads;                   ///< applied loads, functions of time
  /// The support drive among `loads` (type "support": the supports' vertical acceleration,
  /// m/s^2, up; docs/forced.md, "Support motion"), or null.
  const LoadSpec* support() const {
    for (const auto& l : loads)
      if (l.type == "support") return &l;
    return nullptr;
  }
};

struct DiskSpec {
  double x = 0.0, y = 0.0;    ///< centre, m
  bool rest_on_beam = false;  ///< place on the beam's initial surface in equilibrium
  double radius = 0.0, thickness = 0.0, density = 0.0, youngs_modulus = 0.0, poisson_ratio = 0.0;
  double vx = 0.0, vy = 0.0, omega = 0.0;
  int line = 0;  ///< source line of the [[dem.disks]] entry, for messages
};

/// A generated layer of disks between the side walls on the straight beam.
struct LayerSpec {
  std::string packing = "none";  ///< "none" | "hexagonal" | "random" | "list"
  int count = 0;
  double radius = 0;                      ///< hexagonal: the disks' radius (m)
  double radius_min = 0, radius_max = 0;  ///< random: uniform radii in [min, max]
  uint64_t seed = 1;
  double density = 0, youngs_modulus = 0, poisson_ratio = 0, thickness = 0;
  double gap = 0;                     ///< random: clearance between lattice sites (m)
  std::vector<double> xs, ys, radii;  ///< list: each disk's centre and radius (m)
};

struct DemSpec {
  std::string integrator = "gear5";  ///< "gear5" | "velocity-verlet"
  double dt = 0.0;                   ///< s
  // contact model (SPEC §2), chosen by keyword (common/contact_keywords.hpp; the DEM registry
  // dem_node/contact_registry.hpp)
  std::string normal_law = "hertz2d";  ///< "hertz2d" | "linear"
  std::string tangential = "none";     ///< "none" | "mindlin" | "linear"
  std::string rolling = "none";        ///< "none" | "constant" (paper eq. 10)
  double restitution = 0.6;
  double friction = 0.3;
  double rolling_friction = 0.03;
  bool allow_attraction = false;
  double contact_time = 0.0;          ///< linear law: s
  double kt_ratio = 2.0 / 7.0;        ///< linear tangential: kt / kn
  double max_overlap_fraction = 0.1;  ///< blow-up guard: overlap / radius
  double skin = 0.0;                  ///< neighbour-list skin, m (0: 0.3 x the smallest radius)
  int threads = 1;                    ///< OpenMP threads in the force loop
  bool allow_unstable_dt = false;     ///< run even if dt exceeds the computed stable step
  bool wall_left = false, wall_right = false;  ///< rigid walls at x = 0 and x = beam length
  bool has_floor = false;  ///< a rigid floor at y = floor_y (instead of, or above, the beam)
  double floor_y = 0.0;
  /// DEM-only scenes (no [beam]; Scene::has_beam false): dem.walls.width, youngs_modulus and
  /// poisson_ratio, the side walls' distance (right wall at x = width) and the rigid walls'
  /// and floor's material. With a beam they are unused: Scene::domain_width() and
  /// wall_material() give beam.length and the beam's material then.
  double width = 0.0;
  double wall_youngs_modulus = 0.0, wall_poisson_ratio = 0.0;
  LayerSpec layer;
  std::vector<DiskSpec> disks;
};

struct Scene {
  std::string path, text, hash;
  std::string name;
  std::string run_id;  ///< [A-Za-z0-9]{1,20}
  double duration = 0.0;
  double gravity = 9.81;
  // coupling
  CouplingScheme scheme;  ///< coupling.scheme: serial (default), parallel, serial-compliant
  double window = 0.0;
  int substeps = 1;
  int64_t num_steps = 0;
  int timeout_ms = 500;
  int max_tries = 8;
  /// coupling.horizon: windows the coordinator grants ahead of the last fully reported one
  /// (docs/protocol.md); 1 is the plain lockstep (one STEP per window, every window waits).
  int64_t horizon = 8;
  /// dem_node stops the run when the coupled energy grows (docs/coupling.md, "Energy guard").
  bool energy_guard = true;
  /// coupling.scheme = "implicit" (docs/coupling.md, "Implicit windows"): how each window's
  /// iterations are accelerated ("iqn-ils", "aitken", "constant"), the relative tolerance on
  /// the DEM's step loads, the iterations allowed per window, the first (and, for
  /// "constant", every) relaxation factor, and how many earlier windows' iterations IQN-ILS
  /// reuses.
  struct Implicit {
    std::string acceleration = "iqn-ils";
    double tolerance = 1e-6;
    int max_iterations = 100;
    double relaxation = 0.5;
    int reuse = 8;
  } implicit;
  // output
  bool output = true;
  std::string output_file;
  double output_interval = 0.0;  ///< output.interval: the beam's rows (and the spectrum's)
  int64_t record_every = 1;
  /// output.disk_interval: rows of the disk state (/dem), a whole multiple of output.interval
  /// (default: equal), so that every disk row has its beam row (docs/hdf5_layout.md).
  double disk_interval = 0.0;
  int64_t disk_record_every = 1;        ///< windows per disk row
  int deflate = 1;                      ///< output.deflate: shuffle + deflate level, 0 = no filters
  bool confirm = true;                  ///< the coordinator waits for the logger at recorded steps
  std::vector<int64_t> snapshot_steps;  ///< force-chain snapshots (from snapshot_times)
  int64_t snapshot_every = 0;           ///< and every n windows (0: none)
  std::string lcm_log;                  ///< the logger also writes every message it got here
  /// output.checkpoint_interval (s; 0: none) as windows: every node writes its state at the
  /// boundaries before windows m * checkpoint_every (common/checkpoint.hpp).
  double checkpoint_interval = 0.0;
  int64_t checkpoint_every = 0;
  /// Not from the file: the boundary a resumed run starts at (--resume K), -1 from t = 0.
  int64_t resume_step = -1;
  bool spectrum = false;       ///< spectrum of the mean beam displacement at the end
  double spectrum_from = 0.0;  ///< s
  /// False for a DEM-only scene (no [beam] table): disks on a rigid floor between rigid side
  /// walls (dem.walls); then no fem_node runs and `beam` holds unused defaults.
  bool has_beam = true;
  BeamSpec beam;
  bool has_dem = false;
  DemSpec dem;

  bool needs_dem() const { return has_dem; }
  bool needs_fem() const { return has_beam; }
  /// Where the right side wall stands (m; the left is at x = 0): beam.length, or
  /// dem.walls.width without a beam.
  double domain_width() const { return has_beam ? beam.length : dem.width; }
  /// The rigid walls' and floor's (E, nu): the beam's (SPEC §2), or dem.walls' without a beam.
  std::pair<double, double> wall_material() const {
    return has_beam ? std::pair{beam.youngs_modulus, beam.poisson_ratio}
                    : std::pair{dem.wall_youngs_modulus, dem.wall_poisson_ratio};
  }
  bool needs_logger() const { return output; }
  bool IsSnapshotStep(int64_t k) const;
  /// The logger writes the disk state (/dem rows) at t_k: t = 0, the end, every
  /// disk_record_every windows and the snapshots (a subset of the recorded states).
  bool IsDiskRecordStep(int64_t k) const;
  double time(int64_t step) const { return static_cast<double>(step) * window; }
};

/// Reads and validates a scene file; throws SceneError.
Scene LoadScene(const std::string& path);
/// The whole text of a file; throws SceneError "<path>: cannot open <what>" if it cannot.
std::string ReadTextFile(const std::string& path, const std::string& what = "file");
/// `text` with its first occurrence of `key` replaced, up to the end of that line, by `repl`
/// (scene variants for benchmarks and tools); throws SceneError if `key` is not in it.
std::string ReplaceLine(std::string text, const std::string& key, const std::string& repl);
/// Parses scene text (path is used in messages); throws SceneError.
Scene ParseScene(const std::string& text, const std::string& path);
/// ParseScene with `key=value` overrides applied to the parsed TOML before validation, so each
/// is checked like the file (errors end with the list of overrides). The key is dotted
/// (`coupling.window`, `dem.disks.0.youngs_modulus`: an integer indexes an array of tables), the
/// value a TOML value (`1e-5`, `"gear5"`, `true`) or a bare word taken as a string
/// (`coupling.scheme=serial`). Missing tables are created. With overrides, Scene::text is the
/// overridden table written back as TOML (with a first comment line naming the overrides).
Scene ParseScene(const std::string& text, const std::string& path,
                 const std::vector<std::string>& overrides);
/// LoadScene with overrides (see ParseScene).
Scene LoadScene(const std::string& path, const std::vector<std::string>& overrides);
/// Disks of a generated layer (deterministic; seeded for random packings).
std::vector<DiskSpec> GenerateLayer(const LayerSpec& l, double width, double base_y);
/// Where the logger writes a run's output while it runs: "dir/stem.partial.h5" for
/// "dir/stem.h5" (".partial" appended without an extension). Renamed to the output file only
/// when the run ends normally, so a failed run never destroys a previous result
/// (docs/hdf5_layout.md, "Partial files").
std::string PartialOutputPath(const std::string& file);
/// `id` if it is a valid run id ([A-Za-z0-9]{1,20}), else throws SceneError naming it.
std::string CheckedRunId(const std::string& id);
/// FNV-1a 64-bit hash, hex.
std::string HashText(const std::string& text);

}  // namespace gleb
