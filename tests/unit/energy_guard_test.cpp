// The dem_node's energy guard (dem_node/energy_guard.hpp, docs/coupling.md "Energy guard") on
// synthetic energies: it fires on a gain above kTolerance (K_max + floor) beyond the allowance
// for the contacts at rest, not below; the load work is no gain; the floor keeps a still start
// quiet; its message names the energies, the implementation and the scheme.
#include "dem_node/energy_guard.hpp"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

namespace gleb::dem {
namespace {

/// Beam kinetic energy ke (J) and a potential energy pe (J) at time t.
EnergySample At(double t, double ke, double pe, double overlap = 0, double load_work = 0) {
  EnergySample s;
  s.t = t;
  s.beam_kinetic = ke;
  s.beam_potential = pe;
  s.load_work = load_work;
  s.max_overlap = overlap;
  return s;
}

/// A guard whose allowance is weight x overlap and whose floor is 1e-4 x weight_radius.
EnergyGuard Started(double weight, double weight_radius) {
  EnergyGuard g;
  g.Start({weight, weight_radius});
  return g;
}

bool Fires(EnergyGuard* g, const EnergySample& s) {
  try {
    g->Check(s, "impl", "serial");
  } catch (const std::runtime_error&) {
    return true;
  }
  return false;
}

// K_max = 1 J, floor 1e-4 J: the threshold is 0.05 x 1.0001 J = 0.050005 J of gain.
TEST(EnergyGuard, FiresOnAGainAboveFivePercentOfTheLargestKineticEnergyNotBelow) {
  EnergyGuard below = Started(1.0, 1.0);
  EXPECT_FALSE(Fires(&below, At(0.0, 1.0, 0.0)));
  EXPECT_FALSE(Fires(&below, At(1e-3, 1.0, 0.0499)));
  EXPECT_NEAR(below.worst(), 0.0499 / 1.0001, 1e-12);
  EXPECT_DOUBLE_EQ(below.worst_time(), 1e-3);
  EnergyGuard above = Started(1.0, 1.0);
  EXPECT_FALSE(Fires(&above, At(0.0, 1.0, 0.0)));
  EXPECT_TRUE(Fires(&above, At(1e-3, 1.0, 0.0501)));
}

TEST(EnergyGuard, TheWorkOfTheBeamLoadsIsNoGain) {
  EnergyGuard g = Started(1.0, 1.0);
  EXPECT_FALSE(Fires(&g, At(0.0, 1.0, 0.0)));
  EXPECT_FALSE(Fires(&g, At(1e-3, 1.0, 0.5, 0.0, /*load_work=*/0.5)));
  EXPECT_TRUE(Fires(&g, At(2e-3, 1.0, 0.6, 0.0, /*load_work=*/0.5)));
}

// Weight 2 N, largest overlap 0.05 m: 0.1 J of gain is the contacts' energy at rest.
TEST(EnergyGuard, AllowsTheEnergyOfTheContactsAtRest) {
  EnergyGuard g = Started(2.0, 1.0);
  EXPECT_FALSE(Fires(&g, At(0.0, 1.0, 0.0)));
  EXPECT_FALSE(Fires(&g, At(1e-3, 1.0, 0.149, 0.05)));
  // The allowance keeps the largest overlap so far, also when the last window's is smaller.
  EXPECT_FALSE(Fires(&g, At(2e-3, 1.0, 0.149, 0.0)));
  EXPECT_TRUE(Fires(&g, At(3e-3, 1.0, 0.151, 0.0)));
}

// Nothing moves: the floor 1e-4 x 1e-3 J = 1e-7 J alone sets the scale, threshold 5e-9 J.
TEST(EnergyGuard, TheFloorKeepsAStillStartFromFiringOnRoundOff) {
  EnergyGuard g = Started(1.0, 1e-3);
  EXPECT_FALSE(Fires(&g, At(0.0, 0.0, 0.0)));
  EXPECT_FALSE(Fires(&g, At(1e-3, 0.0, 4.9e-9)));
  EXPECT_TRUE(Fires(&g, At(2e-3, 0.0, 5.1e-9)));
  // Without a floor the same round-off would fire at once.
  EnergyGuard none = Started(1.0, 0.0);
  EXPECT_FALSE(Fires(&none, At(0.0, 0.0, 0.0)));
  EXPECT_TRUE(Fires(&none, At(1e-3, 0.0, 1e-15)));
}

TEST(EnergyGuard, ItsMessageNamesTheEnergiesTheImplementationAndTheScheme) {
  EnergyGuard g = Started(1.0, 1.0);
  g.Check(At(0.0, 1.0, 0.0), "modal", "serial-compliant");
  std::string msg;
  try {
    g.Check(At(7.6e-4, 1.0, 1.0), "modal", "serial-compliant");
  } catch (const std::runtime_error& e) {
    msg = e.what();
  }
  ASSERT_FALSE(msg.empty()) << "did not fire";
  EXPECT_NE(msg.find("energy guard: the coupled system gained 1.000e+00 J"), std::string::npos)
      << msg;
  EXPECT_NE(msg.find("by t = 0.000760 s"), std::string::npos) << msg;
  EXPECT_NE(msg.find("beam.implementation = \"modal\""), std::string::npos) << msg;
  EXPECT_NE(msg.find("coupling.scheme = \"serial-compliant\""), std::string::npos) << msg;
  EXPECT_NE(msg.find("coupling.energy_guard = false"), std::string::npos) << msg;
}

// Issue 15, item 7: the advice never suggests what the scene already uses.
TEST(EnergyGuard, ItsAdviceNeverSuggestsWhatTheSceneAlreadyUses) {
  const char* impls[] = {"galerkin-newmark", "generalized-alpha", "newmark-average", "modal",
                         "central-difference"};
  const char* schemes[] = {"serial", "parallel", "serial-compliant", "implicit"};
  for (const char* i : impls)
    for (const char* sc : schemes) {
      const std::string a = EnergyGuardAdvice(i, sc);
      SCOPED_TRACE(std::string(i) + " / " + sc + ": " + a);
      const std::string qi = std::string("\"") + i + "\"", qs = std::string("\"") + sc + "\"";
      // Named only to be kept, never as a suggestion.
      const bool keeps_impl = a.rfind("keep beam.implementation = " + qi, 0) == 0;
      const bool keeps_scheme = a.find("keep coupling.scheme = " + qs) != std::string::npos;
      EXPECT_TRUE(keeps_impl || a.find(qi) == std::string::npos);
      EXPECT_TRUE(keeps_scheme || a.find(qs) == std::string::npos);
      EXPECT_FALSE(a.empty());
    }
  EXPECT_EQ(EnergyGuardAdvice("galerkin-newmark", "serial"),
            "keep beam.implementation = \"galerkin-newmark\" and set coupling.scheme = "
            "\"serial-compliant\" (stiff contacts), or a smaller coupling.window");
  EXPECT_EQ(EnergyGuardAdvice("galerkin-newmark", "serial-compliant"),
            "try a smaller coupling.window or dem.dt");
  EXPECT_EQ(EnergyGuardAdvice("newmark-average", "implicit"),
            "set beam.implementation = \"galerkin-newmark\" or \"generalized-alpha\" "
            "(dissipative; keep coupling.scheme = \"implicit\"), or a smaller coupling.window");
}

}  // namespace
}  // namespace gleb::dem
