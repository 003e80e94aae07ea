#include "analysis/spectrum.hpp"

#include <fftw3.h>

#include <cmath>
#include <cstdint>
#include <memory>
#include <mutex>
#include <numbers>
#include <stdexcept>

namespace gleb::analysis {

namespace {

/// The FFTW planner is not thread-safe (FFTW manual §5.4): plans are made and destroyed under this.
std::mutex& PlannerMutex() {
  static std::mutex m;
  return m;
}

struct FftwFree {
  void operator()(void* p) const { fftw_free(p); }
};

int NextPowerOfTwo(int64_t n) {
  int64_t p = 1;
  while (p < n) p *= 2;
  return static_cast<int>(p);
}

}  // namespace

Spectrum AmplitudeSpectrum(const std::vector<double>& signal, double dt,
                           const SpectrumOptions& opt) {
  const int64_t n = static_cast<int64_t>(signal.size());
  if (n == 0) throw std::invalid_argument("AmplitudeSpectrum: the signal is empty");
  if (n < kMinSpectrumSamples)
    throw std::invalid_argument("AmplitudeSpectrum: the signal has " + std::to_string(n) +
                                " samples; at least " + std::to_string(kMinSpectrumSamples) +
                                " are needed");
  if (!(dt > 0) || !std::isfinite(dt))
    throw std::invalid_argument("AmplitudeSpectrum: the sampling interval dt = " +
                                std::to_string(dt) + " s must be positive and finite");
  for (int64_t i = 0; i < n; ++i)
    if (!std::isfinite(signal[i]))
      throw std::invalid_argument("AmplitudeSpectrum: sample " + std::to_string(i) +
                                  " is not finite (" + std::to_string(signal[i]) + ")");
  if (opt.window != "hann" && opt.window != "rect")
    throw std::invalid_argument("AmplitudeSpectrum: unknown window \"" + opt.window +
                                "\"; allowed: hann, rect");
  if (opt.zero_padding < 1)
    throw std::invalid_argument(
        "AmplitudeSpectrum: zero_padding = " + std::to_string(opt.zero_padding) + " must be >= 1");
  constexpr int64_t kMaxFft = int64_t{1} << 30;
  if (static_cast<int64_t>(opt.zero_padding) * n > kMaxFft)
    throw std::invalid_argument("AmplitudeSpectrum: zero_padding x samples = " +
                                std::to_string(opt.zero_padding * n) + " exceeds 2^30");
  const double nyquist = 0.5 / dt;
  if (!(opt.f_min >= 0) || !std::isfinite(opt.f_min))
    throw std::invalid_argument("AmplitudeSpectrum: f_min = " + std::to_string(opt.f_min) +
                                " Hz must be >= 0");
  if (!(opt.f_max >= 0) || !std::isfinite(opt.f_max))
    throw std::invalid_argument("AmplitudeSpectrum: f_max = " + std::to_string(opt.f_max) +
                                " Hz must be >= 0 (0: Nyquist)");
  const double f_max = opt.f_max > 0 ? std::min(opt.f_max, nyquist) : nyquist;
  if (opt.f_min > f_max)
    throw std::invalid_argument("AmplitudeSpectrum: the peak search range [" +
                                std::to_string(opt.f_min) + ", " + std::to_string(f_max) +
                                "] Hz is empty (Nyquist " + std::to_string(nyquist) + " Hz)");

  Spectrum s;
  s.n_signal = static_cast<int>(n);
  s.n_fft = NextPowerOfTwo(static_cast<int64_t>(opt.zero_padding) * n);
  s.window = opt.window;
  s.zero_padding = opt.zero_padding;
  s.df = 1.0 / (s.n_fft * dt);
  const int nb = s.n_fft / 2 + 1;

  // Window: symmetric Hann w_i = (1 - cos(2 pi i / (n - 1))) / 2, or rectangular. Its coherent
  // gain sum(w) / n is divided out so that a sine of amplitude A far from 0 and Nyquist shows a
  // single-sided peak of A.
  std::vector<double> w(n, 1.0);
  if (opt.window == "hann")
    for (int64_t i = 0; i < n; ++i)
      w[i] = 0.5 * (1.0 - std::cos(2.0 * std::numbers::pi * static_cast<double>(i) /
                                   static_cast<double>(n - 1)));
  double wsum = 0, mean = 0;
  for (int64_t i = 0; i < n; ++i) wsum += w[i], mean += signal[i];
  mean /= static_cast<double>(n);

  std::unique_ptr<double, FftwFree> in(fftw_alloc_real(s.n_fft));
  std::unique_ptr<fftw_complex, FftwFree> out(fftw_alloc_complex(nb));
  if (!in || !out) throw std::runtime_error("AmplitudeSpectrum: out of memory for the FFT");
  fftw_plan plan;
  {
    std::lock_guard<std::mutex> lock(PlannerMutex());
    // FFTW_ESTIMATE: the plan depends only on n_fft (and the buffers' alignment, which
    // fftw_alloc_* fixes), never on timing measurements, so results are bitwise reproducible.
    plan = fftw_plan_dft_r2c_1d(s.n_fft, in.get(), out.get(), FFTW_ESTIMATE);
  }
  if (!plan) throw std::runtime_error("AmplitudeSpectrum: FFTW could not make a plan");
  double* x = in.get();
  for (int64_t i = 0; i < n; ++i) x[i] = (signal[i] - mean) * w[i];
  for (int64_t i = n; i < s.n_fft; ++i) x[i] = 0.0;
  fftw_execute(plan);
  {
    std::lock_guard<std::mutex> lock(PlannerMutex());
    fftw_destroy_plan(plan);
  }

  s.frequency.resize(nb);
  s.amplitude.resize(nb);
  const fftw_complex* X = out.get();
  for (int k = 0; k < nb; ++k) {
    s.frequency[k] = k * s.df;
    // Single-sided: bins other than DC and Nyquist carry the power of their negative twin.
    const double twice = (k == 0 || 2 * k == s.n_fft) ? 1.0 : 2.0;
    s.amplitude[k] = twice * std::hypot(X[k][0], X[k][1]) / wsum;
  }

  // Peak: the largest bin in [f_min, f_max], refined by a parabola through the log-amplitudes of
  // it and its two neighbours (exact for a Gaussian lobe). Bias bound, one tone, T = n dt: near
  // its top, Hann's lobe is log W(d) = -c2 d^2 - c4 d^4 - ..., so the three-point fit at spacing
  // h = 1 / (n_fft dt) errs by O((c4 / c2) h^3): the bias falls by ~8 per doubling of the
  // padding. Measured (spectrum_test, sweep over 4 / T): <= 0.013 bin = 0.012 / T with
  // zero_padding 1 (n_fft ~ n), <= 1.5e-4 / T at 4, <= 2e-5 / T at 8. The rectangular window's
  // lobe is far from Gaussian and its sidelobes leak: <= 0.2 / T unpadded, a floor ~2e-3 / T
  // from padding 4 on. A maximum at the edge of the search range that is not a local maximum
  // (the spectrum still rises past the edge) is reported unrefined.
  const int k0 = static_cast<int>(std::ceil(opt.f_min / s.df - 1e-9));
  const int k1 = std::min(nb - 1, static_cast<int>(std::floor(f_max / s.df + 1e-9)));
  if (k0 > k1)
    throw std::invalid_argument("AmplitudeSpectrum: no frequency bin lies in [" +
                                std::to_string(opt.f_min) + ", " + std::to_string(f_max) + "] Hz");
  int kp = k0;
  for (int k = k0 + 1; k <= k1; ++k)
    if (s.amplitude[k] > s.amplitude[kp]) kp = k;
  s.peak_frequency = s.frequency[kp];
  s.peak_amplitude = s.amplitude[kp];
  if (kp > 0 && kp < nb - 1) {
    const double a = s.amplitude[kp - 1], b = s.amplitude[kp], c = s.amplitude[kp + 1];
    if (a > 0 && b > 0 && c > 0 && b >= a && b >= c) {
      const double la = std::log(a), lb = std::log(b), lc = std::log(c);
      const double den = la - 2.0 * lb + lc;
      if (den < 0) {
        const double p = 0.5 * (la - lc) / den;  // in [-0.5, 0.5] bins at a local maximum
        s.peak_frequency = (kp + p) * s.df;
        s.peak_amplitude = std::exp(lb - 0.25 * (la - lc) * p);
      }
    }
  }
  return s;
}

std::vector<double> MeanBeamDisplacement(const std::vector<double>& w_rows, int nodes) {
  if (nodes <= 0)
    throw std::invalid_argument("MeanBeamDisplacement: nodes = " + std::to_string(nodes) +
                                " must be positive");
  if (w_rows.size() % static_cast<size_t>(nodes) != 0)
    throw std::invalid_argument("MeanBeamDisplacement: " + std::to_string(w_rows.size()) +
                                " values are not rows of " + std::to_string(nodes) + " nodes");
  const size_t rows = w_rows.size() / nodes;
  std::vector<double> mean(rows);
  for (size_t r = 0; r < rows; ++r) {
    double sum = 0;
    for (int j = 0; j < nodes; ++j) sum += w_rows[r * nodes + j];
    mean[r] = sum / nodes;
  }
  return mean;
}

double ClampedClampedFirstFrequency(const BeamSpec& beam) {
  constexpr double kBeta1L = 4.730040745;
  const double L = beam.length;
  const double area = beam.depth * beam.thickness;
  const double inertia = beam.depth * beam.thickness * beam.thickness * beam.thickness / 12.0;
  return kBeta1L * kBeta1L / (2.0 * std::numbers::pi * L * L) *
         std::sqrt(beam.youngs_modulus * inertia / (beam.density * area));
}

double MassLoadedFrequency(double f0, double mu) {
  if (!(mu > -1))
    throw std::invalid_argument("MassLoadedFrequency: mass ratio mu = " + std::to_string(mu) +
                                " must be > -1");
  return f0 / std::sqrt(1.0 + mu);
}

}  // namespace gleb::analysis
