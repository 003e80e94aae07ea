// gleb_implicit: a scene of coupling.scheme = "implicit" in one process (launch/implicit.hpp).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "common/scene.hpp"
#include "common/stop_signal.hpp"
#include "launch/implicit.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "gleb_implicit: run a scene of coupling.scheme = \"implicit\" in one process "
      "(every window iterated to convergence; docs/coupling.md, \"Implicit windows\")"};
  std::string scene_path;
  bool quiet = false, overwrite = false;
  std::vector<std::string> overrides;
  app.add_option("scene", scene_path, "scene file (TOML)")->required();
  app.add_flag("--quiet", quiet, "no progress lines");
  app.add_flag("--overwrite", overwrite,
               "replace an existing output file (else the run is refused); the run writes "
               "to its .partial.h5 and renames it only at a normal end");
  app.add_option("--set", overrides,
                 "key=value override of the scene, validated like the file (repeatable), e.g. "
                 "--set coupling.scheme=implicit --set coupling.window=2e-5")
      ->allow_extra_args(false);
  CLI11_PARSE(app, argc, argv);
  try {
    const gleb::Scene s = gleb::LoadScene(scene_path, overrides);
    if (s.output && !overwrite && std::filesystem::exists(s.output_file)) {
      std::fprintf(stderr,
                   "[gleb_implicit] %s exists (a previous result): pass --overwrite to replace "
                   "it, or set output.file\n",
                   s.output_file.c_str());
      return 2;
    }
    gleb::InstallStopHandlers();
    const gleb::ImplicitStats st = gleb::RunImplicit(s, !quiet);
    std::fprintf(stderr,
                 "[gleb_implicit] %lld windows, %.2f iterations per window (most %d), largest "
                 "accepted residual %.2e%s%s\n",
                 static_cast<long long>(st.windows),
                 static_cast<double>(st.iterations) / static_cast<double>(st.windows),
                 st.most_iterations, st.worst_residual, s.output ? "; wrote " : "",
                 s.output ? s.output_file.c_str() : "");
    if (s.energy_guard)
      std::fprintf(stderr,
                   "[gleb_implicit] energy guard: largest gain %.3e of the largest kinetic energy "
                   "(at t = %g s; it fires above 5.000e-02)\n",
                   st.energy_worst, st.energy_worst_time);
    return 0;
  } catch (const gleb::SceneError& e) {
    std::fprintf(stderr, "[gleb_implicit] scene error: %s\n", e.what());
    return 2;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "[gleb_implicit] error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "[gleb_implicit] error: %s\n", e.what());
    return 1;
  }
}
