#pragma once
/// Amplitude spectra of recorded beam motion (SPEC §6) and the closed-form frequencies they are
/// compared with (SPEC §7): a windowed, zero-padded real FFT (FFTW3) with the peak refined by
/// parabolic interpolation on the log-amplitude.
#include <string>
#include <vector>

#include "common/scene.hpp"

namespace gleb::analysis {

struct SpectrumOptions {
  std::string window = "hann";  ///< "hann" | "rect"
  int zero_padding = 8;         ///< n_fft = next power of two >= zero_padding * n (>= 1)
  double f_min = 0.5;           ///< Hz; the peak search ignores frequencies below
  double f_max = 0;             ///< Hz; the peak search ignores frequencies above (0: Nyquist)
};

struct Spectrum {
  std::vector<double> frequency;  ///< Hz, bins k * df, k = 0 .. n_fft / 2
  std::vector<double> amplitude;  ///< single-sided amplitude spectrum, units of the signal
  double df = 0;                  ///< Hz, bin width 1 / (n_fft dt)
  int n_signal = 0;               ///< samples analysed
  int n_fft = 0;                  ///< transform length (power of two)
  std::string window;             ///< "hann" | "rect"
  int zero_padding = 0;           ///< requested factor; n_fft / n_signal is at least this
  double peak_frequency = 0;      ///< Hz, refined by interpolation
  double peak_amplitude = 0;      ///< units of the signal, refined by interpolation
};

/// Samples a signal needs at the least.
inline constexpr int kMinSpectrumSamples = 8;

/// Single-sided amplitude spectrum of `signal` sampled every `dt` seconds: mean removed, window
/// applied with its coherent gain divided out (a sine of amplitude A shows a peak of ~A),
/// zero-padded, and the largest peak in [f_min, f_max] refined. Deterministic (FFTW_ESTIMATE
/// plans, aligned buffers). Throws std::invalid_argument for an empty or too short signal,
/// dt <= 0, non-finite samples or bad options.
Spectrum AmplitudeSpectrum(const std::vector<double>& signal, double dt,
                           const SpectrumOptions& opt = {});

/// Row-major (rows x nodes) displacements -> the mean over the nodes of each row.
/// Throws std::invalid_argument if nodes <= 0 or the size is not a multiple of nodes.
std::vector<double> MeanBeamDisplacement(const std::vector<double>& w_rows, int nodes);

/// First bending frequency (Hz) of the clamped-clamped Euler-Bernoulli beam (SPEC §7):
/// (beta1 L)^2 / (2 pi L^2) sqrt(E I / (rho A)), beta1 L = 4.730040745, I = depth thickness^3 / 12.
double ClampedClampedFirstFrequency(const BeamSpec& beam);

/// A uniformly distributed added mass ratio mu lowers a frequency to f0 / sqrt(1 + mu) (SPEC §6).
double MassLoadedFrequency(double f0, double mu);

}  // namespace gleb::analysis
