// gleb_analyze: the free-vibration analysis of a run (SPEC §5.4, §6): the amplitude spectrum of
// the mean vertical displacement of all beam nodes and its resonant (peak) frequency, a
// damped-sine fit of the same signal (frequency and decay rate with standard errors, and
// whether it rings at all: analysis/ringing.hpp), compared with the mass-loaded clamped-clamped
// beam f0 / sqrt(1 + mu) for a distributed layer or, for one disk at midspan, with the
// point-mass frequency; and the midspan deflection history.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "analysis/ringing.hpp"
#include "analysis/spectrum.hpp"
#include "common/h5.hpp"
#include "common/json_text.hpp"
#include "common/scene.hpp"

namespace {

using gleb::JsonString;
using gleb::analysis::Spectrum;

std::vector<double> ReadDataset(hid_t id, const std::string& file, const std::string& path,
                                std::vector<int64_t>* dims) {
  if (!gleb::h5::Exists(id, path)) throw std::runtime_error(file + ": missing dataset " + path);
  return gleb::h5::Read(id, path, dims);
}

struct Result {
  std::string file, run_id;
  int disks = 0;
  double beam_mass = 0, disk_mass = 0, mu = 0, f0 = 0, f_loaded = 0;
  std::string boundary;
  double t_from = 0, t_to = 0, dt = 0;
  bool dropped_last = false;
  Spectrum spectrum;
  gleb::analysis::Ringing ringing;
  /// One disk at midspan: Rayleigh's point-mass frequency (static-deflection shape: the beam
  /// adds 13/35 of its mass to the disk's on the midspan stiffness 192 E I / L^3); 0 otherwise.
  double f_point = 0;
  double disk_x = -1;
  double midspan_x = 0, mid_min = 0, mid_max = 0, mid_mean = 0, mid_final = 0;  // m
};

Result Analyze(const std::string& path, double from, const gleb::analysis::SpectrumOptions& opt) {
  Result r;
  r.file = path;
  auto f = gleb::h5::File::Open(path);
  const hid_t id = f.id();
  std::vector<int64_t> dt_dims, w_dims;
  const auto time = ReadDataset(id, path, "/beam/time", &dt_dims);
  const auto w = ReadDataset(id, path, "/beam/w", &w_dims);
  if (w_dims.size() != 2 || w_dims[1] < 1)
    throw std::runtime_error(path + ": /beam/w is not a (rows x nodes) dataset");
  const int64_t rows = w_dims[0];
  const int nodes = static_cast<int>(w_dims[1]);
  if (static_cast<int64_t>(time.size()) != rows)
    throw std::runtime_error(path + ": /beam/time has " + std::to_string(time.size()) +
                             " rows but /beam/w has " + std::to_string(rows));
  if (H5Aexists(id, "scene_text") <= 0)
    throw std::runtime_error(path + ": missing root attribute scene_text");
  std::string scene_path = path + ":scene_text";
  if (H5Aexists(id, "scene_path") > 0) scene_path = gleb::h5::ReadAttrString(id, "/", "scene_path");
  if (H5Aexists(id, "run_id") > 0) r.run_id = gleb::h5::ReadAttrString(id, "/", "run_id");
  const gleb::Scene scene =
      gleb::ParseScene(gleb::h5::ReadAttrString(id, "/", "scene_text"), scene_path);

  // Mass ratio: disks / beam, each disk a cylinder of its thickness (SPEC §1, §5).
  const gleb::BeamSpec& b = scene.beam;
  r.beam_mass = b.density * b.length * b.thickness * b.depth;
  if (scene.has_dem)
    for (const auto& d : scene.dem.disks) {
      r.disk_mass += d.density * std::numbers::pi * d.radius * d.radius * d.thickness;
      r.disk_x = d.x;
      ++r.disks;
    }
  r.mu = r.disk_mass / r.beam_mass;
  r.boundary = b.boundary;
  r.f0 = gleb::analysis::ClampedClampedFirstFrequency(b);
  r.f_loaded = gleb::analysis::MassLoadedFrequency(r.f0, r.mu);
  if (r.disks == 1 && std::abs(r.disk_x - 0.5 * b.length) <= 0.01 * b.length &&
      b.boundary == "clamped-clamped") {
    const double I = b.depth * b.thickness * b.thickness * b.thickness / 12;
    const double k = 192 * b.youngs_modulus * I / (b.length * b.length * b.length);
    r.f_point = std::sqrt(k / (r.disk_mass + 13.0 / 35.0 * r.beam_mass)) / (2 * std::numbers::pi);
  }

  // Rows at t >= from, uniformly spaced. The logger appends the last state even when it falls
  // between two output intervals: such a short last step is left out.
  int64_t i0 = 0;
  while (i0 < rows && time[i0] < from - 1e-12) ++i0;
  int64_t i1 = rows;  // one past the last row used
  const auto need = [&](int64_t min) {
    if (i1 - i0 < min)
      throw std::runtime_error(path + ": too few samples: " + std::to_string(i1 - i0) +
                               " uniformly spaced states at t >= " + std::to_string(from) +
                               " s; the spectrum needs at least " +
                               std::to_string(gleb::analysis::kMinSpectrumSamples));
  };
  need(3);
  r.dt = time[i0 + 1] - time[i0];
  if (!(r.dt > 0)) throw std::runtime_error(path + ": /beam/time does not increase");
  const double tol = 1e-6 * r.dt;
  if (std::abs(time[i1 - 1] - time[i1 - 2] - r.dt) > tol) {
    --i1;
    r.dropped_last = true;
  }
  need(gleb::analysis::kMinSpectrumSamples);
  for (int64_t i = i0 + 1; i < i1; ++i)
    if (std::abs(time[i] - time[i - 1] - r.dt) > tol)
      throw std::runtime_error(path + ": non-uniform sampling at t = " + std::to_string(time[i]) +
                               " s (step " + std::to_string(time[i] - time[i - 1]) + " s, not " +
                               std::to_string(r.dt) + " s): missing states?");
  r.t_from = time[i0];
  r.t_to = time[i1 - 1];

  const std::vector<double> rows_used(w.begin() + i0 * nodes, w.begin() + i1 * nodes);
  const auto mean = gleb::analysis::MeanBeamDisplacement(rows_used, nodes);
  r.spectrum = gleb::analysis::AmplitudeSpectrum(mean, r.dt, opt);
  if (mean.size() >= 16) r.ringing = gleb::analysis::AnalyseRinging(mean, r.dt, r.t_from);

  // Midspan: the node nearest x = L / 2 (node positions from /beam/x when recorded).
  int mid = nodes / 2;
  r.midspan_x = nodes > 1 ? b.length * mid / (nodes - 1) : 0;
  if (gleb::h5::Exists(id, "/beam/x")) {
    const auto x = gleb::h5::Read(id, "/beam/x");
    if (static_cast<int>(x.size()) == nodes) {
      for (int j = 0; j < nodes; ++j)
        if (std::abs(x[j] - 0.5 * b.length) < std::abs(x[mid] - 0.5 * b.length)) mid = j;
      r.midspan_x = x[mid];
    }
  }
  r.mid_min = r.mid_max = w[i0 * nodes + mid];
  double sum = 0;
  for (int64_t i = i0; i < i1; ++i) {
    const double v = w[i * nodes + mid];
    r.mid_min = std::min(r.mid_min, v);
    r.mid_max = std::max(r.mid_max, v);
    sum += v;
  }
  r.mid_mean = sum / static_cast<double>(i1 - i0);
  r.mid_final = w[(i1 - 1) * nodes + mid];
  return r;
}

void PrintText(const Result& r) {
  const Spectrum& s = r.spectrum;
  std::printf("file %s%s%s\n", r.file.c_str(), r.run_id.empty() ? "" : ", run ", r.run_id.c_str());
  std::printf("beam mass %.6e kg, %d disks of mass %.6e kg: mass ratio mu = %.4f\n", r.beam_mass,
              r.disks, r.disk_mass, r.mu);
  std::printf("f0 (beam alone, clamped-clamped closed form) = %.4f Hz%s%s\n", r.f0,
              r.boundary == "clamped-clamped" ? "" : "; NOTE: the scene's boundary is ",
              r.boundary == "clamped-clamped" ? "" : r.boundary.c_str());
  if (r.disks == 1)
    std::printf("one disk: a point mass, not a distributed layer (no mass-loaded comparison); %s\n",
                r.f_point > 0
                    ? ("point-mass frequency (Rayleigh: disk + 13/35 of the beam on 192 EI/L^3; "
                       "+1.6 % at a massless disk, less for heavier ones) = " +
                       std::to_string(r.f_point) + " Hz")
                          .c_str()
                    : "the disk is not at midspan: no point-mass frequency is given");
  else
    std::printf("f0 / sqrt(1 + mu) = %.4f Hz\n", r.f_loaded);
  std::printf("analysed interval: t in [%.6g, %.6g] s, %d samples every %.6g s%s\n", r.t_from,
              r.t_to, s.n_signal, r.dt,
              r.dropped_last ? " (last state off the output grid left out)" : "");
  std::printf(
      "spectrum of the mean displacement of all beam nodes: %s window, zero padding %d "
      "(n_fft %d), bin %.6g Hz, resolution 1/T %.6g Hz\n",
      s.window.c_str(), s.zero_padding, s.n_fft, s.df, 1.0 / (s.n_signal * r.dt));
  std::printf("resonant (peak) frequency = %.4f Hz, amplitude %.6e m\n", s.peak_frequency,
              s.peak_amplitude);
  const auto& g = r.ringing;
  if (g.rings)
    std::printf(
        "damped-sine fit: f = %.4f +- %.2g Hz, decay rate %.4g +- %.2g 1/s, amplitude %.4g m "
        "(explains %.1f %% of the variance)\n",
        g.fit.frequency, g.fit.frequency_se, g.fit.decay_rate, g.fit.decay_rate_se, g.fit.amplitude,
        100 * g.explained);
  else
    std::printf(
        "damped-sine fit: the signal does not ring (the best damped sine explains %.1f %% of the "
        "variance over %.1f of its periods): no frequency beyond the spectrum's peak\n",
        100 * g.explained, g.cycles);
  const double ref = r.disks == 1 ? r.f_point : r.f_loaded;
  if (ref > 0) {
    const double diff = s.peak_frequency - ref;
    std::printf("difference from %s: %+.4f Hz (%+.2f %%)\n",
                r.disks == 1 ? "the point-mass frequency" : "f0 / sqrt(1 + mu)", diff,
                100.0 * diff / ref);
  }
  std::printf(
      "midspan (x = %.6g m) deflection over the interval: min %.6f mm, max %.6f mm, mean %.6f mm, "
      "final %.6f mm\n",
      r.midspan_x, 1e3 * r.mid_min, 1e3 * r.mid_max, 1e3 * r.mid_mean, 1e3 * r.mid_final);
}

void PrintJson(const Result& r) {
  const Spectrum& s = r.spectrum;
  const double diff = s.peak_frequency - r.f_loaded;
  std::printf(
      "{\"file\": %s, \"run_id\": %s, \"beam_mass_kg\": %.10g, \"disks\": %d, "
      "\"disk_mass_kg\": %.10g, \"mass_ratio\": %.10g, \"boundary\": %s, \"f0_hz\": %.10g, "
      "\"f_mass_loaded_hz\": %.10g, \"interval_s\": [%.10g, %.10g], \"samples\": %d, "
      "\"dt_s\": %.10g, \"dropped_last_state\": %s, \"window\": %s, \"zero_padding\": %d, "
      "\"n_fft\": %d, \"df_hz\": %.10g, \"peak_frequency_hz\": %.10g, \"peak_amplitude_m\": "
      "%.10g, \"difference_hz\": %.10g, \"difference_percent\": %.10g, \"midspan\": {\"x_m\": "
      "%.10g, \"min_mm\": %.10g, \"max_mm\": %.10g, \"mean_mm\": %.10g, \"final_mm\": %.10g}, "
      "\"point_mass_frequency_hz\": %s, \"damped_sine\": {\"rings\": %s, \"frequency_hz\": "
      "%.10g, \"frequency_se_hz\": %.4g, \"decay_rate\": %.10g, \"decay_rate_se\": %.4g, "
      "\"explained\": %.6g}}\n",
      JsonString(r.file).c_str(), JsonString(r.run_id).c_str(), r.beam_mass, r.disks, r.disk_mass,
      r.mu, JsonString(r.boundary).c_str(), r.f0, r.f_loaded, r.t_from, r.t_to, s.n_signal, r.dt,
      r.dropped_last ? "true" : "false", JsonString(s.window).c_str(), s.zero_padding, s.n_fft,
      s.df, s.peak_frequency, s.peak_amplitude, diff, 100.0 * diff / r.f_loaded, r.midspan_x,
      1e3 * r.mid_min, 1e3 * r.mid_max, 1e3 * r.mid_mean, 1e3 * r.mid_final,
      r.f_point > 0 ? std::to_string(r.f_point).c_str() : "null",
      r.ringing.rings ? "true" : "false", r.ringing.fit.frequency, r.ringing.fit.frequency_se,
      r.ringing.fit.decay_rate, r.ringing.fit.decay_rate_se, r.ringing.explained);
}

}  // namespace

/// A DEM-only run (no [beam], docs/hdf5_layout.md): nothing to analyse; says so. True if so.
bool NoBeam(const std::string& path, bool json) {
  auto f = gleb::h5::File::Open(path);
  if (gleb::h5::Exists(f.id(), "/beam") || H5Aexists(f.id(), "beam") <= 0) return false;
  const std::string why = gleb::h5::ReadAttrString(f.id(), "/", "beam");
  if (json)
    std::printf("{\"file\": %s, \"beam\": null, \"note\": %s}\n", JsonString(path).c_str(),
                JsonString(why).c_str());
  else
    std::printf(
        "file %s: no beam (%s): gleb_analyze analyses the beam's vibration; nothing to "
        "analyse here (gleb_summary prints the disks and the floor's reaction)\n",
        path.c_str(), why.c_str());
  return true;
}

int main(int argc, char** argv) {
  CLI::App app{
      "gleb_analyze: resonant frequency of a run (FFT of the mean beam displacement) against "
      "the mass-loaded beam, and its midspan deflection"};
  std::string path;
  double from = 0;
  bool json = false;
  gleb::analysis::SpectrumOptions opt;
  app.add_option("file", path, "HDF5 file written by logger_node")->required();
  app.add_option("--from", from, "analyse the states at t >= this (s)")->capture_default_str();
  app.add_option("--window", opt.window, "spectral window")
      ->check(CLI::IsMember({"hann", "rect"}))
      ->capture_default_str();
  app.add_option("--zero-padding", opt.zero_padding, "n_fft = next power of two >= this x samples")
      ->check(CLI::Range(1, 1024))
      ->capture_default_str();
  app.add_option("--f-min", opt.f_min, "ignore peaks below this frequency (Hz)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_flag("--json", json, "print the results as one JSON object");
  CLI11_PARSE(app, argc, argv);
  try {
    if (NoBeam(path, json)) return 0;
    const Result r = Analyze(path, from, opt);
    if (json)
      PrintJson(r);
    else
      PrintText(r);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gleb_analyze: %s\n", e.what());
    return 1;
  }
}
