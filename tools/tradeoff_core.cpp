#include "tools/tradeoff_core.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "common/coupling_scheme.hpp"
#include "common/json_text.hpp"

namespace gleb::tradeoff {

const std::vector<std::string> kAxisNames = {"window",     "scheme", "dt",
                                             "integrator", "beam",   "elements"};

namespace {

std::string G(double v, int prec = 12) {
  char b[40];
  std::snprintf(b, sizeof b, "%.*g", prec, v);
  return b;
}

bool SameDouble(double a, double b) { return std::fabs(a - b) <= 1e-12 * std::max(a, b); }

std::string Csv(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string o = "\"";
  for (char c : s) o += c == '"' ? std::string("\"\"") : std::string(1, c == '\n' ? ' ' : c);
  return o + "\"";
}

std::string JsonNum(double v) { return std::isfinite(v) ? G(v, 10) : "null"; }

}  // namespace

bool Settings::operator==(const Settings& o) const {
  return n == o.n && SameDouble(dt, o.dt) && scheme == o.scheme && integrator == o.integrator &&
         implementation == o.implementation && elements == o.elements;
}

Settings BaseSettings(const Scene& scene) {
  Settings s;
  if (scene.has_dem) {
    s.dt = scene.dem.dt;
    s.n = static_cast<int>(std::llround(scene.window / scene.dem.dt));
    s.integrator = scene.dem.integrator;
  } else {
    s.dt = scene.window;
    s.n = 1;
  }
  s.scheme = scene.scheme.name;
  s.implementation = scene.beam.implementation;
  s.elements = scene.beam.elements;
  return s;
}

void CompleteAxes(const Settings& base, bool has_dem, Axes* a) {
  if (a->scheme.empty()) a->scheme = CouplingSchemeNames();
  if (a->dt.empty())
    for (double f : {0.25, 0.5, 1.0, 2.0}) a->dt.push_back(base.dt * f);
  if (a->elements.empty()) {
    a->elements = {10, 20, 50, 100};
    if (std::find(a->elements.begin(), a->elements.end(), base.elements) == a->elements.end())
      a->elements.push_back(base.elements);
    std::sort(a->elements.begin(), a->elements.end());
  }
  if (!has_dem) {
    a->chosen.erase("dt");
    a->chosen.erase("integrator");
  }
}

namespace {

// Every value of one axis applied to `s`.
std::vector<Settings> Along(const Settings& s, const std::string& axis, const Axes& a) {
  std::vector<Settings> out;
  auto with = [&](auto f) {
    Settings t = s;
    f(t);
    out.push_back(t);
  };
  if (axis == "window")
    for (int n : a.window) with([&](Settings& t) { t.n = n; });
  if (axis == "scheme")
    for (const auto& v : a.scheme) with([&](Settings& t) { t.scheme = v; });
  if (axis == "dt")
    for (double v : a.dt) with([&](Settings& t) { t.dt = v; });
  if (axis == "integrator")
    for (const auto& v : a.integrator) with([&](Settings& t) { t.integrator = v; });
  if (axis == "beam")
    for (const auto& v : a.implementation) with([&](Settings& t) { t.implementation = v; });
  if (axis == "elements")
    for (int v : a.elements) with([&](Settings& t) { t.elements = v; });
  return out;
}

}  // namespace

std::vector<Variant> Plan(const Settings& base, const Axes& a) {
  Settings ref = base;  // the finest of the base and the chosen axes' values
  if (a.chosen.count("window"))
    for (int n : a.window) ref.n = std::min(ref.n, n);
  if (a.chosen.count("dt"))
    for (double dt : a.dt) ref.dt = std::min(ref.dt, dt);
  if (a.chosen.count("elements"))
    for (int e : a.elements) ref.elements = std::max(ref.elements, e);
  std::vector<Variant> out;
  auto add = [&](const Settings& s, const std::string& axis) {
    for (const auto& v : out)
      if (v.s == s) return;
    Variant v;
    v.s = s;
    v.axis = axis;
    v.reference = out.empty();
    v.base = s == base;
    out.push_back(v);
  };
  add(ref, "reference");
  add(base, "base");
  if (a.grid) {
    std::vector<Settings> all = {base};
    for (const auto& axis : kAxisNames) {
      if (!a.chosen.count(axis)) continue;
      std::vector<Settings> next;
      for (const auto& s : all)
        for (const auto& t : Along(s, axis, a)) next.push_back(t);
      all = next;
    }
    for (const auto& s : all) add(s, "grid");
  } else {
    for (const auto& axis : kAxisNames)
      if (a.chosen.count(axis))
        for (const auto& s : Along(base, axis, a)) add(s, axis);
  }
  return out;
}

std::vector<std::string> Overrides(const Settings& base, const Settings& v) {
  std::vector<std::string> o;
  o.push_back("coupling.window=" + G(v.window()));
  if (!SameDouble(v.dt, base.dt)) o.push_back("dem.dt=" + G(v.dt));
  if (v.scheme != base.scheme) o.push_back("coupling.scheme=\"" + v.scheme + "\"");
  if (v.integrator != base.integrator) o.push_back("dem.integrator=\"" + v.integrator + "\"");
  if (v.implementation != base.implementation)
    o.push_back("beam.implementation=\"" + v.implementation + "\"");
  if (v.elements != base.elements) o.push_back("beam.elements=" + std::to_string(v.elements));
  return o;
}

double LinearAt(const std::vector<double>& t, const std::vector<double>& y, double x) {
  if (t.empty()) return NAN;
  if (x <= t.front()) return y.front();
  if (x >= t.back()) return y.back();
  const size_t j = static_cast<size_t>(std::upper_bound(t.begin(), t.end(), x) - t.begin());
  const size_t i = j - 1;
  const double h = t[j] - t[i];
  // A sample time equal to t[i] up to round-off takes y[i] exactly.
  if (std::fabs(x - t[i]) <= 1e-9 * h) return y[i];
  if (std::fabs(t[j] - x) <= 1e-9 * h) return y[j];
  return y[i] + (y[j] - y[i]) * (x - t[i]) / h;
}

double TrajectoryErrorPercent(const std::vector<double>& t_ref, const std::vector<double>& y_ref,
                              const std::vector<double>& t, const std::vector<double>& y) {
  if (t_ref.empty() || y_ref.size() != t_ref.size() || y.size() != t.size()) return NAN;
  const auto [lo, hi] = std::minmax_element(y_ref.begin(), y_ref.end());
  const double ptp = *hi - *lo;
  if (!(ptp > 0)) return NAN;
  const double tol = 1e-9 * std::max(std::fabs(t_ref.back()), 1e-300);
  double err = -1;
  for (size_t i = 0; i < t.size(); ++i) {
    if (t[i] < t_ref.front() - tol || t[i] > t_ref.back() + tol) continue;
    const double d = std::fabs(y[i] - LinearAt(t_ref, y_ref, t[i]));
    if (!std::isfinite(d)) return NAN;
    err = std::max(err, d);
  }
  return err < 0 ? NAN : 100.0 * err / ptp;
}

std::vector<bool> ParetoFront(const std::vector<double>& cost, const std::vector<double>& error,
                              const std::vector<bool>& ok) {
  const size_t n = cost.size();
  std::vector<bool> front(n, false);
  auto usable = [&](size_t i) {
    return ok[i] && std::isfinite(cost[i]) && std::isfinite(error[i]);
  };
  for (size_t i = 0; i < n; ++i) {
    if (!usable(i)) continue;
    bool dominated = false;
    for (size_t j = 0; j < n && !dominated; ++j)
      dominated = j != i && usable(j) && cost[j] <= cost[i] && error[j] <= error[i] &&
                  (cost[j] < cost[i] || error[j] < error[i]);
    front[i] = !dominated;
  }
  return front;
}

std::string StopReason(const std::string& err, std::string* message) {
  std::istringstream in(err);
  std::string line, first_error, coord;
  while (std::getline(in, line)) {
    if (coord.empty() && line.find("[coordinator] error") != std::string::npos) coord = line;
    if (first_error.empty() &&
        (line.find("error") != std::string::npos || line.find("failed") != std::string::npos))
      first_error = line;
  }
  std::string m = !coord.empty() ? coord : first_error;
  if (m.empty()) {  // the last non-empty line
    std::istringstream in2(err);
    while (std::getline(in2, line))
      if (!line.empty()) m = line;
  }
  if (message) *message = m;
  auto guard = [](const std::string& t) -> std::string {
    if (t.find("energy guard") != std::string::npos) return "energy guard";
    if (t.find("exceeds the stable step") != std::string::npos) return "stable-step check";
    if (t.find("exceeds the critical step") != std::string::npos) return "critical-step check";
    if (t.find("overlap") != std::string::npos) return "overlap check";
    if (t.find("non-finite") != std::string::npos) return "non-finite state";
    if (t.find("implicit coupling did not converge") != std::string::npos)
      return "implicit iterations";
    if (t.find("did not converge") != std::string::npos) return "contact solve";
    if (t.find("timed out") != std::string::npos || t.find("did not report") != std::string::npos)
      return "timeout";
    return "";
  };
  const std::string g = guard(m);
  if (!g.empty()) return g;
  const std::string ga = guard(err);
  return ga.empty() ? "error" : ga;
}

void Compare(std::vector<Row>* rows, bool cpu) {
  if (rows->empty()) return;
  const Row& r0 = rows->front();
  for (auto& r : *rows) {
    if (std::isfinite(r.frequency) && std::isfinite(r0.frequency))
      r.df_pct = 100.0 * (r.frequency - r0.frequency) / r0.frequency;
    if (std::isfinite(r.decay) && std::isfinite(r0.decay)) {
      r.ddecay = r.decay - r0.decay;
      r.ddecay_pct = r0.decay != 0 ? 100.0 * r.ddecay / std::fabs(r0.decay) : NAN;
    }
  }
  std::vector<double> c, e;
  std::vector<bool> ok;
  for (const auto& r : *rows) {
    c.push_back(cpu ? r.cpu_cost() : r.cost());
    e.push_back(r.err_pct);
    ok.push_back(r.usable());
  }
  const auto f = ParetoFront(c, e, ok);
  for (size_t i = 0; i < rows->size(); ++i) (*rows)[i].pareto = f[i];
}

int FastestWithin(const std::vector<Row>& rows, double tol, bool cpu) {
  int best = -1;
  auto cost = [&](const Row& r) { return cpu ? r.cpu_cost() : r.cost(); };
  for (size_t i = 0; i < rows.size(); ++i) {
    const Row& r = rows[i];
    if (!r.usable() || !std::isfinite(cost(r)) || !(r.err_pct <= tol)) continue;
    if (std::isfinite(r.df_pct) && std::fabs(r.df_pct) > tol) continue;
    if (best < 0 || cost(r) < cost(rows[best])) best = static_cast<int>(i);
  }
  return best;
}

std::string Describe(const Settings& s) {
  return "n=" + std::to_string(s.n) + " dt=" + G(s.dt, 6) + " " + s.scheme + " " +
         (s.integrator.empty() ? "-" : s.integrator) + " " + s.implementation +
         " e=" + std::to_string(s.elements);
}

namespace {

std::string F(double v, const char* fmt) {
  if (!std::isfinite(v)) return "-";
  char b[40];
  std::snprintf(b, sizeof b, fmt, v);
  return b;
}

}  // namespace

void PrintTable(std::FILE* out, const std::vector<Row>& rows) {
  std::fprintf(
      out, "%-3s %-10s %4s %-9s %-16s %-15s %-18s %4s %10s %9s %9s %9s %10s %9s %10s %9s %2s  %s\n",
      "#", "axis", "n", "dt", "scheme", "integrator", "beam", "elem", "err%ptp", "f/Hz", "df%",
      "decay/s", "d_decay/s", "d_decay%", "wall/sim", "cpu/sim", "P", "status");
  std::vector<std::string> notes;
  for (size_t i = 0; i < rows.size(); ++i) {
    const Row& r = rows[i];
    std::string status = r.status;
    if (!r.reason.empty() && r.status != "stable") {
      notes.push_back(r.reason);
      status += " [" + std::to_string(notes.size()) + "]";
    }
    const std::string axis = r.v.reference ? "REF" : r.v.axis;
    std::fprintf(
        out,
        "%-3zu %-10s %4d %-9s %-16s %-15s %-18s %4d %10s %9s %9s %9s %10s %9s %10s %9s %2s  %s\n",
        i, axis.c_str(), r.v.s.n, G(r.v.s.dt, 4).c_str(), r.v.s.scheme.c_str(),
        r.v.s.integrator.empty() ? "-" : r.v.s.integrator.c_str(), r.v.s.implementation.c_str(),
        r.v.s.elements, F(r.err_pct, "%.3g").c_str(), F(r.frequency, "%.5g").c_str(),
        F(r.df_pct, "%.2g").c_str(), F(r.decay, "%.4g").c_str(), F(r.ddecay, "%.2g").c_str(),
        F(r.ddecay_pct, "%.2g").c_str(), F(r.cost(), "%.3g").c_str(),
        F(r.cpu_cost(), "%.3g").c_str(), r.pareto ? "*" : "", status.c_str());
  }
  for (size_t i = 0; i < notes.size(); ++i)
    std::fprintf(out, "  [%zu] %s\n", i + 1, notes[i].c_str());
}

void WriteCsv(const std::string& path, const std::vector<Row>& rows) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error(path + ": cannot write");
  f << "index,axis,reference,base,n,dt,window,scheme,integrator,beam,elements,status,reason,"
       "simulated_s,wall_s,wall_per_sim,cpu_per_sim,err_pct_ptp,frequency_hz,frequency_se_hz,df_"
       "pct,"
       "decay_per_s,decay_se_per_s,ddecay_per_s,ddecay_pct,pareto\n";
  for (size_t i = 0; i < rows.size(); ++i) {
    const Row& r = rows[i];
    auto n = [](double v) { return std::isfinite(v) ? G(v, 10) : std::string(); };
    f << i << ',' << r.v.axis << ',' << r.v.reference << ',' << r.v.base << ',' << r.v.s.n << ','
      << G(r.v.s.dt) << ',' << G(r.v.s.window()) << ',' << r.v.s.scheme << ',' << r.v.s.integrator
      << ',' << r.v.s.implementation << ',' << r.v.s.elements << ',' << Csv(r.status) << ','
      << Csv(r.reason) << ',' << n(r.simulated) << ',' << n(r.wall) << ',' << n(r.cost()) << ','
      << n(r.cpu_cost()) << ',' << n(r.err_pct) << ',' << n(r.frequency) << ',' << n(r.frequency_se)
      << ',' << n(r.df_pct) << ',' << n(r.decay) << ',' << n(r.decay_se) << ',' << n(r.ddecay)
      << ',' << n(r.ddecay_pct) << ',' << r.pareto << '\n';
  }
  if (!f) throw std::runtime_error(path + ": write failed");
}

void WriteJson(const std::string& path, const std::vector<Row>& rows,
               const std::vector<std::pair<std::string, std::string>>& meta) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error(path + ": cannot write");
  f << "{\n";
  for (const auto& [k, v] : meta) f << "  " << JsonString(k) << ": " << JsonString(v) << ",\n";
  f << "  \"rows\": [\n";
  for (size_t i = 0; i < rows.size(); ++i) {
    const Row& r = rows[i];
    f << "    {\"index\": " << i << ", \"axis\": " << JsonString(r.v.axis)
      << ", \"reference\": " << (r.v.reference ? "true" : "false")
      << ", \"base\": " << (r.v.base ? "true" : "false") << ", \"n\": " << r.v.s.n
      << ", \"dt\": " << JsonNum(r.v.s.dt) << ", \"window\": " << JsonNum(r.v.s.window())
      << ", \"scheme\": " << JsonString(r.v.s.scheme)
      << ", \"integrator\": " << JsonString(r.v.s.integrator)
      << ", \"beam\": " << JsonString(r.v.s.implementation) << ", \"elements\": " << r.v.s.elements
      << ", \"status\": " << JsonString(r.status) << ", \"reason\": " << JsonString(r.reason)
      << ", \"simulated_s\": " << JsonNum(r.simulated) << ", \"wall_s\": " << JsonNum(r.wall)
      << ", \"wall_per_sim\": " << JsonNum(r.cost())
      << ", \"cpu_per_sim\": " << JsonNum(r.cpu_cost())
      << ", \"err_pct_ptp\": " << JsonNum(r.err_pct)
      << ", \"frequency_hz\": " << JsonNum(r.frequency)
      << ", \"frequency_se_hz\": " << JsonNum(r.frequency_se)
      << ", \"df_pct\": " << JsonNum(r.df_pct) << ", \"decay_per_s\": " << JsonNum(r.decay)
      << ", \"decay_se_per_s\": " << JsonNum(r.decay_se)
      << ", \"ddecay_per_s\": " << JsonNum(r.ddecay)
      << ", \"ddecay_pct\": " << JsonNum(r.ddecay_pct)
      << ", \"pareto\": " << (r.pareto ? "true" : "false") << "}"
      << (i + 1 < rows.size() ? "," : "") << "\n";
  }
  f << "  ]\n}\n";
  if (!f) throw std::runtime_error(path + ": write failed");
}

}  // namespace gleb::tradeoff
