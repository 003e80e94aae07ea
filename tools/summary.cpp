// gleb_summary: prints what a run did, from its HDF5 file: the beam (midspan and mean
// displacement: extremes, and whether and at what frequency the mean displacement rings: a
// damped-sine fit with its standard errors and the spectrum's peak), the disk of a one-disk
// scene the same way, lift-off (or, without a beam, the rigid floor's and walls' mean reaction
// against the disks' weight), and the logger's completeness. --from restricts every figure.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>

#include "analysis/ringing.hpp"
#include "common/h5.hpp"
#include "common/scene.hpp"

namespace {

/// The samples at t >= from on one time step: the logger appends the last state even when it
/// falls between two output times, so a last sample off the grid is left out.
struct Series {
  std::vector<double> t, y;
};
Series From(const std::vector<double>& t, const std::vector<double>& y, double from) {
  Series s;
  for (size_t i = 0; i < t.size(); ++i)
    if (t[i] >= from - 1e-12) s.t.push_back(t[i]), s.y.push_back(y[i]);
  const size_t n = s.t.size();
  if (n >= 3) {
    const double h = s.t[1] - s.t[0], last = s.t[n - 1] - s.t[n - 2];
    if (std::fabs(last - h) > 1e-6 * h) s.t.pop_back(), s.y.pop_back();
  }
  return s;
}

void Extremes(const char* what, const Series& s, double ref) {
  double lo = HUGE_VAL, hi = -HUGE_VAL, tlo = 0, thi = 0;
  for (size_t i = 0; i < s.y.size(); ++i) {
    const double u = s.y[i] - ref;
    if (u < lo) lo = u, tlo = s.t[i];
    if (u > hi) hi = u, thi = s.t[i];
  }
  std::printf("%s: min %.6e m at t = %.5f s, max %.6e m at t = %.5f s, peak-to-peak %.6e m\n", what,
              lo, tlo, hi, thi, hi - lo);
}

/// Whether `s` rings (analysis/ringing.hpp), and at what frequency; nothing is called a
/// frequency where no damped sine describes the signal (a chattering disk, creep).
void Frequency(const char* what, const Series& s) {
  if (s.t.size() < 16) {
    std::printf("%s: too few states (%zu) at these times for a frequency\n", what, s.t.size());
    return;
  }
  const double dt = (s.t.back() - s.t.front()) / static_cast<double>(s.t.size() - 1);
  const auto r = gleb::analysis::AnalyseRinging(s.y, dt, s.t.front());
  if (r.rings)
    std::printf(
        "%s rings at %.4f +- %.2g Hz, decay rate %.4g +- %.2g 1/s (damped-sine fit over "
        "[%g, %g] s, explains %.1f %% of the variance); spectrum peak %.4f Hz (bins of %.3g "
        "Hz)\n",
        what, r.fit.frequency, r.fit.frequency_se, r.fit.decay_rate, r.fit.decay_rate_se,
        s.t.front(), s.t.back(), 100 * r.explained, r.spectrum.peak_frequency, r.spectrum.df);
  else
    std::printf(
        "%s: no dominant frequency over [%g, %g] s (the best damped sine explains %.1f %% of "
        "the variance over %.1f of its periods)\n",
        what, s.t.front(), s.t.back(), 100 * r.explained, r.cycles);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"gleb_summary: summary of a gleb run from its HDF5 file"};
  std::string path;
  double t0 = 0;
  app.add_option("file", path, "HDF5 file written by logger_node")->required();
  app.add_option("--from", t0, "analyse the frequency from this time on (s)");
  CLI11_PARSE(app, argc, argv);
  try {
    auto f = gleb::h5::File::Open(path);
    const hid_t id = f.id();
    const bool beam = gleb::h5::Exists(id, "/beam/w"), dem = gleb::h5::Exists(id, "/dem/y");
    std::vector<double> t;  // the states' times (the beam's, else the disks')
    std::vector<int64_t> d;
    int disks = 0;
    if (dem) {
      gleb::h5::Read(id, "/dem/y", &d);
      disks = d.size() > 1 ? static_cast<int>(d[1]) : 0;
    }
    t = gleb::h5::Read(id, beam ? "/beam/time" : "/dem/time");
    if (t.empty()) throw std::runtime_error("no recorded states in " + path);
    std::printf("run %s: %zu states over [%g, %g] s%s\n",
                gleb::h5::ReadAttrString(id, "/", "run_id").c_str(), t.size(), t.front(), t.back(),
                t0 > 0 ? (" (figures below: t >= " + std::to_string(t0) + " s)").c_str() : "");
    if (beam) {
      std::vector<int64_t> bd;
      const auto w = gleb::h5::Read(id, "/beam/w", &bd);
      const int64_t rows = bd[0], nodes = bd[1];
      int64_t col = nodes / 2;
      std::string where = "node " + std::to_string(col);
      if (gleb::h5::Exists(id, "/beam/x")) {
        const auto x = gleb::h5::Read(id, "/beam/x");
        if (static_cast<int64_t>(x.size()) == nodes) {
          const double xm = 0.5 * (x.front() + x.back());
          for (int64_t k = 0; k < nodes; ++k)
            if (std::fabs(x[k] - xm) < std::fabs(x[col] - xm)) col = k;
          char b[64];
          std::snprintf(b, sizeof b, "x = %.4g m", x[col]);
          where = b;
        }
      }
      std::vector<double> mid(rows), mean(rows, 0.0);
      for (int64_t i = 0; i < rows; ++i) {
        mid[i] = w[i * nodes + col];
        for (int64_t k = 0; k < nodes; ++k) mean[i] += w[i * nodes + k];
        mean[i] /= static_cast<double>(nodes);
      }
      const std::string m = "beam midspan (" + where + ") displacement";
      Extremes(m.c_str(), From(t, mid, t0), 0.0);
      const Series ms = From(t, mean, t0);
      Extremes("mean beam displacement", ms, 0.0);
      Frequency("mean beam displacement", ms);
    }
    if (disks == 1) {  // a one-disk scene: the disk itself
      const auto td = gleb::h5::Read(id, "/dem/time");
      const auto y = gleb::h5::Read(id, "/dem/y");
      const Series s = From(td, y, t0);
      if (!s.y.empty()) {
        Extremes("disk 0 centre vertical displacement (from its first state shown)", s, s.y[0]);
        Frequency("disk 0 centre height", s);
      }
    } else if (disks > 1) {
      std::printf("%d disks (their states: gleb_inspect, tools/plot_run.py)\n", disks);
    }
    if (!gleb::h5::Exists(id, "/beam")) {
      // A DEM-only scene: the vertical reactions (floor_y + left_y + right_y, columns 1, 3, 5)
      // averaged from the impulses over the second half of the run (or from --from).
      std::vector<int64_t> d;
      const auto imp = gleb::h5::Read(id, "/dem/impulses", &d);
      double W = 0;
      const double g =
          gleb::ParseScene(gleb::h5::ReadAttrString(id, "/", "scene_text"), path + ":scene_text")
              .gravity;
      for (double m : gleb::h5::Read(id, "/dem/mass")) W += m * g;
      size_t a = 0;
      const double ta = t0 > 0 ? t0 : 0.5 * t.back();
      while (a + 1 < t.size() && t[a] < ta) ++a;
      const size_t b = t.size() - 1;
      auto vert = [&](size_t i, int c) { return imp[i * d[1] + c]; };
      std::printf("no beam (a DEM-only scene): the disks rest on the rigid floor\n");
      if (b > a) {
        const double T = t[b] - t[a];
        const double fl = (vert(b, 5) - vert(a, 5)) / T;
        const double wl = (vert(b, 1) - vert(a, 1) + vert(b, 3) - vert(a, 3)) / T;
        std::printf(
            "mean vertical reactions over [%g, %g] s: floor %.6e N, walls %.6e N, weight %.6e N, "
            "(floor + walls) / weight = %.6f\n",
            t[a], t[b], -fl, -wl, W, W > 0 ? (-fl - wl) / W : 0.0);
      }
    } else if (gleb::h5::Exists(id, "/dem")) {
      double lift = -1;
      if (H5Aexists(id, "first_liftoff_time") > 0)
        lift = gleb::h5::ReadAttrDouble(id, "/", "first_liftoff_time");
      if (lift >= 0)
        std::printf("first lift-off of a disk from the beam at t = %.6f s\n", lift);
      else
        std::printf("no disk left the beam\n");
    }
    const double complete = gleb::h5::ReadAttrDouble(id, "/", "complete");
    std::vector<double> gaps;
    if (gleb::h5::Exists(id, "/gaps/step")) gaps = gleb::h5::Read(id, "/gaps/step");
    std::printf("file %s: %s, %zu gaps\n", path.c_str(),
                complete > 0 ? "complete" : "INCOMPLETE (run did not end normally or lost states)",
                gaps.size());
    hsize_t bytes = 0;
    if (H5Fget_filesize(id, &bytes) >= 0)
      std::printf("file size %.1f MB (beam every %g s, disks every %g s)\n", bytes / 1e6,
                  gleb::h5::ReadAttrDouble(id, "/", "output_interval"),
                  H5Aexists(id, "disk_interval") > 0
                      ? gleb::h5::ReadAttrDouble(id, "/", "disk_interval")
                      : gleb::h5::ReadAttrDouble(id, "/", "output_interval"));
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gleb_summary: %s\n", e.what());
    return 1;
  }
}
