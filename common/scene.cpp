#include "common/scene.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include "common/contact_keywords.hpp"

namespace gleb {

std::string PartialOutputPath(const std::string& file) {
  const std::filesystem::path p(file);
  if (!p.has_extension()) return file + ".partial";
  return (p.parent_path() / (p.stem().string() + ".partial" + p.extension().string())).string();
}

std::string CheckedRunId(const std::string& id) {
  bool ok = !id.empty() && id.size() <= 20;
  for (char c : id) ok = ok && std::isalnum(static_cast<unsigned char>(c));
  if (!ok)
    throw SceneError("run id '" + id + "': allowed are 1 to 20 letters and digits [A-Za-z0-9]");
  return id;
}

std::string HashText(const std::string& text) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

namespace {

std::string Fmt(double v) {
  std::ostringstream o;
  o.precision(10);
  o << v;
  return o.str();
}

/// Reads one TOML table, remembering which keys were used, so that unknown keys are errors.
class Tab {
 public:
  Tab(const toml::table& t, std::string name, const std::string& file)
      : t_(t), name_(std::move(name)), file_(file) {}

  int Line(const toml::node* n) const {
    return n ? static_cast<int>(n->source().begin.line) : static_cast<int>(t_.source().begin.line);
  }
  std::string Where(const std::string& key) const {
    return file_ + ":" + std::to_string(Line(t_.get(key))) + ": key '" + Full(key) + "'";
  }
  std::string Full(const std::string& key) const { return name_.empty() ? key : name_ + "." + key; }
  [[noreturn]] void Fail(const std::string& key, const std::string& what) const {
    throw SceneError(Where(key) + " " + what);
  }

  bool Has(const std::string& key) {
    allowed_.insert(key);
    return t_.contains(key);
  }

  /// A real number in [lo, hi] (open bounds where lo_open/hi_open).
  double Num(const std::string& key, std::optional<double> def, double lo, double hi,
             const char* unit, bool lo_open = false) {
    allowed_.insert(key);
    const toml::node* n = t_.get(key);
    if (!n) {
      if (def) return *def;
      throw SceneError(file_ + ":" + std::to_string(Line(nullptr)) + ": table [" + name_ +
                       "] is missing key '" + key + "' (" + unit + ", " + Range(lo, hi, lo_open) +
                       ")");
    }
    std::optional<double> v = n->value<double>();
    if (!v || !(n->is_floating_point() || n->is_integer()))
      Fail(key, "must be a number (" + std::string(unit) + ")");
    if (!std::isfinite(*v) || *v < lo || *v > hi || (lo_open && *v == lo))
      Fail(key,
           "= " + Fmt(*v) + " is out of range: allowed " + Range(lo, hi, lo_open) + " " + unit);
    return *v;
  }
  int64_t Int(const std::string& key, std::optional<int64_t> def, int64_t lo, int64_t hi) {
    allowed_.insert(key);
    const toml::node* n = t_.get(key);
    if (!n) {
      if (def) return *def;
      throw SceneError(file_ + ":" + std::to_string(Line(nullptr)) + ": table [" + name_ +
                       "] is missing key '" + key + "' (integer)");
    }
    if (!n->is_integer()) Fail(key, "must be an integer");
    int64_t v = *n->value<int64_t>();
    if (v < lo || v > hi)
      Fail(key, "= " + std::to_string(v) + " is out of range: allowed " + std::to_string(lo) +
                    " ... " + std::to_string(hi));
    return v;
  }
  /// A non-empty array of real numbers, each in [lo, hi] (open at lo where lo_open).
  std::vector<double> Nums(const std::string& key, double lo, double hi, const char* unit,
                           bool lo_open = false) {
    allowed_.insert(key);
    const toml::node* n = t_.get(key);
    if (!n)
      throw SceneError(file_ + ":" + std::to_string(Line(nullptr)) + ": table [" + name_ +
                       "] is missing key '" + key + "' (an array of numbers, " + unit + ")");
    const toml::array* a = n->as_array();
    if (!a || a->empty())
      Fail(key, "must be a non-empty array of numbers (" + std::string(unit) + ")");
    std::vector<double> out;
    out.reserve(a->size());
    for (const auto& e : *a) {
      const std::optional<double> v = e.value<double>();
      if (!v || !(e.is_floating_point() || e.is_integer()))
        Fail(key, "[" + std::to_string(out.size()) + "] must be a number (" + unit + ")");
      if (!std::isfinite(*v) || *v < lo || *v > hi || (lo_open && *v == lo))
        Fail(key, "[" + std::to_string(out.size()) + "] = " + Fmt(*v) +
                      " is out of range: allowed " + Range(lo, hi, lo_open) + " " + unit);
      out.push_back(*v);
    }
    return out;
  }
  bool Bool(const std::string& key, bool def) {
    allowed_.insert(key);
    const toml::node* n = t_.get(key);
    if (!n) return def;
    if (!n->is_boolean()) Fail(key, "must be true or false");
    return *n->value<bool>();
  }
  std::string Str(const std::string& key, std::optional<std::string> def,
                  const std::vector<std::string>& allowed) {
    allowed_.insert(key);
    const toml::node* n = t_.get(key);
    std::string v;
    if (!n) {
      if (!def)
        throw SceneError(file_ + ":" + std::to_string(Line(nullptr)) + ": table [" + name_ +
                         "] is missing key '" + key + "'" + Allowed(allowed));
      return *def;
    }
    if (!n->is_string()) Fail(key, "must be a string" + Allowed(allowed));
    v = *n->value<std::string>();
    if (!allowed.empty()) {
      bool ok = false;
      for (const auto& a : allowed) ok = ok || a == v;
      if (!ok) Fail(key, "= \"" + v + "\" is not valid" + Allowed(allowed));
    }
    return v;
  }
  const toml::node* Node(const std::string& key) {
    allowed_.insert(key);
    return t_.get(key);
  }
  /// Unknown keys are errors (they are usually typos).
  void Done() const {
    for (const auto& [k, v] : t_) {
      std::string key(k.str());
      if (!allowed_.count(key)) {
        std::string list;
        for (const auto& a : allowed_) list += (list.empty() ? "" : ", ") + a;
        throw SceneError(file_ + ":" + std::to_string(v.source().begin.line) + ": unknown key '" +
                         Full(key) + "' (allowed here: " + list + ")");
      }
    }
  }
  const toml::table& table() const { return t_; }

 private:
  static std::string Range(double lo, double hi, bool lo_open) {
    std::string s = (lo_open ? "> " : ">= ") + Fmt(lo);
    if (hi < 1e300) s += " and <= " + Fmt(hi);
    return s;
  }
  static std::string Allowed(const std::vector<std::string>& a) {
    if (a.empty()) return "";
    std::string s = " (allowed: ";
    for (size_t i = 0; i < a.size(); ++i) s += (i ? ", \"" : "\"") + a[i] + "\"";
    return s + ")";
  }
  const toml::table& t_;
  std::string name_;
  const std::string& file_;
  std::set<std::string> allowed_;
};

constexpr double kInf = 1e308;
// Stated bounds of physically meaningful input (a value outside is refused at --check):
// moduli from a soft gel to above diamond's, speeds beyond any granular flow, positions
// within kFar domain widths of the walls.
constexpr double kMinModulus = 1e3, kMaxModulus = 1e13;  // Pa
constexpr double kMaxSpeed = 1e3;                        // m/s
constexpr double kFar = 100;

const toml::table& SubTable(Tab& parent, const std::string& key, const std::string& file,
                            bool required) {
  static const toml::table empty;
  const toml::node* n = parent.Node(key);
  if (!n) {
    if (required) throw SceneError(file + ": missing table [" + parent.Full(key) + "]");
    return empty;
  }
  if (!n->is_table()) parent.Fail(key, "must be a table");
  return *n->as_table();
}

/// window, duration > 0: a drive must be resolved by the coupling window (20 windows per
/// period at least) and a sweep must end within the run.
LoadSpec ReadLoad(const toml::table& t, const std::string& name, const std::string& file,
                  double beam_length, double window = 0, double duration = 0) {
  Tab r(t, name, file);
  LoadSpec l;
  // "support": the supports' vertical acceleration (m/s^2, up), felt in their frame by the
  // beam and every disk as a change of gravity (docs/forced.md, "Support motion").
  l.type = r.Str("type", "point", {"point", "uniform", "support"});
  if (l.type == "point") l.x = r.Num("x", std::nullopt, 0.0, beam_length, "m");
  l.offset = r.Num("offset", 0.0, -kInf, kInf,
                   l.type == "support" ? "m/s^2"
                   : l.type == "point" ? "N"
                                       : "N/m");
  l.frequency = r.Num("frequency", 0.0, 0.0, kInf, "Hz");
  l.phase = r.Num("phase", 0.0, -kInf, kInf, "rad");
  if (const toml::node* n = r.Node("sweep_frequencies")) {
    const toml::array* a = n->as_array();
    if (!a || a->empty()) r.Fail("sweep_frequencies", "must be an array of frequencies (Hz)");
    for (const auto& e : *a) {
      const std::optional<double> v = e.value<double>();
      if (!v || !std::isfinite(*v) || *v <= 0)
        r.Fail("sweep_frequencies", "must hold frequencies > 0 (Hz)");
      l.sweep_frequencies.push_back(*v);
    }
    if (l.frequency != 0.0)
      r.Fail("sweep_frequencies", "and frequency exclude each other: a sweep sets the frequency");
    l.sweep_periods = static_cast<int>(r.Int("sweep_periods", std::nullopt, 4, 100000));
    double t = 0;
    for (double f : l.sweep_frequencies) {
      l.sweep_start.push_back(t);
      t += l.sweep_periods / f;
    }
  } else if (r.Node("sweep_periods")) {
    r.Fail("sweep_periods", "needs sweep_frequencies");
  }
  if (window > 0) {
    const bool sweep = !l.sweep_frequencies.empty();
    double fmax = l.frequency;
    for (double f : l.sweep_frequencies) fmax = std::max(fmax, f);
    if (fmax > 0 && 1.0 / (fmax * window) < 20.0)
      r.Fail(
          sweep ? "sweep_frequencies" : "frequency",
          (sweep ? "holds " : "= ") + Fmt(fmax) + " Hz: a period of " + Fmt(1.0 / (fmax * window)) +
              " coupling windows (coupling.window = " + Fmt(window) +
              " s); the drive needs at least 20 windows per period: " + Fmt(1.0 / (20.0 * window)) +
              " Hz at most, or a smaller coupling.window");
    if (sweep && duration > 0 && l.sweep_end() > duration * (1 + 1e-9))
      r.Fail("sweep_frequencies",
             "take " + Fmt(l.sweep_end()) + " s (" + std::to_string(l.sweep_periods) +
                 " periods at each of " + std::to_string(l.sweep_frequencies.size()) +
                 " frequencies), longer than run.duration = " + Fmt(duration) +
                 " s: set run.duration to at least " + Fmt(l.sweep_end()) + " s");
  }
  if (const toml::node* e = r.Node("envelope")) {
    const toml::array* a = e->as_array();
    if (!a) r.Fail("envelope", "must be an array of [time, amplitude] pairs");
    double last_t = -kInf;
    for (const auto& p : *a) {
      const toml::array* pa = p.as_array();
      if (!pa || pa->size() != 2 || !(*pa)[0].value<double>() || !(*pa)[1].value<double>())
        r.Fail("envelope", "must be an array of [time, amplitude] pairs of numbers");
      double tt = *(*pa)[0].value<double>(), aa = *(*pa)[1].value<double>();
      if (!std::isfinite(tt) || !std::isfinite(aa))
        r.Fail("envelope",
               "holds [" + Fmt(tt) + ", " + Fmt(aa) + "]: times and amplitudes must be finite");
      if (tt <= last_t) r.Fail("envelope", "times must increase strictly (at t = " + Fmt(tt) + ")");
      last_t = tt;
      l.envelope.emplace_back(tt, aa);
    }
  }
  r.Done();
  return l;
}

/// window > 0: the applied loads (a support drive allowed, once); else the initial loads.
std::vector<LoadSpec> ReadLoads(Tab& parent, const std::string& key, const std::string& file,
                                double beam_length, double window = 0, double duration = 0) {
  std::vector<LoadSpec> out;
  const toml::node* n = parent.Node(key);
  if (!n) return out;
  const toml::array* a = n->as_array();
  if (!a || !a->is_array_of_tables()) parent.Fail(key, "must be an array of tables [[...]]");
  int i = 0, supports = 0;
  for (const auto& e : *a) {
    const std::string name = parent.Full(key) + "[" + std::to_string(i++) + "]";
    out.push_back(ReadLoad(*e.as_table(), name, file, beam_length, window, duration));
    if (out.back().type != "support") continue;
    const std::string at = file + ":" + std::to_string(e.source().begin.line) + ": " + name;
    if (window <= 0)
      throw SceneError(at +
                       ": type = \"support\" is a drive, not an initial load (use offset "
                       "of a uniform load, or the support drive in beam.loads)");
    if (++supports > 1)
      throw SceneError(at +
                       ": a second type = \"support\" load: the supports move one way; "
                       "give one support drive");
  }
  return out;
}

/// The disks' default thickness: the beam's depth; none without a beam (the key is required).
std::optional<double> DefaultThickness(const Scene& s) {
  return s.has_beam ? std::optional<double>(s.beam.depth) : std::nullopt;
}

}  // namespace

namespace {

/// Validates a parsed scene (the body of ParseScene).
Scene SceneFromTable(const toml::table& root, const std::string& text, const std::string& path) {
  Scene s;
  s.path = path;
  s.text = text;
  s.hash = HashText(text);
  Tab top(root, "", path);

  {  // [run]
    Tab r(SubTable(top, "run", path, true), "run", path);
    s.name = r.Str("name", std::nullopt, {});
    s.duration = r.Num("duration", std::nullopt, 0.0, 1e6, "s", true);
    s.run_id = r.Str("run_id", s.name, {});
    r.Done();
    std::string id;
    for (char c : s.run_id)
      if (std::isalnum(static_cast<unsigned char>(c))) id += c;
    if (id.empty() || id.size() > 20) id = s.hash.substr(0, 12);
    s.run_id = id;
  }
  {  // [world]
    Tab r(SubTable(top, "world", path, false), "world", path);
    s.gravity = r.Num("gravity", 9.81, 0.0, 1e3, "m/s^2");
    r.Done();
  }
  {  // [coupling]
    Tab r(SubTable(top, "coupling", path, true), "coupling", path);
    s.scheme = *FindCouplingScheme(r.Str("scheme", "serial", CouplingSchemeNames()));
    s.window = r.Num("window", std::nullopt, 0.0, 1.0, "s", true);
    s.timeout_ms = static_cast<int>(r.Int("timeout_ms", 500, 1, 600000));
    s.max_tries = static_cast<int>(r.Int("max_tries", 8, 1, 1000));
    s.horizon = r.Int("horizon", 8, 1, 1024);  // measured: docs/protocol.md
    s.energy_guard = r.Bool("energy_guard", true);
    if (s.scheme.implicit_window) {
      Scene::Implicit& im = s.implicit;
      im.acceleration = r.Str("acceleration", "iqn-ils", {"iqn-ils", "aitken", "constant"});
      im.tolerance = r.Num("tolerance", 1e-6, 1e-14, 0.1, "", true);
      im.max_iterations = static_cast<int>(r.Int("max_iterations", 100, 1, 10000));
      im.relaxation = r.Num("relaxation", 0.5, 0.0, 1.0, "", true);
      im.reuse = static_cast<int>(r.Int("reuse", 8, 0, 100));
    } else {
      for (const char* k : {"acceleration", "tolerance", "max_iterations", "relaxation", "reuse"})
        if (r.Has(k))
          r.Fail(k, "applies only to coupling.scheme = \"implicit\" (this scene's is \"" +
                        std::string(s.scheme.name) + "\")");
    }
    r.Done();
    double n = s.duration / s.window;
    // An absurd step count is refused with what it would cost: at 30 us per window (the
    // fastest coupling measured here, docs/tradeoff.md) 2^31 windows are 18 hours.
    if (n > 2147483648.0)
      r.Fail("window", "= " + Fmt(s.window) + " s cuts run.duration = " + Fmt(s.duration) +
                           " s into " + Fmt(n) + " coupling windows: at least " +
                           std::to_string(static_cast<long long>(n * 30e-6 / 3600)) +
                           " hours of wall time at 30 us per window; allowed at most 2^31 "
                           "windows "
                           "(lengthen the window or shorten the run)");
    s.num_steps = static_cast<int64_t>(std::llround(n));
    if (std::fabs(n - static_cast<double>(s.num_steps)) > 1e-6 * n || s.num_steps < 1)
      r.Fail("window", "= " + Fmt(s.window) + " s: run.duration = " + Fmt(s.duration) +
                           " s is not a whole number of coupling windows");
  }
  s.has_beam = top.Has("beam");  // none: a DEM-only scene (disks on a rigid floor)
  if (!s.has_beam && !top.Has("dem"))
    throw SceneError(path + ":" + std::to_string(top.Line(nullptr)) +
                     ": the scene has neither [beam] nor [dem]: nothing to simulate (allowed: "
                     "[beam] alone, [dem] alone on a rigid floor, or both)");
  if (s.has_beam) {  // [beam]
    Tab r(SubTable(top, "beam", path, true), "beam", path);
    BeamSpec& b = s.beam;
    b.implementation = r.Str("implementation", "galerkin-newmark",
                             {"galerkin-newmark", "newmark-average", "generalized-alpha",
                              "central-difference", "modal"});
    b.rho_infinity = r.Num("rho_infinity", 0.8, 0.0, 1.0, "");
    b.modes = static_cast<int>(r.Int("modes", 10, 1, 1000000));
    b.length = r.Num("length", std::nullopt, 0.0, 1e3, "m", true);
    b.thickness = r.Num("thickness", std::nullopt, 0.0, b.length, "m", true);
    b.depth = r.Num("depth", std::nullopt, 0.0, 1e3, "m", true);
    // 2 at least (clamped-clamped); at most 2000: the beam's step compliance is a dense
    // (2 (n + 1))^2 matrix of doubles sent to the DEM (128 MB at 2000 elements).
    b.elements = static_cast<int>(r.Int("elements", 50, 2, 2000));
    b.density = r.Num("density", std::nullopt, 0.0, 1e6, "kg/m^3", true);
    b.youngs_modulus = r.Num("youngs_modulus", std::nullopt, kMinModulus, kMaxModulus, "Pa");
    b.poisson_ratio = r.Num("poisson_ratio", std::nullopt, -1.0, 0.5, "", true);
    b.boundary = r.Str("boundary", "clamped-clamped",
                       {"clamped-clamped", "pinned-pinned", "cantilever", "springs"});
    if (b.boundary == "springs") {
      b.k_trans_left = r.Num("k_trans_left", std::nullopt, 0.0, kInf, "N/m");
      b.k_rot_left = r.Num("k_rot_left", std::nullopt, 0.0, kInf, "N m/rad");
      b.k_trans_right = r.Num("k_trans_right", std::nullopt, 0.0, kInf, "N/m");
      b.k_rot_right = r.Num("k_rot_right", std::nullopt, 0.0, kInf, "N m/rad");
    }
    b.theory = r.Str("theory", "euler-bernoulli", {"euler-bernoulli", "timoshenko"});
    b.shear_coefficient = r.Num("shear_coefficient", 5.0 / 6.0, 0.0, 10.0, "", true);
    b.rayleigh_alpha = r.Num("rayleigh_alpha", 0.0, 0.0, kInf, "1/s");
    b.rayleigh_beta = r.Num("rayleigh_beta", 0.0, 0.0, kInf, "s");
    b.gravity = r.Bool("gravity", true);
    b.initial_state = r.Str("initial_state", "straight", {"straight", "static"});
    b.initial_loads = ReadLoads(r, "initial_loads", path, b.length);
    b.loads = ReadLoads(r, "loads", path, b.length, s.window, s.duration);
    r.Done();
    for (const auto& l : b.initial_loads)
      if (!l.envelope.empty() || l.frequency != 0.0 || !l.sweep_frequencies.empty())
        throw SceneError(path + ": beam.initial_loads are constant: give only 'offset'");
  }
  if (top.Has("dem")) {  // [dem]
    s.has_dem = true;
    Tab r(SubTable(top, "dem", path, true), "dem", path);
    DemSpec& d = s.dem;
    d.integrator = r.Str("integrator", "gear5", {"gear5", "velocity-verlet"});
    d.dt = r.Num("dt", std::nullopt, 0.0, 1.0, "s", true);
    d.max_overlap_fraction = r.Num("max_overlap_fraction", 0.1, 0.0, 1.0, "", true);
    d.skin = r.Num("skin", 0.0, 0.0, 1e3, "m");
    d.threads = static_cast<int>(r.Int("threads", 1, 1, 256));
    d.allow_unstable_dt = r.Bool("allow_unstable_dt", false);
    {
      Tab c(SubTable(r, "contact", path, false), "dem.contact", path);
      // The laws by keyword (common/contact_keywords.hpp); the first of each list is the default.
      d.normal_law =
          c.Str("normal", std::string(kNormalKeywords[0].name), KeywordNames(kNormalKeywords));
      d.tangential = c.Str("tangential", std::string(kTangentialKeywords[0].name),
                           KeywordNames(kTangentialKeywords));
      d.rolling =
          c.Str("rolling", std::string(kRollingKeywords[0].name), KeywordNames(kRollingKeywords));
      d.restitution = c.Num("restitution", 0.6, 0.0, 1.0, "", true);
      d.friction = c.Num("friction", 0.3, 0.0, 1e3, "");
      d.rolling_friction = c.Num("rolling_friction", 0.03, 0.0, 1e3, "");
      d.allow_attraction = c.Bool("allow_attraction", false);
      d.contact_time =
          c.Num("contact_time",
                d.normal_law == "linear" ? std::optional<double>() : std::optional<double>(0.0),
                0.0, 1.0, "s");
      d.kt_ratio = c.Num("kt_ratio", 2.0 / 7.0, 0.0, 1e3, "");
      c.Done();
      if (d.normal_law == "linear" && !(d.contact_time > 0))
        c.Fail("contact_time", "must be > 0 s for the linear law");
    }
    {
      Tab w(SubTable(r, "walls", path, false), "dem.walls", path);
      d.wall_left = w.Bool("left", false);
      d.wall_right = w.Bool("right", false);
      d.has_floor = w.Has("floor");
      d.floor_y = w.Num("floor", 0.0, -kInf, kInf, "m");
      if (s.has_beam) {
        for (const char* k : {"width", "youngs_modulus", "poisson_ratio"})
          if (w.Has(k))
            w.Fail(k,
                   "is only for a scene without [beam]: with a beam the side walls stand at "
                   "x = 0 and x = beam.length and are of the beam's material");
      } else {  // DEM-only: nothing but the floor holds the disks up
        if (!d.has_floor)
          throw SceneError(path + ":" + std::to_string(r.Line(r.Node("walls"))) +
                           ": [dem] without [beam] needs a rigid floor: give dem.walls.floor = "
                           "y (m), e.g. [dem.walls] floor = 1.25e-4 (the top of layer_159's "
                           "beam), with width, youngs_modulus and poisson_ratio");
        d.width = w.Num("width", std::nullopt, 0.0, 1e3, "m", true);
        d.wall_youngs_modulus =
            w.Num("youngs_modulus", std::nullopt, kMinModulus, kMaxModulus, "Pa");
        d.wall_poisson_ratio = w.Num("poisson_ratio", std::nullopt, -1.0, 0.5, "", true);
      }
      w.Done();
    }
    if (r.Has("layer")) {
      Tab l(SubTable(r, "layer", path, true), "dem.layer", path);
      LayerSpec& ly = d.layer;
      ly.packing = l.Str("packing", std::nullopt, {"hexagonal", "random", "list"});
      if (ly.packing == "list") {  // given disks of one material: x, y, radius per disk
        ly.xs = l.Nums("x", 0.0, 1e3, "m");
        ly.ys = l.Nums("y", -1e3, 1e3, "m");
        ly.radii = l.Nums("radius", 0.0, 1e3, "m", true);
        for (const char* k : {"y", "radius"}) {
          const size_t n = std::string(k) == "y" ? ly.ys.size() : ly.radii.size();
          if (n != ly.xs.size())
            l.Fail(k, "has " + std::to_string(n) + " values and x has " +
                          std::to_string(ly.xs.size()) + ": one of each per disk");
        }
        ly.count = static_cast<int>(ly.xs.size());
      } else {
        // At most 5e6 disks: their state goes out as one DEM_STATE message of 48 B per
        // disk, and LCM carries at most 2^28 B (256 MiB) per message (240 MB at 5e6 disks).
        ly.count = static_cast<int>(l.Int("count", std::nullopt, 1, 5000000));
      }
      if (ly.packing == "hexagonal") {
        ly.radius = l.Num("radius", std::nullopt, 0.0, 1e3, "m", true);
      } else if (ly.packing == "random") {
        ly.radius_min = l.Num("radius_min", std::nullopt, 0.0, 1e3, "m", true);
        ly.radius_max = l.Num("radius_max", std::nullopt, ly.radius_min, 1e3, "m");
        ly.seed = static_cast<uint64_t>(l.Int("seed", 1, 0, INT64_MAX));
        ly.gap = l.Num("gap", 0.0, 0.0, 1e3, "m");
      }
      ly.density = l.Num("density", std::nullopt, 0.0, 1e6, "kg/m^3", true);
      ly.youngs_modulus = l.Num("youngs_modulus", std::nullopt, kMinModulus, kMaxModulus, "Pa");
      ly.poisson_ratio = l.Num("poisson_ratio", std::nullopt, -1.0, 0.5, "", true);
      ly.thickness = l.Num("thickness", DefaultThickness(s), 0.0, 1e3, "m", true);
      l.Done();
      const double base_y = s.has_beam ? s.beam.thickness / 2 : d.floor_y;
      for (size_t i = 0; i < ly.xs.size(); ++i) {  // a list: every disk inside, on or above
        const double x = ly.xs[i], y = ly.ys[i], rr = ly.radii[i];
        if (x - rr < -0.01 * rr || x + rr > s.domain_width() + 0.01 * rr)
          l.Fail("x", "[" + std::to_string(i) + "] = " + Fmt(x) + " m with radius " + Fmt(rr) +
                          " m: disk " + std::to_string(i) +
                          " crosses a side wall by more than 1 % of its radius (x = 0 or " +
                          Fmt(s.domain_width()) + " m)");
        if (y - rr < base_y - 0.05 * rr)
          l.Fail("y", "[" + std::to_string(i) + "] = " + Fmt(y) + " m with radius " + Fmt(rr) +
                          " m: disk " + std::to_string(i) + " reaches below the support at y = " +
                          Fmt(base_y) + " m by more than 5 % of its radius");
      }
      try {  // on the beam's top fibre, or on the floor without a beam
        d.disks = GenerateLayer(ly, s.domain_width(), base_y);
      } catch (const std::exception& e) {
        l.Fail("radius", std::string("(") + e.what() + ")");
      }
    }
    const toml::node* dn = r.Node("disks");
    if (d.disks.empty() && (!dn || !dn->as_array() || !dn->as_array()->is_array_of_tables() ||
                            dn->as_array()->empty()))
      throw SceneError(path + ":" + std::to_string(r.Line(dn)) +
                       ": [dem] needs [dem.layer] or at least one [[dem.disks]] entry");
    int i = 0;
    if (dn && dn->as_array())
      for (const auto& e : *dn->as_array()) {
        if (!e.as_table()) throw SceneError(path + ": dem.disks must be an array of tables");
        Tab t(*e.as_table(), "dem.disks[" + std::to_string(i++) + "]", path);
        DiskSpec k;
        k.line = static_cast<int>(e.source().begin.line);
        k.radius = t.Num("radius", std::nullopt, 0.0, 1e3, "m", true);
        k.thickness = t.Num("thickness", DefaultThickness(s), 0.0, 1e3, "m", true);
        k.density = t.Num("density", std::nullopt, 0.0, 1e6, "kg/m^3", true);
        k.youngs_modulus = t.Num("youngs_modulus", std::nullopt, kMinModulus, kMaxModulus, "Pa");
        k.poisson_ratio = t.Num("poisson_ratio", std::nullopt, -1.0, 0.5, "", true);
        k.x = t.Num("x", std::nullopt, 0.0, s.domain_width(), "m");
        k.rest_on_beam = t.Bool("rest_on_beam", false);
        if (k.rest_on_beam && !s.has_beam) {
          t.Fail("rest_on_beam",
                 "= true needs a beam, and this scene has no [beam] (a DEM-only "
                 "scene): give y instead (the floor is at y = " +
                     Fmt(d.floor_y) + " m)");
        } else if (!s.has_beam) {
          k.y = t.Num("y", std::nullopt, -kFar * s.domain_width(), kFar * s.domain_width(), "m");
          const double overlap = d.floor_y - (k.y - k.radius);
          if (overlap > k.radius)
            t.Fail("y", "= " + Fmt(k.y) + " puts the disk " + Fmt(overlap) +
                            " m into the floor, more than its radius " + Fmt(k.radius) +
                            " m (allowed: y > " + Fmt(d.floor_y) + ")");
        } else if (k.rest_on_beam) {
          if (t.Has("y")) t.Fail("y", "must not be given with rest_on_beam = true");
        } else {
          k.y = t.Num("y", std::nullopt, -kFar * s.domain_width(), kFar * s.domain_width(), "m");
          const double bottom = s.beam.thickness / 2;  // straight beam's top fibre
          const double overlap = bottom - (k.y - k.radius);
          if (overlap > k.radius)
            t.Fail("y", "= " + Fmt(k.y) + " puts the disk " + Fmt(overlap) +
                            " m into the beam, more than its radius " + Fmt(k.radius) +
                            " m (allowed: y > " + Fmt(bottom) + ")");
        }
        // Speeds above kMaxSpeed (beyond any granular flow; the DEM's step is chosen for
        // contact times, not for such impacts) are refused, the spin by its rim speed.
        k.vx = t.Num("vx", 0.0, -kMaxSpeed, kMaxSpeed, "m/s");
        k.vy = t.Num("vy", 0.0, -kMaxSpeed, kMaxSpeed, "m/s");
        k.omega = t.Num("omega", 0.0, -kMaxSpeed / k.radius, kMaxSpeed / k.radius, "rad/s");
        t.Done();
        d.disks.push_back(k);
      }
    r.Done();
    double n = s.window / d.dt;
    s.substeps = static_cast<int>(std::llround(n));
    if (std::fabs(n - s.substeps) > 1e-9 * n || s.substeps < 1)
      r.Fail("dt", "= " + Fmt(d.dt) + " s: coupling.window = " + Fmt(s.window) +
                       " s is not a whole number of DEM steps: make window = n * dt");
    if (s.beam.theory != "euler-bernoulli")
      throw SceneError(path + ": beam.theory = \"" + s.beam.theory +
                       "\" cannot carry disks ([dem]): dem_node interpolates the beam surface "
                       "with the Hermite cubics of (w, dw/dx) and a Timoshenko beam publishes the "
                       "section rotation psi (beam_model_t.interpolation); allowed with [dem]: "
                       "\"euler-bernoulli\"");
  }
  {  // [output]
    Tab r(SubTable(top, "output", path, false), "output", path);
    s.output = r.Bool("enabled", true);
    // The logger keeps the scene in the file as an HDF5 attribute (compact, <= 64 KiB).
    if (s.output && s.text.size() > 64000)
      throw SceneError(path + ": the scene text is " + std::to_string(s.text.size()) +
                       " bytes; the logger stores it in the HDF5 file as an attribute, at most "
                       "64000 bytes: generate the disks with [dem.layer] instead of listing "
                       "them, or set output.enabled = false");
    s.output_file = r.Str("file", "out/" + s.name + ".h5", {});
    if (s.output_file.empty() || s.output_file.back() == '/')
      r.Fail("file",
             "= \"" + s.output_file + "\" must name a file (e.g. \"out/" + s.name + ".h5\")");
    s.output_interval = r.Num("interval", s.window, 0.0, kInf, "s", true);
    s.disk_interval = r.Num("disk_interval", s.output_interval, 0.0, kInf, "s", true);
    s.deflate = static_cast<int>(r.Int("deflate", s.deflate, 0, 9));
    s.confirm = r.Bool("confirm", true);
    s.lcm_log = r.Str("lcm_log", "", {});
    s.spectrum = r.Bool("spectrum", false);
    if (s.spectrum && !s.has_beam)
      r.Fail("spectrum",
             "= true needs a beam (the spectrum is of the mean beam displacement); "
             "this scene has no [beam]");
    s.spectrum_from = r.Num("spectrum_from", 0.0, 0.0, kInf, "s");
    std::vector<double> snap_t;
    if (const toml::node* n = r.Node("snapshot_times")) {
      const toml::array* a = n->as_array();
      if (!a) r.Fail("snapshot_times", "must be an array of times (s)");
      for (const auto& e : *a) {
        if (!e.value<double>()) r.Fail("snapshot_times", "must be an array of numbers (s)");
        snap_t.push_back(*e.value<double>());
      }
    }
    for (double t : snap_t) {
      const double k = t / s.window;
      if (!std::isfinite(t) || t < 0 || k > static_cast<double>(s.num_steps) + 0.5)
        r.Fail("snapshot_times", "holds " + Fmt(t) +
                                     " s: not a coupling-window time within the run (window " +
                                     Fmt(s.window) + " s, duration " + Fmt(s.duration) + " s)");
      const int64_t kk = std::llround(k);
      if (std::fabs(k - kk) > 1e-6 * std::max(1.0, k))
        r.Fail("snapshot_times", "holds " + Fmt(t) +
                                     " s: not a coupling-window time within the run (window " +
                                     Fmt(s.window) + " s, duration " + Fmt(s.duration) + " s)");
      s.snapshot_steps.push_back(kk);
    }
    const double snap_dt = r.Num("snapshot_interval", 0.0, 0.0, kInf, "s");
    s.checkpoint_interval = r.Num("checkpoint_interval", 0.0, 0.0, kInf, "s");
    r.Done();
    if (snap_dt > 0) {
      const double k = snap_dt / s.window;
      s.snapshot_every = std::llround(k);
      if (s.snapshot_every < 1 || std::fabs(k - s.snapshot_every) > 1e-6 * k)
        r.Fail("snapshot_interval",
               "= " + Fmt(snap_dt) + " s is not a whole number of coupling windows");
    }
    if ((!s.snapshot_steps.empty() || s.snapshot_every) && !s.has_dem)
      r.Fail(s.snapshot_every ? "snapshot_interval" : "snapshot_times",
             "needs disks ([dem]): force-chain snapshots are of the disks' contacts");
    double n = s.output_interval / s.window;
    s.record_every = std::llround(n);
    if (std::fabs(n - static_cast<double>(s.record_every)) > 1e-6 * n || s.record_every < 1)
      r.Fail("interval", "= " + Fmt(s.output_interval) +
                             " s is not a whole number of coupling windows (" + Fmt(s.window) +
                             " s): allowed n * " + Fmt(s.window) + " s, n = 1, 2, ...");
    const double nd = s.disk_interval / s.output_interval;
    const int64_t per_row = std::llround(nd);
    if (std::fabs(nd - static_cast<double>(per_row)) > 1e-6 * nd || per_row < 1)
      r.Fail("disk_interval",
             "= " + Fmt(s.disk_interval) + " s is not a whole multiple of output.interval (" +
                 Fmt(s.output_interval) + " s, itself a whole number of coupling windows of " +
                 Fmt(s.window) + " s): allowed m * " + Fmt(s.output_interval) +
                 " s, m = 1, 2, ... (every disk row has its beam row)");
    s.disk_record_every = per_row * s.record_every;
    if (s.checkpoint_interval > 0) {
      const double nc = s.checkpoint_interval / s.output_interval;
      const int64_t per = std::llround(nc);
      if (std::fabs(nc - static_cast<double>(per)) > 1e-6 * nc || per < 1)
        r.Fail("checkpoint_interval",
               "= " + Fmt(s.checkpoint_interval) +
                   " s is not a whole multiple of output.interval (" + Fmt(s.output_interval) +
                   " s): the logger's checkpoint is at a recorded state; " + "allowed m * " +
                   Fmt(s.output_interval) + " s, m = 1, 2, ...");
      s.checkpoint_every = per * s.record_every;
      if (s.checkpoint_every < s.horizon)
        r.Fail("checkpoint_interval",
               "= " + Fmt(s.checkpoint_interval) + " s is " + std::to_string(s.checkpoint_every) +
                   " windows, fewer than coupling.horizon = " + std::to_string(s.horizon) +
                   " (the nodes may be that many windows apart; two checkpoints are kept)");
      if (!s.output)
        r.Fail("checkpoint_interval",
               "needs output.enabled = true (the checkpoints live beside "
               "the output file, and the logger's position is part of them)");
      if (!s.confirm)
        r.Fail("checkpoint_interval",
               "needs output.confirm = true (the logger's rows must be whole at each boundary)");
    }
  }
  top.Done();
  return s;
}

/// Sets one `key=value` override (see ParseScene) in the parsed table.
void ApplyOverride(toml::table* root, const std::string& ov, const std::string& path) {
  const auto bad = [&](const std::string& why) {
    return SceneError(path + ": override '" + ov + "': " + why);
  };
  const size_t eq = ov.find('=');
  if (eq == std::string::npos || eq == 0)
    throw bad("expected key=value, e.g. coupling.window=1e-5");
  std::string key = ov.substr(0, eq), value = ov.substr(eq + 1);
  while (!key.empty() && key.back() == ' ') key.pop_back();
  toml::table parsed;
  try {
    parsed = toml::parse("v = " + value, "override '" + ov + "'");
  } catch (const toml::parse_error&) {  // a bare word is a string: coupling.scheme=serial
    parsed = toml::table{};
    parsed.insert("v", value);
  }
  std::vector<std::string> parts;
  for (size_t a = 0, b; a <= key.size(); a = b + 1) {
    b = std::min(key.find('.', a), key.size());
    parts.push_back(key.substr(a, b - a));
    if (parts.back().empty()) throw bad("empty part in key '" + key + "'");
  }
  toml::node* at = root;
  for (size_t i = 0; i + 1 < parts.size(); ++i) {
    const std::string& p = parts[i];
    if (toml::array* arr = at->as_array()) {  // dem.disks.0.radius
      char* end = nullptr;
      const long k = std::strtol(p.c_str(), &end, 10);
      if (*end || k < 0 || static_cast<size_t>(k) >= arr->size())
        throw bad("'" + p + "' is not an index of the array (" + std::to_string(arr->size()) +
                  " entries)");
      at = arr->get(static_cast<size_t>(k));
    } else if (toml::table* t = at->as_table()) {
      if (!t->contains(p)) t->insert(p, toml::table{});
      at = t->get(p);
    } else {
      throw bad("'" + p + "' is not a table");
    }
  }
  toml::table* t = at->as_table();
  if (!t) throw bad("'" + parts[parts.size() - 2] + "' is not a table");
  t->insert_or_assign(parts.back(), *parsed.get("v"));
}

}  // namespace

Scene ParseScene(const std::string& text, const std::string& path) {
  return ParseScene(text, path, {});
}

Scene ParseScene(const std::string& text, const std::string& path,
                 const std::vector<std::string>& overrides) {
  toml::table root;
  try {
    root = toml::parse(text, path);
  } catch (const toml::parse_error& e) {
    throw SceneError(path + ":" + std::to_string(e.source().begin.line) +
                     ": TOML syntax: " + std::string(e.description()));
  }
  if (overrides.empty()) return SceneFromTable(root, text, path);
  std::string list;
  for (const auto& ov : overrides) {
    ApplyOverride(&root, ov, path);
    list += (list.empty() ? "" : ", ") + ov;
  }
  // The scene's text (logged, hashed, re-read by the analysis tools) is the overridden table.
  std::ostringstream o;
  o << "# " << path << " with overrides: " << list << "\n" << toml::toml_formatter{root} << "\n";
  try {
    Scene s = SceneFromTable(root, o.str(), path);
    return s;
  } catch (const SceneError& e) {
    std::string m = e.what();  // a key an override inserted has no line in the file
    if (m.rfind(path + ":0:", 0) == 0) m = path + " (override):" + m.substr(path.size() + 3);
    throw SceneError(m + " (scene overrides: " + list + ")");
  }
}

bool Scene::IsSnapshotStep(int64_t k) const {
  if (snapshot_every > 0 && k % snapshot_every == 0) return true;
  for (int64_t s : snapshot_steps)
    if (s == k) return true;
  return false;
}

bool Scene::IsDiskRecordStep(int64_t k) const {
  return k == 0 || k == num_steps || k % disk_record_every == 0 || IsSnapshotStep(k);
}

std::string ReadTextFile(const std::string& path, const std::string& what) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw SceneError(path + ": cannot open " + what);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

std::string ReplaceLine(std::string text, const std::string& key, const std::string& repl) {
  const size_t p = text.find(key);
  if (p == std::string::npos) throw SceneError("scene text has no '" + key + "' to replace");
  return text.replace(p, text.find('\n', p) - p, repl);
}

Scene LoadScene(const std::string& path) {
  return ParseScene(ReadTextFile(path, "scene file"), path);
}

Scene LoadScene(const std::string& path, const std::vector<std::string>& overrides) {
  return ParseScene(ReadTextFile(path, "scene file"), path, overrides);
}

}  // namespace gleb
