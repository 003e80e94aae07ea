// Verification of gleb_spectrum (SPEC §6-§7): peak frequency and amplitude of synthetic signals
// sampled like the project's runs, their convergence with zero padding, and the closed forms.
#include "analysis/spectrum.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <vector>

namespace gleb::analysis {
namespace {

constexpr double kDt = 1e-4;           // s, the runs' output interval
constexpr int kSamples = 15001;        // t = 0 .. 1.5 s
constexpr double kT = kSamples * kDt;  // record length (s): the natural resolution is 1 / T

/// Deterministic uniform noise in [-1, 1] (64-bit LCG, Knuth's MMIX constants).
class Noise {
 public:
  double operator()() {
    state_ = state_ * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(state_ >> 11) / static_cast<double>(1ULL << 53) * 2.0 - 1.0;
  }

 private:
  uint64_t state_ = 12345;
};

// Two tones of different amplitudes (the paper's lightest and heaviest mass-loaded first
// frequencies), an offset, and noise of 2 % of the larger amplitude.
constexpr double kF1 = 14.7, kA1 = 1.0e-3, kF2 = 48.5, kA2 = 0.35e-3;
constexpr double kOffset = -2.0e-3, kNoise = 2.0e-5;

std::vector<double> TwoTones() {
  Noise noise;
  std::vector<double> s(kSamples);
  for (int i = 0; i < kSamples; ++i) {
    const double t = i * kDt;
    s[i] = kOffset + kA1 * std::sin(2 * std::numbers::pi * kF1 * t + 0.4) +
           kA2 * std::sin(2 * std::numbers::pi * kF2 * t + 1.1) + kNoise * noise();
  }
  return s;
}

// Frequency bound (derivation in spectrum.cpp): the Hann/log-parabola bias of one tone is
// <= 2e-5 / T at zero padding 8; the other tone's leakage (Hann sidelobes ~ 1 / k^3 at k ~ 45 bins
// of 1 / T) and the noise (Cramer-Rao sigma_f ~ 1e-4 Hz here) add well under 1e-3 / T. We state
// 0.02 / T = 0.013 Hz, the resolution the analysis claims, and show the measured error is far
// inside it.
constexpr double kFreqBound = 0.02 / kT;
// Amplitude: the Hann/log-parabola scalloping residue is <= 4e-6 relative at padding 8; the noise
// (sigma = kNoise / sqrt(3)) gives one Hann bin an amplitude scatter of
// 2 sigma sqrt(sum w^2) / sum w = 2 sigma sqrt(1.5 / n) = 2.3e-7, i.e. 6.6e-4 of the weaker tone.
// Tolerance: 0.2 % (3 sigma for the weaker tone).
constexpr double kAmpRel = 2e-3;

TEST(AmplitudeSpectrum, RecoversTheDominantToneWithinTheResolutionBound) {
  const Spectrum s = AmplitudeSpectrum(TwoTones(), kDt, {});
  EXPECT_EQ(s.n_signal, kSamples);
  EXPECT_EQ(s.n_fft, 131072);  // next power of two >= 8 x 15001
  EXPECT_EQ(s.window, "hann");
  EXPECT_EQ(s.zero_padding, 8);
  EXPECT_DOUBLE_EQ(s.df, 1.0 / (131072 * kDt));
  ASSERT_EQ(s.frequency.size(), 131072u / 2 + 1);
  ASSERT_EQ(s.amplitude.size(), s.frequency.size());
  EXPECT_NEAR(s.peak_frequency, kF1, kFreqBound);
  EXPECT_NEAR(s.peak_amplitude, kA1, kAmpRel * kA1);
  std::printf("dominant tone: f = %.6f Hz (error %.2e Hz = %.2e / T), A = %.6e (rel. error %.2e)\n",
              s.peak_frequency, s.peak_frequency - kF1, (s.peak_frequency - kF1) * kT,
              s.peak_amplitude, s.peak_amplitude / kA1 - 1);
}

TEST(AmplitudeSpectrum, FindsTheSecondPeakWhenFMinExcludesTheFirst) {
  SpectrumOptions o;
  o.f_min = 30;
  const Spectrum s = AmplitudeSpectrum(TwoTones(), kDt, o);
  EXPECT_NEAR(s.peak_frequency, kF2, kFreqBound);
  EXPECT_NEAR(s.peak_amplitude, kA2, kAmpRel * kA2);
  // f_max excluding the second peak brings back the first.
  o.f_min = 0.5;
  o.f_max = 30;
  EXPECT_NEAR(AmplitudeSpectrum(TwoTones(), kDt, o).peak_frequency, kF1, kFreqBound);
}

TEST(AmplitudeSpectrum, RemovesTheMean) {
  const Spectrum s = AmplitudeSpectrum(TwoTones(), kDt, {});
  // The offset is 2x the larger tone; after mean removal DC holds only the window's leakage of
  // the tones' partial cycles (< 1 % of kA1).
  EXPECT_LT(s.amplitude[0], 0.01 * kA1);
}

TEST(AmplitudeSpectrum, FrequencyErrorConvergesWithZeroPadding) {
  // (a) Bias of one noiseless tone, worst case over a sweep of 200 frequencies across 4 / T:
  //     falls ~8x per doubling of the padding (the O(h^3) of the log-parabola, spectrum.cpp).
  // (b) The two-tone noisy signal: the error is inside the bound from padding 1 on and settles
  //     at the noise and leakage floor.
  const int pads[] = {1, 2, 4, 8, 16};
  double bias[5], two[5];
  std::printf(
      "zero padding | n_fft  | bin (Hz) | 1-tone max bias (x 1/T) | 2-tone error (x 1/T)\n");
  for (int j = 0; j < 5; ++j) {
    SpectrumOptions o;
    o.zero_padding = pads[j];
    o.f_min = 20;
    o.f_max = 80;
    bias[j] = 0;
    int n_fft = 0;
    for (int m = 0; m < 200; ++m) {
      const double f = 48.0 + m * 0.02 / kT;
      std::vector<double> s(kSamples);
      for (int i = 0; i < kSamples; ++i) s[i] = std::sin(2 * std::numbers::pi * f * i * kDt + 0.3);
      const Spectrum r = AmplitudeSpectrum(s, kDt, o);
      bias[j] = std::max(bias[j], std::abs(r.peak_frequency - f) * kT);
      n_fft = r.n_fft;
    }
    SpectrumOptions o2;
    o2.zero_padding = pads[j];
    two[j] = std::abs(AmplitudeSpectrum(TwoTones(), kDt, o2).peak_frequency - kF1) * kT;
    std::printf("%12d | %6d | %8.5f | %23.3e | %20.3e\n", pads[j], n_fft, 1.0 / (n_fft * kDt),
                bias[j], two[j]);
  }
  for (int j = 0; j + 1 < 5; ++j) EXPECT_GT(bias[j] / bias[j + 1], 5.0) << "padding " << pads[j];
  EXPECT_LT(bias[0], 0.013);  // unpadded (n_fft = 16384 ~ 1.09 n): 0.013 bin
  EXPECT_LT(bias[3], 2e-5 * 1.5);
  for (int j = 0; j < 5; ++j) EXPECT_LT(two[j], 0.02) << "padding " << pads[j];
  EXPECT_LT(two[3], 1e-3);
}

TEST(AmplitudeSpectrum, RectangularWindowFindsTheDominantTone) {
  // Rect: coherent gain 1, a larger interpolation bias (<= 2e-3 / T single tone from padding 4)
  // and stronger leakage from the second tone; still inside 0.02 / T.
  SpectrumOptions o;
  o.window = "rect";
  const Spectrum s = AmplitudeSpectrum(TwoTones(), kDt, o);
  EXPECT_EQ(s.window, "rect");
  EXPECT_NEAR(s.peak_frequency, kF1, kFreqBound);
  EXPECT_NEAR(s.peak_amplitude, kA1, 0.01 * kA1);  // rect scalloping residue ~2e-3 + leakage
}

TEST(AmplitudeSpectrum, IsBitwiseDeterministic) {
  const auto sig = TwoTones();
  const Spectrum a = AmplitudeSpectrum(sig, kDt, {});
  const Spectrum b = AmplitudeSpectrum(sig, kDt, {});
  ASSERT_EQ(a.amplitude.size(), b.amplitude.size());
  EXPECT_EQ(
      0, std::memcmp(a.amplitude.data(), b.amplitude.data(), a.amplitude.size() * sizeof(double)));
  EXPECT_EQ(
      0, std::memcmp(a.frequency.data(), b.frequency.data(), a.frequency.size() * sizeof(double)));
  EXPECT_EQ(0, std::memcmp(&a.peak_frequency, &b.peak_frequency, sizeof(double)));
  EXPECT_EQ(0, std::memcmp(&a.peak_amplitude, &b.peak_amplitude, sizeof(double)));
}

TEST(AmplitudeSpectrum, RejectsBadInput) {
  const std::vector<double> ok(100, 1.0);
  EXPECT_THROW(AmplitudeSpectrum({}, kDt), std::invalid_argument);
  EXPECT_THROW(AmplitudeSpectrum(std::vector<double>(kMinSpectrumSamples - 1, 0.0), kDt),
               std::invalid_argument);
  EXPECT_NO_THROW(AmplitudeSpectrum(std::vector<double>(kMinSpectrumSamples, 0.0), kDt));
  EXPECT_THROW(AmplitudeSpectrum(ok, 0.0), std::invalid_argument);
  EXPECT_THROW(AmplitudeSpectrum(ok, -kDt), std::invalid_argument);
  EXPECT_THROW(AmplitudeSpectrum(ok, std::numeric_limits<double>::quiet_NaN()),
               std::invalid_argument);
  for (double bad :
       {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    auto s = ok;
    s[37] = bad;
    try {
      AmplitudeSpectrum(s, kDt);
      ADD_FAILURE() << "no exception for " << bad;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("sample 37"), std::string::npos) << e.what();
    }
  }
  SpectrumOptions o;
  o.window = "hamming";
  EXPECT_THROW(AmplitudeSpectrum(ok, kDt, o), std::invalid_argument);
  o = {};
  o.zero_padding = 0;
  EXPECT_THROW(AmplitudeSpectrum(ok, kDt, o), std::invalid_argument);
  o = {};
  o.f_min = -1;
  EXPECT_THROW(AmplitudeSpectrum(ok, kDt, o), std::invalid_argument);
  o = {};
  o.f_min = 60;
  o.f_max = 50;
  EXPECT_THROW(AmplitudeSpectrum(ok, kDt, o), std::invalid_argument);
  o = {};
  o.f_min = 1e5;  // above Nyquist (5 kHz)
  EXPECT_THROW(AmplitudeSpectrum(ok, kDt, o), std::invalid_argument);
}

TEST(MeanBeamDisplacement, AveragesEachRowOverTheNodes) {
  const std::vector<double> w = {1, 2, 3, -3, 0, 6};
  const auto m = MeanBeamDisplacement(w, 3);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_DOUBLE_EQ(m[0], 2.0);
  EXPECT_DOUBLE_EQ(m[1], 1.0);
  EXPECT_THROW(MeanBeamDisplacement(w, 4), std::invalid_argument);
  EXPECT_THROW(MeanBeamDisplacement(w, 0), std::invalid_argument);
}

TEST(ClosedForms, MatchTheTable1BeamAndTheMassLoadedFrequencies) {
  const BeamSpec beam;  // defaults are the Table 1 beam
  const double f0 = ClampedClampedFirstFrequency(beam);
  EXPECT_NEAR(f0, 89.06, 0.005);  // SPEC §7, 4 significant figures
  // SPEC §7: the five layers' mass ratios (§5) give 48.5, 37.2, 27.5, 22.8, 14.7 Hz (to 0.1 Hz).
  const double mu[] = {2.37, 4.73, 9.47, 14.20, 35.50};
  const double f[] = {48.5, 37.2, 27.5, 22.8, 14.7};
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(MassLoadedFrequency(f0, mu[i]), f[i], 0.05) << mu[i];
  EXPECT_DOUBLE_EQ(MassLoadedFrequency(10.0, 0.0), 10.0);
  EXPECT_THROW(MassLoadedFrequency(10.0, -1.0), std::invalid_argument);
}

}  // namespace
}  // namespace gleb::analysis
