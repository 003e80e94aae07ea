// The ringing classifier (analysis/ringing.hpp): a ring-down rings, a chattering signal and
// creep do not, whatever their spectrum's peak.
#include "analysis/ringing.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

namespace {

using gleb::analysis::AnalyseRinging;

constexpr double kPi = std::numbers::pi;
constexpr double kDt = 2e-4;

TEST(Ringing, ARingDownWithNoiseRingsAtItsFrequency) {
  // 48.6 Hz at 9 /s (the 159-disk layer's free vibration), noise 5 % of the amplitude: the fit
  // explains ~99 % and gives f within 5 standard errors (the fit's own test, damped_sine_test,
  // checks those errors against the scatter of many noise seeds).
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0.0, 5e-7);
  std::vector<double> y(2400);
  for (size_t i = 0; i < y.size(); ++i) {
    const double t = i * kDt;
    y[i] = 1e-5 * std::exp(-9 * t) * std::sin(2 * kPi * 48.6 * t + 0.4) - 2e-5 + g(rng);
  }
  const auto r = AnalyseRinging(y, kDt);
  EXPECT_TRUE(r.rings);
  EXPECT_GT(r.explained, 0.95);
  EXPECT_NEAR(r.fit.frequency, 48.6, 5 * r.fit.frequency_se + 1e-9);
  EXPECT_NEAR(r.fit.decay_rate, 9.0, 5 * r.fit.decay_rate_se + 1e-9);
  EXPECT_NEAR(r.spectrum.peak_frequency, 48.6, 1.0);
}

TEST(Ringing, AChatteringSignalDoesNotRing) {
  // A disk chattering on the beam: random impacts (a jump in height, decaying fast) at random
  // times. Its spectrum has a largest peak; no damped sine explains it.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> y(2400, 0.0);
  double h = 0;
  for (size_t i = 0; i < y.size(); ++i) {
    if (u(rng) < 0.02) h += 1e-6 * u(rng);
    h *= 0.9;
    y[i] = h;
  }
  const auto r = AnalyseRinging(y, kDt);
  EXPECT_FALSE(r.rings) << "explained " << r.explained << ", f " << r.fit.frequency;
  EXPECT_LT(r.explained, 0.8);
  EXPECT_GT(r.spectrum.peak_amplitude, 0);
}

TEST(Ringing, CreepWithoutOscillationDoesNotRing) {
  // A slow random walk (the settling layer): most of its variance is the drift, not a sine.
  std::mt19937_64 rng(11);
  std::normal_distribution<double> g(0.0, 1e-9);
  std::vector<double> y(2400);
  double w = 0;
  for (auto& v : y) v = (w += g(rng));
  const auto r = AnalyseRinging(y, kDt);
  EXPECT_FALSE(r.rings) << "explained " << r.explained << ", f " << r.fit.frequency;
}

}  // namespace
