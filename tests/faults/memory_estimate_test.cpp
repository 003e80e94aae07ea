// The memory estimate of --check (common/main_util.hpp, MemoryEstimate): at least the peak a
// real run takes (gleb_inprocess on 10 000 disks and on a 400-element beam, its max RSS from
// wait4), at most 3 times it, and a scene above the memory a run may use is refused naming
// the keys.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <string>

#include "common/main_util.hpp"

namespace gleb {
namespace {

const std::string kSrc = GLEB_SOURCE_DIR, kBuild = GLEB_BUILD_DIR;

/// Max RSS (bytes) of gleb_inprocess on the 159-disk layer with `overrides`.
double PeakOf(const std::vector<std::string>& overrides) {
  std::vector<std::string> args = {kBuild + "/launch/gleb_inprocess", "--quiet", "--overwrite"};
  for (const auto& o : overrides) args.insert(args.end(), {"--set", o});
  args.push_back(kSrc + "/scenes/layer_159.toml");
  const pid_t p = fork();
  if (p == 0) {
    std::vector<char*> av;
    for (auto& a : args) av.push_back(a.data());
    av.push_back(nullptr);
    if (!freopen("/dev/null", "w", stderr)) _exit(126);
    execv(av[0], av.data());
    _exit(127);
  }
  int st = 0;
  rusage ru{};
  EXPECT_EQ(wait4(p, &st, 0, &ru), p);
  EXPECT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 0);
  return 1024.0 * static_cast<double>(ru.ru_maxrss);
}

TEST(MemoryEstimate, BoundsTheMeasuredPeakWithinAFactorOfThree) {
  const std::string out =
      "output.file=\"" + ::testing::TempDir() + "mem_" + std::to_string(getpid()) + ".h5\"";
  for (const std::vector<std::string>& ov :
       {std::vector<std::string>{"dem.layer.count=10000"}, {"beam.elements=400"}}) {
    std::vector<std::string> all = ov;
    all.insert(all.end(), {"run.duration=2e-6", out});
    const Scene s = LoadScene(kSrc + "/scenes/layer_159.toml", all);
    const double peak = PeakOf(all), est = MemoryEstimate(s);
    std::printf("%s: estimate %.1f MB, measured peak %.1f MB\n", ov[0].c_str(), est / 1e6,
                peak / 1e6);
    EXPECT_GE(est, peak) << ov[0];
    EXPECT_LE(est, 3 * peak) << ov[0];
  }
}

TEST(MemoryEstimate, AboveTheLimitTheSceneIsRefusedNamingTheKeys) {
  const Scene s = LoadScene(kSrc + "/scenes/layer_159.toml", {"dem.layer.count=100000"});
  setenv("GLEB_MEMORY_LIMIT", "100e6", 1);
  std::string msg;
  try {
    CheckMemory(s);
  } catch (const SceneError& e) {
    msg = e.what();
  }
  setenv("GLEB_MEMORY_LIMIT", "1e12", 1);
  EXPECT_NO_THROW(CheckMemory(s));
  unsetenv("GLEB_MEMORY_LIMIT");
  // 30 MB + 1.3 kB x 100 000 disks + the beam's matrices: about 160 MB, in MB below 1 GB.
  EXPECT_NE(msg.find("needs about 1"), std::string::npos) << msg;
  EXPECT_NE(msg.find(" MB of memory (dem disks 100000, beam.elements 50"), std::string::npos)
      << msg;
  EXPECT_NE(msg.find("this machine has 100 MB"), std::string::npos) << msg;
}

}  // namespace
}  // namespace gleb
