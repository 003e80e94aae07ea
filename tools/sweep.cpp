// gleb_sweep: the resonance curve of a stepped-sine run (docs/forced.md). For each dwell of the
// scene's sweep (beam.loads[K].sweep_frequencies), the steady state of the beam's response is
// detected (analysis/lockin.hpp: successive periods agree in amplitude and phase), and its
// amplitude and phase at the drive frequency are reported; a dwell that never becomes steady
// says so. The response is the mean vertical displacement of all beam nodes (as the spectrum's)
// or, with --signal midspan, the node nearest the middle.
//
//   gleb_sweep RUN.h5 [--load K] [--signal mean|midspan] [--tolerance 1e-3] [--json FILE]
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "analysis/lockin.hpp"
#include "common/h5.hpp"
#include "common/json_text.hpp"
#include "common/scene.hpp"

int main(int argc, char** argv) {
  CLI::App app{"gleb_sweep: amplitude and phase of a stepped-sine run at each drive frequency"};
  std::string path, signal = "mean", json;
  int load = -1;
  double tol = 1e-3;
  app.add_option("file", path, "the run's HDF5 file")->required();
  app.add_option("--load", load, "index of the swept load in beam.loads (default: the first)");
  app.add_option("--signal", signal, "mean (of all nodes' w) or midspan")
      ->check(CLI::IsMember({"mean", "midspan"}));
  app.add_option("--tolerance", tol,
                 "steady when 3 successive periods agree to this (relative, amplitude and phase)")
      ->check(CLI::Range(1e-9, 0.5));
  app.add_option("--json", json, "also write the table as JSON here");
  CLI11_PARSE(app, argc, argv);
  try {
    auto f = gleb::h5::File::Open(path);
    const hid_t id = f.id();
    const gleb::Scene s =
        gleb::ParseScene(gleb::h5::ReadAttrString(id, "/", "scene_text"), path + ":scene_text");
    int k = load;
    if (k < 0)
      for (size_t i = 0; i < s.beam.loads.size() && k < 0; ++i)
        if (!s.beam.loads[i].sweep_frequencies.empty()) k = static_cast<int>(i);
    if (k < 0 || k >= static_cast<int>(s.beam.loads.size()) ||
        s.beam.loads[k].sweep_frequencies.empty())
      throw std::runtime_error(path + ": the run's scene has no swept load (beam.loads[" +
                               std::to_string(k) + "].sweep_frequencies)");
    const gleb::LoadSpec& L = s.beam.loads[k];
    std::vector<int64_t> dims;
    const std::vector<double> w = gleb::h5::Read(id, "/beam/w", &dims);
    const std::vector<double> time = gleb::h5::Read(id, "/beam/time");
    const int64_t rows = dims.at(0), nodes = dims.at(1);
    std::vector<double> y(static_cast<size_t>(rows));
    for (int64_t r = 0; r < rows; ++r) {
      if (signal == "midspan") {
        y[r] = w[r * nodes + nodes / 2];
      } else {
        double m = 0;
        for (int64_t n = 0; n < nodes; ++n) m += w[r * nodes + n];
        y[r] = m / static_cast<double>(nodes);
      }
    }
    const double dt = s.output_interval;
    std::printf(
        "%s: beam.loads[%d], %zu frequencies, %d periods each; response: %s beam "
        "displacement every %.3g s; steady: 3 periods agreeing to %.0e\n",
        path.c_str(), k, L.sweep_frequencies.size(), L.sweep_periods,
        signal == "mean" ? "mean" : "midspan", dt, tol);
    std::printf("%10s  %14s  %10s  %s\n", "f (Hz)", "amplitude (m)", "phase (rad)", "steady");
    std::string rows_json;
    int unsteady = 0;
    for (size_t i = 0; i < L.sweep_frequencies.size(); ++i) {
      const double fi = L.sweep_frequencies[i], a = L.sweep_start[i], b = a + L.sweep_periods / fi;
      // The samples of the dwell (from its first sample on or after its start).
      const int64_t r0 = static_cast<int64_t>(std::ceil(a / dt - 1e-9));
      const int64_t r1 =
          std::min<int64_t>(rows - 1, static_cast<int64_t>(std::floor(b / dt + 1e-9)));
      if (r1 - r0 < 16) {
        std::printf("%10.4f  %14s  %10s  not recorded (the run ends at t = %.4g s)\n", fi, "-", "-",
                    time.empty() ? 0.0 : time.back());
        ++unsteady;
        continue;
      }
      const std::vector<double> seg(y.begin() + r0, y.begin() + r1 + 1);
      const gleb::analysis::SteadyStateResult st =
          gleb::analysis::DetectSteadyState(seg, dt, r0 * dt - a, fi, tol, 3);
      // Phase relative to the drive sin(2 pi f (t - start) + phase) = cos(... + phase - pi/2).
      const double lag = std::remainder(st.lockin.phase + L.phase - M_PI / 2, 2 * M_PI);
      char how[96];
      if (st.steady)
        std::snprintf(how, sizeof how, "from period %d of %d", st.first_period, L.sweep_periods);
      else
        std::snprintf(how, sizeof how, "NOT steady within %d periods (last ones shown)",
                      L.sweep_periods);
      unsteady += !st.steady;
      std::printf("%10.4f  %14.6e  %10.4f  %s\n", fi, st.lockin.amplitude, lag, how);
      char js[256];
      std::snprintf(js, sizeof js,
                    "%s{\"frequency\": %.10g, \"amplitude\": %.10g, \"phase_lag\": %.10g, "
                    "\"steady\": %s, \"first_period\": %d}",
                    rows_json.empty() ? "" : ",\n  ", fi, st.lockin.amplitude, lag,
                    st.steady ? "true" : "false", st.first_period);
      rows_json += js;
    }
    if (unsteady)
      std::printf("%d of %zu frequencies without a steady state\n", unsteady,
                  L.sweep_frequencies.size());
    if (!json.empty()) {
      std::ofstream o(json);
      o << "{\"file\": " << gleb::JsonString(path) << ", \"signal\": \"" << signal
        << "\", \"tolerance\": " << tol << ", \"periods\": " << L.sweep_periods
        << ",\n \"rows\": [\n  " << rows_json << "]}\n";
      if (!o) throw std::runtime_error("cannot write " + json);
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gleb_sweep: %s\n", e.what());
    return 1;
  }
}
