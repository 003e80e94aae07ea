// A deterministic mutation fuzzer of the scene parser (issue 15, item 1): every shipped scene,
// mutated (lines deleted or repeated, numbers replaced by boundary values, strings emptied,
// bytes inserted, the text cut), must either parse or be refused with a SceneError: no other
// exception, no crash (ASan + UBSan in CI), no parse slower than a bound. Fixed seed and
// count; the inputs that once failed are kept below as named cases.
#include <gtest/gtest.h>

#include <cctype>
#include <chrono>
#include <filesystem>
#include <random>
#include <regex>
#include <string>
#include <vector>

#include "common/scene.hpp"

namespace gleb {
namespace {

namespace fs = std::filesystem;

std::vector<std::pair<std::string, std::string>> ShippedScenes() {
  std::vector<std::pair<std::string, std::string>> v;
  for (const char* dir : {"/scenes", "/scenes/paper"})
    for (const auto& e : fs::directory_iterator(std::string(GLEB_SOURCE_DIR) + dir))
      if (e.path().extension() == ".toml")
        v.emplace_back(e.path().string(), ReadTextFile(e.path().string()));
  std::sort(v.begin(), v.end());
  return v;
}

std::vector<std::string> Lines(const std::string& t) {
  std::vector<std::string> l;
  size_t a = 0;
  while (a <= t.size()) {
    size_t e = t.find('\n', a);
    if (e == std::string::npos) e = t.size();
    l.push_back(t.substr(a, e - a));
    a = e + 1;
  }
  return l;
}

std::string Join(const std::vector<std::string>& l) {
  std::string t;
  for (const auto& x : l) t += x + "\n";
  return t;
}

const char* kNumbers[] = {"nan",
                          "inf",
                          "-inf",
                          "-1",
                          "0",
                          "1e308",
                          "-1e308",
                          "1e-308",
                          "9223372036854775807",
                          "-9223372036854775808",
                          "1e6",
                          "100000",
                          "2147483648",
                          "0.5",
                          "1e-30",
                          "3e8"};

std::string Mutate(std::string t, std::mt19937_64& r) {
  static const std::regex number(R"(([-+]?[0-9]+\.?[0-9]*([eE][-+]?[0-9]+)?))");
  const int edits = 1 + static_cast<int>(r() % 3);
  for (int e = 0; e < edits; ++e) {
    auto l = Lines(t);
    const size_t i = r() % l.size();
    switch (r() % 7) {
      case 0:  // delete a line
        l.erase(l.begin() + static_cast<long>(i));
        t = Join(l);
        break;
      case 1:  // repeat a line (duplicate keys, tables)
        l.insert(l.begin() + static_cast<long>(i), l[i]);
        t = Join(l);
        break;
      case 2:
      case 3: {  // a number -> a boundary value
        std::smatch m;
        if (std::regex_search(l[i], m, number)) {
          l[i] = m.prefix().str() + kNumbers[r() % std::size(kNumbers)] + m.suffix().str();
          t = Join(l);
        }
        break;
      }
      case 4: {  // a string -> ""
        const size_t a = l[i].find('"'), b = a == std::string::npos ? a : l[i].find('"', a + 1);
        if (b != std::string::npos) l[i] = l[i].substr(0, a + 1) + l[i].substr(b);
        t = Join(l);
        break;
      }
      case 5: {  // bytes
        const size_t at = r() % (t.size() + 1);
        const char junk[] = {'[', ']', '=', '"', '\0', '\xff', '{', '\n', '#', '.'};
        t.insert(at, 1, junk[r() % std::size(junk)]);
        break;
      }
      default:  // cut
        t.resize(r() % (t.size() + 1));
    }
  }
  return t;
}

enum class Outcome { kParsed, kRefused };

/// Parses `text`: kParsed or kRefused (SceneError); any other exception fails the test.
Outcome Parse(const std::string& text, const std::string& what) {
  try {
    ParseScene(text, "fuzz.toml");
    return Outcome::kParsed;
  } catch (const SceneError& e) {
    // Every refusal names the file and the line, but for a missing table (nothing to point
    // at: it names the table).
    const std::string m = e.what();
    const size_t at = m.find("fuzz.toml:");
    const bool line = at != std::string::npos && at + 10 < m.size() &&
                      std::isdigit(static_cast<unsigned char>(m[at + 10]));
    if (!line && m.find(": missing table [") == std::string::npos)
      ADD_FAILURE() << what << ": a refusal without file:line: " << m;
    return Outcome::kRefused;
  } catch (const std::exception& e) {
    ADD_FAILURE() << what << ": not a SceneError: " << e.what() << "\n--- scene ---\n" << text;
  } catch (...) {
    ADD_FAILURE() << what << ": a non-standard exception\n--- scene ---\n" << text;
  }
  return Outcome::kRefused;
}

TEST(SceneFuzz, MutatedScenesParseOrAreRefusedWithASceneError) {
  const auto scenes = ShippedScenes();
  ASSERT_GE(scenes.size(), 20u);
  std::mt19937_64 r(20261222);
  int parsed = 0, refused = 0;
  const int n = 6000;  // ~1 s in Release, ~10 s under ASan
  for (int i = 0; i < n; ++i) {
    const auto& [path, text] = scenes[r() % scenes.size()];
    const std::string t = Mutate(text, r);
    const auto t0 = std::chrono::steady_clock::now();
    (Parse(t, "input " + std::to_string(i) + " from " + path) == Outcome::kParsed ? parsed
                                                                                  : refused)++;
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ASSERT_LT(s, 5.0) << "input " << i << " from " << path << " took " << s << " s to parse:\n"
                      << t;
    if (HasFailure()) break;
  }
  std::printf("%d mutated scenes: %d parsed, %d refused\n", n, parsed, refused);
  EXPECT_GT(parsed, 0);  // the fuzzer reaches both outcomes
  EXPECT_GT(refused, 0);
}

}  // namespace
}  // namespace gleb

namespace gleb {
namespace {

// Issue 15, item 5: what used to pass the check and then crash or mislead at run time is
// refused by the parser, naming file:line, the key and what is allowed.
TEST(SceneRefusals, WhatWouldFailAtRunTimeFailsAtTheCheck) {
  const std::string path = std::string(GLEB_SOURCE_DIR) + "/scenes/validation_balanced.toml";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"beam.elements=1", "allowed 2 ... 2000"},
      {"beam.elements=100000", "allowed 2 ... 2000"},
      {"output.file=\"\"", "must name a file"},
      {"run.duration=1e6", "hours of wall time"},
      {"beam.youngs_modulus=5e-13", "allowed >= 1000 and <= 1e+13 Pa"},
      {"output.snapshot_times=[nan]", "holds nan s"},
      {"output.snapshot_times=[inf]", "holds inf s"},
      {"dem.disks.0.vx=3e8", "allowed >= -1000 and <= 1000 m/s"},
      {"dem.disks.0.omega=1e300", "rad/s"},
      {"dem.disks.0.y=1e300", "with rest_on_beam = true"},  // this scene rests it on the beam
  };
  for (const auto& [o, want] : cases) {
    try {
      LoadScene(path, {o});
      ADD_FAILURE() << o << " was accepted";
    } catch (const SceneError& e) {
      EXPECT_NE(std::string(e.what()).find(want), std::string::npos) << o << ": " << e.what();
    }
  }
  {  // A disk placed by y far above the walls.
    const std::string soft = std::string(GLEB_SOURCE_DIR) + "/scenes/validation_soft.toml";
    try {
      LoadScene(soft, {"dem.disks.0.rest_on_beam=false", "dem.disks.0.y=1e300"});
      ADD_FAILURE() << "y = 1e300 was accepted";
    } catch (const SceneError& e) {
      EXPECT_NE(std::string(e.what()).find("out of range"), std::string::npos) << e.what();
    }
  }
  {  // A layer whose state would not fit in one LCM message (48 B per disk, 2^28 B at most).
    const std::string layer = std::string(GLEB_SOURCE_DIR) + "/scenes/layer_159.toml";
    try {
      LoadScene(layer, {"dem.layer.count=6000000"});
      ADD_FAILURE() << "6e6 disks were accepted";
    } catch (const SceneError& e) {
      EXPECT_NE(std::string(e.what()).find("allowed 1 ... 5000000"), std::string::npos) << e.what();
    }
  }
  // The envelope's times and amplitudes must be finite (they were compared, never checked).
  std::string t = ReadTextFile(path);
  const size_t at = t.find("[[beam.loads]]");
  ASSERT_NE(at, std::string::npos);
  const size_t env = t.find("envelope", at);
  if (env != std::string::npos) {
    const size_t eol = t.find('\n', env);
    t.replace(env, eol - env, "envelope = [[0.0, 1.0], [nan, 2.0]]");
    EXPECT_THROW(ParseScene(t, "env.toml"), SceneError);
  }
  // A scene text the logger could not store (an HDF5 attribute holds at most 64 KiB).
  std::string big = ReadTextFile(path) + "\n#" + std::string(70000, 'x') + "\n";
  try {
    ParseScene(big, "big.toml");
    ADD_FAILURE() << "a 70 kB scene was accepted";
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("at most 64000 bytes"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace gleb
