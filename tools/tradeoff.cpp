// gleb_tradeoff: the speed/accuracy trade of a scene (issue 13). Runs the scene, one run after
// the other (so each is timed alone), over variants along axes (coupling window n DEM steps,
// coupling scheme, dem.dt, DEM integrator, beam implementation, beam elements), each through
// gleb_inprocess with `--set key=value` overrides. The reference is the finest run (smallest
// window and dt, most elements of the axes chosen). Variants the scene parser refuses are listed
// with its reason. Prints a table (error as % of the reference peak-to-peak of the disk trajectory
// for one-disk scenes, else of the midspan beam deflection; frequency and decay rate of a
// damped-sine fit of the mean beam displacement; wall per simulated second; stable or the guard
// that stopped the run) and writes it as CSV and JSON, with a log-log PNG of error against cost
// (tools/tradeoff_plot.py, if /usr/bin/python3 and matplotlib are there).
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "analysis/damped_sine.hpp"
#include "analysis/spectrum.hpp"
#include "common/h5.hpp"
#include "common/scene.hpp"
#include "tools/tradeoff_core.hpp"

extern char** environ;

namespace {

volatile sig_atomic_t g_child = 0;  // the run in progress, killed if the tool is interrupted

extern "C" void OnSignal(int sig) {
  if (g_child > 0) kill(static_cast<pid_t>(g_child), SIGKILL);
  signal(sig, SIG_DFL);
  raise(sig);
}

namespace fs = std::filesystem;
using gleb::tradeoff::Row;

struct Child {
  int rc = -1;  // exit code; 128 + signal if killed
  bool timed_out = false;
  double wall = 0;
  double cpu = 0;  // user + system seconds of the child
};

// Runs argv[0] with stdout and stderr to files; kills it after timeout_s.
Child Spawn(const std::vector<std::string>& args, const std::string& out_file,
            const std::string& err_file, double timeout_s) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, out_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 2, err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  Child c;
  pid_t pid = -1;
  const auto t0 = std::chrono::steady_clock::now();
  const int e = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (e != 0) {
    std::ofstream(err_file) << "cannot start " << args[0] << ": " << std::strerror(e) << "\n";
    return c;
  }
  g_child = pid;
  int status = 0;
  struct rusage ru {};
  for (;;) {  // bounded by the timeout
    const pid_t w = wait4(pid, &status, WNOHANG, &ru);
    if (w == pid) break;
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (el > timeout_s) {
      kill(pid, SIGKILL);
      wait4(pid, &status, 0, &ru);
      c.timed_out = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  g_child = 0;
  c.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  c.cpu = static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
          1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
  c.rc = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return c;
}

std::string Slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

struct Recorded {
  std::vector<double> t, traj;    // the compared trajectory (disk y or midspan w)
  std::vector<double> tb, wmean;  // mean beam displacement
};

// The trajectory a run recorded: the disk's height for a one-disk scene, else the midspan
// deflection (linear between the nodes around x = L/2).
Recorded ReadRun(const std::string& path, bool disk, double length) {
  Recorded r;
  auto f = gleb::h5::File::Open(path);
  const hid_t id = f.id();
  std::vector<int64_t> wd;
  r.tb = gleb::h5::Read(id, "/beam/time");
  const auto w = gleb::h5::Read(id, "/beam/w", &wd);
  const auto x = gleb::h5::Read(id, "/beam/x");
  const int nodes = wd.size() == 2 ? static_cast<int>(wd[1]) : 0;
  if (nodes < 2 || static_cast<int64_t>(r.tb.size()) != wd[0])
    throw std::runtime_error(path + ": /beam/w is not (rows x nodes)");
  r.wmean = gleb::analysis::MeanBeamDisplacement(w, nodes);
  if (disk) {
    std::vector<int64_t> yd;
    r.t = gleb::h5::Read(id, "/dem/time");
    const auto y = gleb::h5::Read(id, "/dem/y", &yd);
    const int64_t nd = yd.size() == 2 ? yd[1] : 1;
    for (size_t i = 0; i < r.t.size(); ++i) r.traj.push_back(y[i * static_cast<size_t>(nd)]);
  } else {
    r.t = r.tb;
    int j = 0;
    while (j + 2 < nodes && x[j + 1] < 0.5 * length) ++j;
    const double a = (0.5 * length - x[j]) / (x[j + 1] - x[j]);
    for (size_t i = 0; i < r.tb.size(); ++i) {
      const double* row = &w[i * static_cast<size_t>(nodes)];
      r.traj.push_back(row[j] + a * (row[j + 1] - row[j]));
    }
  }
  return r;
}

std::vector<std::string> SplitList(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

std::string Fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.12g", v);
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "gleb_tradeoff: error against cost of a scene over coupling windows, schemes, DEM steps, "
      "integrators and beam models (runs are sequential, each one timed alone)"};
  std::string scene_path, axes_text = "window,scheme,dt,integrator,beam,elements";
  std::string window_l, scheme_l, dt_l, integ_l, beam_l, elem_l;
  std::string out_dir, runner = GLEB_INPROCESS_EXE, implicit_runner = GLEB_IMPLICIT_EXE,
                       python = "/usr/bin/python3";
  std::string plot_script = GLEB_SOURCE_DIR "/tools/tradeoff_plot.py";
  std::vector<std::string> sets;
  std::vector<int> skip;
  double duration = 0, fit_from = 0.2, tolerance = 0.1, timeout_s = 1800;
  bool grid = false, no_plot = false, keep = false, dry_run = false, resume = false,
       no_new_runs = false;
  std::string cost_kind = "wall";
  app.add_option("scene", scene_path, "scene file (TOML)")->required();
  app.add_option("--axes", axes_text,
                 "axes varied, comma-separated: window, scheme, dt, integrator, beam, elements");
  app.add_option("--window", window_l, "DEM steps per window n (default 1,2,5,10,20,50,100)");
  app.add_option("--scheme", scheme_l, "coupling schemes (default: all)");
  app.add_option("--dt", dt_l, "dem.dt values in s (default: the scene's x 1/4, 1/2, 1, 2)");
  app.add_option("--integrator", integ_l, "DEM integrators (default gear5,velocity-verlet)");
  app.add_option("--beam", beam_l, "beam.implementation values (default: all five)");
  app.add_option("--elements", elem_l, "beam.elements values (default 10,20,50,100 + the scene's)");
  app.add_flag("--grid", grid, "every combination of the chosen axes (default: one at a time)");
  app.add_option("--duration", duration, "run.duration override, s (default: the scene's)");
  app.add_option("--set", sets, "extra key=value override for every run (repeatable)")
      ->allow_extra_args(false);
  std::vector<std::string> implicit_sets;
  app.add_option("--implicit-set", implicit_sets,
                 "key=value override for the coupling.scheme = \"implicit\" runs only, e.g. "
                 "coupling.tolerance=1e-4 (repeatable)")
      ->allow_extra_args(false);
  app.add_option("--fit-from", fit_from,
                 "the damped-sine fit uses t >= this fraction of the duration (default 0.2)");
  app.add_option("--tolerance", tolerance, "error bound for the recommendation, % (default 0.1)");
  app.add_option("--out", out_dir, "output directory (default out/tradeoff/<scene name>)");
  app.add_option("--runner", runner, "the gleb_inprocess executable");
  app.add_option("--implicit-runner", implicit_runner,
                 "the gleb_implicit executable (coupling.scheme = \"implicit\" runs)");
  app.add_option("--timeout", timeout_s, "per-run wall-clock limit, s (default 1800)");
  app.add_option("--python", python, "python for the plot (default /usr/bin/python3)");
  app.add_flag("--no-plot", no_plot, "no PNG");
  app.add_option("--cost", cost_kind,
                 "cost of the Pareto front and the recommendation: wall (default) or cpu (the "
                 "run's CPU seconds: steadier on a loaded machine)")
      ->check(CLI::IsMember({"wall", "cpu"}));
  app.add_flag("--keep", keep, "keep each run's HDF5 file and logs");
  app.add_flag("--dry-run", dry_run, "list the variants and the refused ones, run nothing");
  app.add_flag("--resume", resume,
               "reuse the runs --out already holds from an earlier --keep sweep with the same "
               "arguments (run_<i>.h5, .err, .status: exit code, wall s, CPU s, timed out)");
  app.add_flag("--no-new-runs", no_new_runs, "with --resume: list the missing runs as not run");
  app.add_option("--skip", skip, "row numbers of the plan not to run (listed as not run)")
      ->delimiter(',');
  CLI11_PARSE(app, argc, argv);
  signal(SIGINT, OnSignal);
  signal(SIGTERM, OnSignal);

  std::vector<std::string> common = sets;
  if (duration > 0) common.push_back("run.duration=" + Fmt(duration));
  gleb::Scene scene;
  try {
    scene = gleb::LoadScene(scene_path, common);
  } catch (const gleb::SceneError& e) {
    std::fprintf(stderr, "[gleb_tradeoff] scene error: %s\n", e.what());
    return 2;
  }
  gleb::tradeoff::Axes axes;
  axes.grid = grid;
  try {
    for (const auto& a : SplitList(axes_text)) {
      if (std::find(gleb::tradeoff::kAxisNames.begin(), gleb::tradeoff::kAxisNames.end(), a) ==
          gleb::tradeoff::kAxisNames.end())
        throw std::invalid_argument("--axes: unknown axis '" + a +
                                    "' (allowed: window, scheme, dt, integrator, beam, elements)");
      axes.chosen.insert(a);
    }
    if (!window_l.empty()) {
      axes.window.clear();
      for (const auto& v : SplitList(window_l)) axes.window.push_back(std::stoi(v));
    }
    if (!scheme_l.empty()) axes.scheme = SplitList(scheme_l);
    if (!dt_l.empty())
      for (const auto& v : SplitList(dt_l)) axes.dt.push_back(std::stod(v));
    if (!integ_l.empty()) axes.integrator = SplitList(integ_l);
    if (!beam_l.empty()) axes.implementation = SplitList(beam_l);
    if (!elem_l.empty())
      for (const auto& v : SplitList(elem_l)) axes.elements.push_back(std::stoi(v));
    for (int n : axes.window)
      if (n < 1) throw std::invalid_argument("--window: n = " + std::to_string(n) + " < 1");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "[gleb_tradeoff] %s\n", e.what());
    return 2;
  }
  const gleb::tradeoff::Settings base = gleb::tradeoff::BaseSettings(scene);
  gleb::tradeoff::CompleteAxes(base, scene.has_dem, &axes);
  const auto plan = gleb::tradeoff::Plan(base, axes);

  const bool disk = scene.has_dem && scene.dem.disks.size() == 1 && scene.dem.layer.count == 0;
  const std::string signal = disk ? "disk height /dem/y" : "midspan deflection w(L/2)";
  // One output interval for all: the scene's, raised to the largest window planned, and rounded
  // to a whole number of each run's window (the reference is interpolated where grids differ).
  double interval = scene.output_interval;
  for (const auto& v : plan) interval = std::max(interval, v.s.window());
  if (out_dir.empty()) out_dir = "out/tradeoff/" + scene.name;
  fs::create_directories(out_dir);

  std::vector<Row> rows;
  std::vector<Recorded> rec(plan.size());
  for (size_t i = 0; i < plan.size(); ++i) {
    Row r;
    r.v = plan[i];
    const double w = r.v.s.window();
    const double per = w * std::max(1.0, std::round(interval / w));
    const std::string h5 = out_dir + "/run_" + std::to_string(i) + ".h5";
    std::vector<std::string> ov = common;
    for (const auto& o : gleb::tradeoff::Overrides(base, r.v.s)) ov.push_back(o);
    if (r.v.s.scheme == "implicit")
      for (const auto& o : implicit_sets) ov.push_back(o);
    ov.push_back("output.interval=" + Fmt(per));
    ov.push_back("output.file=\"" + h5 + "\"");
    std::string run_with = runner;
    try {
      // Validated as the runner will; coupling.scheme = "implicit" runs in one process.
      if (gleb::LoadScene(scene_path, ov).scheme.implicit_window) run_with = implicit_runner;
    } catch (const gleb::SceneError& e) {
      r.status = "refused";
      r.reason = e.what();  // without the list of overrides: the row shows the settings
      r.reason = r.reason.substr(0, r.reason.find(" (scene overrides: "));
      std::fprintf(stderr, "[gleb_tradeoff] %zu/%zu %s: refused\n", i + 1, plan.size(),
                   gleb::tradeoff::Describe(r.v.s).c_str());
      rows.push_back(r);
      continue;
    }
    if (dry_run) {
      r.status = "planned";
      rows.push_back(r);
      continue;
    }
    std::vector<std::string> args = {run_with, scene_path, "--quiet", "--overwrite"};
    for (const auto& o : ov) args.push_back("--set=" + o);
    const std::string err = out_dir + "/run_" + std::to_string(i) + ".err";
    const std::string log = out_dir + "/run_" + std::to_string(i) + ".out";
    std::error_code ec;
    // --resume: a run this output directory already holds (its .status file: exit code, wall
    // and CPU seconds, written after each run with --keep) is read instead of run again.
    const std::string status_file = out_dir + "/run_" + std::to_string(i) + ".status";
    Child c;
    bool reused = false;
    if (resume && fs::exists(status_file)) {
      std::ifstream sf(status_file);
      int timed_out = 0;
      reused = static_cast<bool>(sf >> c.rc >> c.wall >> c.cpu >> timed_out);
      c.timed_out = timed_out != 0;
    }
    const bool skipped = std::find(skip.begin(), skip.end(), static_cast<int>(i)) != skip.end();
    if (!reused && (no_new_runs || skipped)) {
      r.status = "not run";
      r.reason = skipped ? "--skip" : "no result in " + out_dir + " (--resume --no-new-runs)";
      rows.push_back(r);
      continue;
    }
    if (!reused) {
      fs::remove(h5, ec);
      c = Spawn(args, log, err, timeout_s);
      if (keep)
        std::ofstream(status_file) << c.rc << ' ' << Fmt(c.wall) << ' ' << Fmt(c.cpu) << ' '
                                   << (c.timed_out ? 1 : 0) << '\n';
    }
    r.wall = c.wall;
    r.cpu = c.cpu < 0 ? NAN : c.cpu;  // -1: not measured
    const std::string err_text = Slurp(err);
    if (c.rc == 0) {
      r.status = "stable";
      r.simulated = scene.duration;
    } else {
      const std::string g =
          c.timed_out ? std::string("timeout") : gleb::tradeoff::StopReason(err_text, &r.reason);
      // A node that fails before the first window refused the settings (e.g. a step above its
      // stable one); later, a guard stopped the run.
      const bool at_start = r.reason.find("at step -1") != std::string::npos;
      r.status = (at_start ? "refused: " : "stopped: ") + g;
      if (c.timed_out) r.reason = "killed after " + Fmt(timeout_s) + " s (--timeout)";
    }
    try {
      if (fs::exists(h5)) rec[i] = ReadRun(h5, disk, scene.beam.length);
      if (r.simulated == 0 && !rec[i].tb.empty()) r.simulated = rec[i].tb.back();
    } catch (const std::exception& e) {
      if (r.status == "stable") r.status = "stopped: error", r.reason = e.what();
    }
    if (!keep && !reused) {
      fs::remove(h5, ec);
      if (c.rc == 0) fs::remove(err, ec), fs::remove(log, ec);
    }
    std::fprintf(stderr, "[gleb_tradeoff] %zu/%zu %s: %s, %.2f s wall\n", i + 1, plan.size(),
                 gleb::tradeoff::Describe(r.v.s).c_str(), r.status.c_str(), r.wall);
    rows.push_back(r);
  }

  // Errors against the reference (rows[0]); the damped-sine fit of the mean beam displacement
  // over t >= fit_from * duration, in every run that reached the end.
  const double t_fit = fit_from * scene.duration;
  for (size_t i = 0; i < rows.size(); ++i) {
    Row& r = rows[i];
    // A run that stopped before its second sample has nothing to compare beyond t = 0.
    if (rec[i].t.size() < 2) continue;
    if (!rec[0].t.empty())
      r.err_pct =
          gleb::tradeoff::TrajectoryErrorPercent(rec[0].t, rec[0].traj, rec[i].t, rec[i].traj);
    if (!r.usable()) continue;
    std::vector<double> seg;
    double t0 = 0;
    for (size_t k = 0; k < rec[i].tb.size(); ++k)
      if (rec[i].tb[k] >= t_fit - 1e-12) {
        if (seg.empty()) t0 = rec[i].tb[k];
        seg.push_back(rec[i].wmean[k]);
      }
    if (seg.size() < 16 || rec[i].tb.size() < 2) continue;
    try {
      const double dts = rec[i].tb[1] - rec[i].tb[0];
      const auto fit = gleb::analysis::FitDampedSine(seg, dts, t0);
      r.frequency = fit.frequency, r.frequency_se = fit.frequency_se;
      r.decay = fit.decay_rate, r.decay_se = fit.decay_rate_se;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "[gleb_tradeoff] fit of run %zu: %s\n", i, e.what());
    }
  }
  const bool cpu_cost = cost_kind == "cpu";
  gleb::tradeoff::Compare(&rows, cpu_cost);

  const std::string ref = gleb::tradeoff::Describe(rows[0].v.s);
  std::printf("scene %s, %.6g s simulated, trajectory: %s, output every %.6g s\n",
              scene_path.c_str(), scene.duration, signal.c_str(), interval);
  std::printf("reference (row 0): %s (the smallest window and dt, the most elements)\n",
              ref.c_str());
  std::printf(
      "fit: damped sine of the mean beam displacement over t >= %.4g s (%.0f %% of the run)\n",
      t_fit, 100 * fit_from);
  std::printf(
      "wall/sim: wall seconds per simulated second (runs one after the other; the machine may "
      "be shared: compare ratios); cpu/sim: the run's user + system CPU seconds per simulated "
      "second (the bus's spin waits included); P: on the Pareto front of error against %s/sim\n\n",
      cost_kind.c_str());
  gleb::tradeoff::PrintTable(stdout, rows);
  const int best = gleb::tradeoff::FastestWithin(rows, tolerance, cpu_cost);
  std::string rec_text = "none";
  if (best >= 0) {
    char b[256];
    std::snprintf(b, sizeof b, "row %d: %s (%.3g %s s per simulated s, error %.3g %%)", best,
                  gleb::tradeoff::Describe(rows[best].v.s).c_str(),
                  cpu_cost ? rows[best].cpu_cost() : rows[best].cost(), cost_kind.c_str(),
                  rows[best].err_pct);
    rec_text = b;
  }
  std::printf("\nfastest within %.3g %% of the reference (trajectory and frequency): %s\n",
              tolerance, rec_text.c_str());
  std::fflush(stdout);

  const std::string csv = out_dir + "/tradeoff.csv", json = out_dir + "/tradeoff.json";
  try {
    gleb::tradeoff::WriteCsv(csv, rows);
    gleb::tradeoff::WriteJson(json, rows,
                              {{"scene", scene_path},
                               {"duration_s", Fmt(scene.duration)},
                               {"trajectory", signal},
                               {"reference", ref},
                               {"fit_from_s", Fmt(t_fit)},
                               {"tolerance_pct", Fmt(tolerance)},
                               {"cost", cost_kind},
                               {"fastest_within_tolerance", rec_text}});
  } catch (const std::exception& e) {
    std::fprintf(stderr, "[gleb_tradeoff] %s\n", e.what());
    return 1;
  }
  std::printf("wrote %s, %s\n", csv.c_str(), json.c_str());
  if (!no_plot && !dry_run) {
    const std::string png = out_dir + "/tradeoff.png";
    if (access(python.c_str(), X_OK) != 0) {
      std::printf("no plot: %s not found\n", python.c_str());
    } else {
      const Child c = Spawn({python, plot_script, csv, png, scene.name, cost_kind},
                            out_dir + "/plot.out", out_dir + "/plot.err", 120);
      if (c.rc == 0)
        std::printf("wrote %s\n", png.c_str());
      else
        std::printf("no plot (%s failed, see %s/plot.err)\n", plot_script.c_str(), out_dir.c_str());
    }
  }
  return 0;
}
