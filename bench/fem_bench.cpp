// FEM implementations on the validation scenes (issue 4): error against the independent rigid
// point-mass solution and wall time per coupling step, in one process on memq://.
//   build/bench/fem_bench
//   build/bench/fem_bench --compare RUN.h5   (a validation_balanced run's deviation only, in %
//                                             of the reference's peak-to-peak: bench/coupling.sh)
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "common/scene.hpp"
#include "launch/inprocess.hpp"
#include "tests/reference/validation_compare.hpp"

using namespace gleb;

namespace {

std::string Variant(const std::string& name, const std::string& impl, bool explicit_cd) {
  std::string t = ReadTextFile(std::string(GLEB_SOURCE_DIR) + "/scenes/" + name + ".toml");
  auto rep = [&](const std::string& a, const std::string& b) {
    const size_t p = t.find(a);
    if (p != std::string::npos) t.replace(p, a.size(), b);
  };
  const std::string out =
      (std::filesystem::temp_directory_path() / ("fem_bench_" + name + "_" + impl + ".h5"))
          .string();
  rep("file = \"out/" + name + ".h5\"", "file = \"" + out + "\"");
  rep("implementation = \"galerkin-newmark\"", "implementation = \"" + impl + "\"");
  if (explicit_cd) {
    rep("scheme = \"serial-compliant\"", "scheme = \"serial\"");
    rep("window = 2e-5", "window = 5e-7");
    rep("dt = 2e-5", "dt = 5e-7");
    rep("duration = 1.0", "duration = 0.05");  // 1e5 explicit steps
  }
  const std::string p = out.substr(0, out.size() - 3) + ".toml";
  std::ofstream(p) << t;
  return p;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 3 && std::string(argv[1]) == "--compare") {
    const auto c = reference::CompareBalanced(argv[2], 5.4568e-3);
    std::printf("%s: deviation from the point-mass solution %.4g %% of its peak-to-peak\n", argv[2],
                100 * c.relative());
    return 0;
  }
  if (argc != 1) {
    std::fprintf(stderr, "usage: fem_bench [--compare RUN.h5]\n");
    return 2;
  }
  std::printf("FEM implementations, validation scenes (1 s, 50 elements), in-process memq\n");
  std::printf("%-20s %-10s %-10s %12s %14s %12s\n", "implementation", "disk", "window s",
              "error % p2p", "us/coupling", "wall s");
  const char* impls[] = {"galerkin-newmark", "newmark-average", "generalized-alpha", "modal",
                         "central-difference"};
  for (const char* impl : impls) {
    for (const char* scene : {"validation_balanced", "validation_soft"}) {
      const bool cd = std::string(impl) == "central-difference";
      const std::string path = Variant(scene, impl, cd);
      const Scene s = LoadScene(path);
      Bus bus("memq://");
      const auto t0 = std::chrono::steady_clock::now();
      std::fflush(stdout);
      const int rc = RunInProcess(&bus, s, false);
      const double wall =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const char* disk = std::string(scene) == "validation_soft" ? "soft" : "stiff";
      if (rc != 0) {
        std::printf("%-20s %-10s %-10.1e %12s %14.1f %12.2f\n", impl, disk, s.window, "failed",
                    1e6 * wall / s.num_steps, wall);
        continue;
      }
      const auto c = reference::CompareBalanced(s.output_file, 5.4568e-3);
      std::printf("%-20s %-10s %-10.1e %12.4f %14.1f %12.2f%s%s\n", impl, disk, s.window,
                  100 * c.relative(), 1e6 * wall / s.num_steps, wall, cd ? "  (0.05 s)" : "",
                  c.relative() > 1 ? "  UNSTABLE, not detected" : "");
    }
  }
  std::printf(
      "failed: the run stopped with a blow-up error (stiff contact with an explicit or\n"
      "non-L-stable scheme, docs/coupling.md). The soft disk's own contact compliance\n"
      "makes it differ from the rigid reference by ~0.8 %%.\n");
  return 0;
}
