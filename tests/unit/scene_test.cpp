// Scenes are validated whole; errors name file, line, key, value and what is allowed.
#include "common/scene.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <span>
#include <sstream>
#include <string_view>
#include <utility>

#include "common/contact_keywords.hpp"

namespace gleb {
namespace {

std::string Replace(std::string s, const std::string& a, const std::string& b) {
  const size_t p = s.find(a);
  EXPECT_NE(p, std::string::npos) << a;
  return s.replace(p, a.size(), b);
}

// validation_balanced at one DEM step per window (the shipped scene runs 5: multi-rate).
const std::string kBase =
    Replace(ReadTextFile(std::string(GLEB_SOURCE_DIR) + "/scenes/validation_balanced.toml"),
            "window = 1e-4", "window = 2e-5");

/// The line number of the first line containing `needle` in text.
int LineOf(const std::string& text, const std::string& needle) {
  const size_t p = text.find(needle);
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + p, '\n'));
}

std::string ErrorOf(const std::string& text) {
  try {
    ParseScene(text, "bad.toml");
  } catch (const SceneError& e) {
    return e.what();
  }
  return "";
}

TEST(Scene, ShippedScenesAreValid) {
  for (const char* n :
       {"validation_balanced", "validation_standard", "validation_soft", "free_vibration"}) {
    const Scene s = LoadScene(std::string(GLEB_SOURCE_DIR) + "/scenes/" + n + ".toml");
    // 1 s of windows of 2e-5 s; validation_balanced's are 5 DEM steps (1e-4 s)
    EXPECT_EQ(s.num_steps, std::string(n) == "validation_balanced" ? 10000 : 50000) << n;
    EXPECT_TRUE(s.needs_dem());
  }
  const Scene s = ParseScene(kBase, "x.toml");
  EXPECT_EQ(s.substeps, 1);
  EXPECT_EQ(s.record_every, 10);
  EXPECT_EQ(s.beam.loads.size(), 1u);
  EXPECT_DOUBLE_EQ(s.beam.loads[0].envelope[1].second, 0.02465);
}

TEST(Scene, UnknownKeyNamesFileLineAndAllowedKeys) {
  const std::string t = Replace(kBase, "elements = 50", "elements = 50\nelemnts = 40");
  const std::string e = ErrorOf(t);
  EXPECT_NE(e.find("bad.toml:" + std::to_string(LineOf(t, "elemnts"))), std::string::npos) << e;
  EXPECT_NE(e.find("unknown key 'beam.elemnts'"), std::string::npos) << e;
  EXPECT_NE(e.find("elements"), std::string::npos) << e;
}

TEST(Scene, NegativeRadiusIsOutOfRange) {
  const std::string t = Replace(kBase, "radius = 0.02", "radius = -0.02");
  const std::string e = ErrorOf(t);
  EXPECT_NE(e.find("bad.toml:" + std::to_string(LineOf(t, "radius = -0.02"))), std::string::npos)
      << e;
  EXPECT_NE(e.find("dem.disks[0].radius"), std::string::npos) << e;
  EXPECT_NE(e.find("-0.02"), std::string::npos) << e;
  EXPECT_NE(e.find("> 0"), std::string::npos) << e;
}

TEST(Scene, DiskDeepInsideTheBeamIsRefused) {
  const std::string t = Replace(kBase, "rest_on_beam = true", "y = -0.001");
  const std::string e = ErrorOf(t);
  EXPECT_NE(e.find("dem.disks[0].y"), std::string::npos) << e;
  EXPECT_NE(e.find("more than its radius"), std::string::npos) << e;
}

TEST(Scene, WindowMustBeWholeNumberOfDemSteps) {
  std::string t = Replace(kBase, "dt = 2e-5", "dt = 3e-5");
  EXPECT_NE(ErrorOf(t).find("not a whole number of DEM steps"), std::string::npos) << ErrorOf(t);
  t = Replace(Replace(kBase, "dt = 2e-5", "dt = 1e-5"), "scheme = \"serial-compliant\"",
              "scheme = \"serial\"");
  EXPECT_EQ(ErrorOf(t), "");
  EXPECT_EQ(ParseScene(t, "x").substeps, 2);
  t = Replace(kBase, "dt = 2e-5", "dt = 1e-5");  // compliant: multi-rate windows too
  EXPECT_EQ(ErrorOf(t), "");
  EXPECT_EQ(ParseScene(t, "x").substeps, 2);
}

TEST(Scene, EnergyGuardIsOnByDefaultAndABoolean) {
  EXPECT_TRUE(ParseScene(kBase, "x").energy_guard);
  const std::string off = Replace(kBase, "max_tries = 8", "max_tries = 8\nenergy_guard = false");
  EXPECT_FALSE(ParseScene(off, "x").energy_guard);
  const std::string e = ErrorOf(Replace(kBase, "max_tries = 8", "max_tries = 8\nenergy_guard = 0"));
  EXPECT_NE(e.find("coupling.energy_guard"), std::string::npos) << e;
  EXPECT_NE(e.find("true or false"), std::string::npos) << e;
}

TEST(Scene, BadEnumListsAllowedValues) {
  const std::string e = ErrorOf(Replace(kBase, "integrator = \"gear5\"", "integrator = \"rk4\""));
  EXPECT_NE(e.find("\"rk4\" is not valid"), std::string::npos) << e;
  EXPECT_NE(e.find("\"gear5\", \"velocity-verlet\""), std::string::npos) << e;
}

TEST(Scene, ContactLawsAreTheSharedKeywordLists) {
  // dem.contact.normal / tangential / rolling accept exactly the keywords of
  // common/contact_keywords.hpp (the DEM's registry checks its type lists against the same
  // lists), default to the first of each, and an unknown one lists them all.
  const std::string base = Replace(kBase, "normal = \"hertz2d\"\n", "");
  const Scene d = ParseScene(base, "x.toml");
  EXPECT_EQ(d.dem.normal_law, kNormalKeywords[0].name);
  EXPECT_EQ(d.dem.tangential, kTangentialKeywords[0].name);
  EXPECT_EQ(d.dem.rolling, kRollingKeywords[0].name);
  const std::pair<const char*, std::span<const ContactKeyword>> families[] = {
      {"normal", kNormalKeywords},
      {"tangential", kTangentialKeywords},
      {"rolling", kRollingKeywords}};
  // A scene with `key = "value"` (and what the value needs) in its [dem.contact] table.
  const auto with = [&](const std::string& key, std::string_view value) {
    std::string t = "[dem.contact]\n";
    t.append(key).append(" = \"").append(value).append("\"\n");
    if (key == "normal" && value == "linear") t.append("contact_time = 1e-4\n");
    return Replace(base, "[dem.contact]\n", t);
  };
  for (const auto& [key, list] : families) {
    for (const ContactKeyword& k : list) {
      const Scene s = ParseScene(with(key, k.name), "x");
      const std::string& got = std::string(key) == "normal"       ? s.dem.normal_law
                               : std::string(key) == "tangential" ? s.dem.tangential
                                                                  : s.dem.rolling;
      EXPECT_EQ(got, k.name) << key;
    }
    const std::string e = ErrorOf(with(key, "hertz3d"));
    EXPECT_NE(e.find(std::string("dem.contact.").append(key)), std::string::npos) << e;
    EXPECT_NE(e.find("\"hertz3d\" is not valid"), std::string::npos) << e;
    for (const ContactKeyword& k : list)
      EXPECT_NE(e.find(std::string("\"").append(k.name).append("\"")), std::string::npos) << e;
  }
}

TEST(Scene, MissingKeyAndSyntaxErrorsNameTheLine) {
  std::string e = ErrorOf(Replace(kBase, "length = 0.1\n", ""));
  EXPECT_NE(e.find("missing key 'length'"), std::string::npos) << e;
  const std::string t = Replace(kBase, "elements = 50", "elements = = 50");
  e = ErrorOf(t);
  EXPECT_NE(e.find("bad.toml:" + std::to_string(LineOf(t, "elements = ="))), std::string::npos)
      << e;
  EXPECT_NE(e.find("TOML syntax"), std::string::npos) << e;
  EXPECT_THROW(LoadScene("/nonexistent/scene.toml"), SceneError);
}

TEST(Scene, HashIsStableAndSensitive) {
  EXPECT_EQ(HashText("abc"), HashText("abc"));
  EXPECT_NE(HashText("abc"), HashText("abd"));
  EXPECT_EQ(HashText("").size(), 16u);
}

TEST(Scene, TheCouplingSchemeIsParsedOnceIntoWhatEachSideNeeds) {
  const Scene compliant = ParseScene(kBase, "x.toml");  // serial-compliant
  EXPECT_EQ(compliant.scheme.kind, CouplingScheme::Kind::kSerialCompliant);
  EXPECT_STREQ(compliant.scheme.name, "serial-compliant");
  EXPECT_TRUE(compliant.scheme.fem_publishes_prediction);
  EXPECT_TRUE(compliant.scheme.compliant_contact);
  EXPECT_EQ(compliant.scheme.load_lag, 0);
  const std::string explicit_text =
      Replace(kBase, "scheme = \"serial-compliant\"", "scheme = SCHEME");
  const Scene serial = ParseScene(Replace(explicit_text, "SCHEME", "\"serial\""), "x.toml");
  EXPECT_EQ(serial.scheme.kind, CouplingScheme::Kind::kSerial);
  EXPECT_FALSE(serial.scheme.fem_publishes_prediction);
  EXPECT_FALSE(serial.scheme.compliant_contact);
  EXPECT_EQ(serial.scheme.load_lag, 0);
  const Scene parallel = ParseScene(Replace(explicit_text, "SCHEME", "\"parallel\""), "x.toml");
  EXPECT_EQ(parallel.scheme.kind, CouplingScheme::Kind::kParallel);
  EXPECT_FALSE(parallel.scheme.fem_publishes_prediction);
  EXPECT_FALSE(parallel.scheme.compliant_contact);
  EXPECT_EQ(parallel.scheme.load_lag, 1);
  EXPECT_FALSE(serial.scheme.implicit_window || parallel.scheme.implicit_window ||
               compliant.scheme.implicit_window);
  const Scene imp = ParseScene(Replace(explicit_text, "SCHEME", "\"implicit\""), "x.toml");
  EXPECT_EQ(imp.scheme.kind, CouplingScheme::Kind::kImplicit);
  EXPECT_TRUE(imp.scheme.implicit_window);
  EXPECT_FALSE(imp.scheme.fem_publishes_prediction);
  EXPECT_FALSE(imp.scheme.compliant_contact);
  // Without the key: serial.
  EXPECT_EQ(ParseScene(Replace(explicit_text, "scheme = SCHEME\n", ""), "x.toml").scheme,
            serial.scheme);
  for (const auto& c : CouplingSchemes()) EXPECT_EQ(FindCouplingScheme(c.name), &c);
  EXPECT_EQ(FindCouplingScheme("monolithic"), nullptr);
}

TEST(Scene, AnUnknownCouplingSchemeListsTheSchemes) {
  const std::string e =
      ErrorOf(Replace(kBase, "scheme = \"serial-compliant\"", "scheme = \"monolithic\""));
  EXPECT_NE(e.find("coupling.scheme"), std::string::npos) << e;
  EXPECT_NE(e.find("\"monolithic\" is not valid"), std::string::npos) << e;
  EXPECT_NE(e.find("\"serial\", \"parallel\", \"serial-compliant\", \"implicit\""),
            std::string::npos)
      << e;
}

TEST(Scene, TheImplicitSchemesKeysAreReadAndRefusedElsewhere) {
  const std::string imp = Replace(kBase, "scheme = \"serial-compliant\"",
                                  "scheme = \"implicit\"\nacceleration = \"aitken\"\n"
                                  "tolerance = 1e-5\nmax_iterations = 7\nreuse = 2");
  const Scene s = ParseScene(imp, "imp.toml");
  EXPECT_TRUE(s.scheme.implicit_window);
  EXPECT_EQ(s.implicit.acceleration, "aitken");
  EXPECT_EQ(s.implicit.tolerance, 1e-5);
  EXPECT_EQ(s.implicit.max_iterations, 7);
  EXPECT_EQ(s.implicit.reuse, 2);
  EXPECT_EQ(s.implicit.relaxation, 0.5);
  std::string e = ErrorOf(Replace(imp, "acceleration = \"aitken\"", "acceleration = \"broyden\""));
  EXPECT_NE(e.find("coupling.acceleration"), std::string::npos) << e;
  EXPECT_NE(e.find("\"iqn-ils\", \"aitken\", \"constant\""), std::string::npos) << e;
  e = ErrorOf(Replace(kBase, "scheme = \"serial-compliant\"",
                      "scheme = \"serial-compliant\"\ntolerance = 1e-5"));
  EXPECT_NE(e.find("key 'coupling.tolerance' applies only to coupling.scheme = \"implicit\" "
                   "(this scene's is \"serial-compliant\")"),
            std::string::npos)
      << e;
  e = ErrorOf(Replace(imp, "tolerance = 1e-5", "tolerance = 0.5"));
  EXPECT_NE(e.find("coupling.tolerance"), std::string::npos) << e;
}

TEST(Scene, ATimoshenkoBeamWithDisksIsRefusedByName) {
  const std::string t = Replace(kBase, "boundary = \"clamped-clamped\"",
                                "boundary = \"clamped-clamped\"\ntheory = \"timoshenko\"");
  const std::string e = ErrorOf(t);
  EXPECT_NE(e.find("beam.theory = \"timoshenko\""), std::string::npos) << e;
  EXPECT_NE(e.find("allowed with [dem]: \"euler-bernoulli\""), std::string::npos) << e;
  // Without disks a Timoshenko beam runs.
  const size_t dem = t.find("[dem]");
  EXPECT_EQ(ParseScene(t.substr(0, dem), "x.toml").beam.theory, "timoshenko");
}

// [dem.layer] packing = "list" (issue 16: a settled packing written out by
// scenes/size/generate.py): the disks as given, of the layer's one material; errors name the key.
std::string ListLayer(const std::string& x, const std::string& y, const std::string& r) {
  return "[run]\nname = \"l\"\nduration = 1e-4\n[coupling]\nscheme = \"serial\"\n"
         "window = 2e-6\n[output]\nenabled = false\n[beam]\nlength = 0.1\n"
         "thickness = 2.5e-4\ndepth = 2.5e-4\nelements = 10\ndensity = 8575.0\n"
         "youngs_modulus = 103e9\npoisson_ratio = 0.34\nboundary = \"clamped-clamped\"\n"
         "[dem]\nintegrator = \"velocity-verlet\"\ndt = 4e-7\n[dem.layer]\n"
         "packing = \"list\"\nthickness = 2.5e-4\ndensity = 2600.0\n"
         "youngs_modulus = 1e9\npoisson_ratio = 0.3\nx = " +
         x + "\ny = " + y + "\nradius = " + r + "\n";
}

TEST(Scene, AListLayerPlacesTheGivenDisksOfOneMaterial) {
  const Scene s =
      ParseScene(ListLayer("[0.01, 0.05]", "[1.25e-3, 1.9e-3]", "[1e-3, 6e-4]"), "l.toml");
  ASSERT_EQ(s.dem.disks.size(), 2u);
  EXPECT_EQ(s.dem.layer.count, 2);
  EXPECT_DOUBLE_EQ(s.dem.disks[1].x, 0.05);
  EXPECT_DOUBLE_EQ(s.dem.disks[1].y, 1.9e-3);
  EXPECT_DOUBLE_EQ(s.dem.disks[1].radius, 6e-4);
  EXPECT_DOUBLE_EQ(s.dem.disks[0].density, 2600.0);
  EXPECT_DOUBLE_EQ(s.dem.disks[0].thickness, 2.5e-4);
}

TEST(Scene, AListLayerRefusesMismatchedListsAndDisksOutsideNamingTheKey) {
  std::string e = ErrorOf(ListLayer("[0.01, 0.05]", "[1.25e-3]", "[1e-3, 6e-4]"));
  EXPECT_NE(e.find("dem.layer.y"), std::string::npos) << e;
  EXPECT_NE(e.find("has 1 values and x has 2"), std::string::npos) << e;
  e = ErrorOf(ListLayer("[0.01, 0.0995]", "[1.25e-3, 1.9e-3]", "[1e-3, 6e-4]"));
  EXPECT_NE(e.find("dem.layer.x"), std::string::npos) << e;
  EXPECT_NE(e.find("disk 1"), std::string::npos) << e;
  EXPECT_NE(e.find("side wall"), std::string::npos) << e;
  EXPECT_NE(e.find("[1] = 0.0995 m with radius 0.0006 m"), std::string::npos) << e;
  e = ErrorOf(ListLayer("[0.01, 0.05]", "[1.25e-3, 5e-4]", "[1e-3, 6e-4]"));
  EXPECT_NE(e.find("dem.layer.y"), std::string::npos) << e;
  EXPECT_NE(e.find("below the support at y = 0.000125 m"), std::string::npos) << e;
  e = ErrorOf(ListLayer("[0.01, 0.05]", "[1.25e-3, 1.9e-3]", "[1e-3, 0.0]"));
  EXPECT_NE(e.find("dem.layer.radius"), std::string::npos) << e;
  EXPECT_NE(e.find("[1] = 0"), std::string::npos) << e;
  e = ErrorOf(ListLayer("[0.01, \"a\"]", "[1.25e-3, 1.9e-3]", "[1e-3, 6e-4]"));
  EXPECT_NE(e.find("'dem.layer.x' [1] must be a number"), std::string::npos) << e;
}

}  // namespace
}  // namespace gleb
