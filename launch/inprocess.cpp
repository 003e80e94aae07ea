// gleb_inprocess: every node of a scene as a thread on one memq:// bus, in one process.
#include "launch/inprocess.hpp"

#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "common/main_util.hpp"
#include "common/stop_signal.hpp"

int main(int argc, char** argv) {
  CLI::App app{"gleb_inprocess: run a scene with all nodes as threads on memq://"};
  std::string scene_path;
  bool quiet = false;
  int spin_us = -1;
  std::vector<std::string> overrides;
  app.add_option("scene", scene_path, "scene file (TOML)")->required();
  app.add_option("--spin-us", spin_us,
                 "spin of every wait before it blocks, in microseconds (0: off; default: the "
                 "bus's, see common/bus.hpp)");
  app.add_flag("--quiet", quiet, "no progress lines");
  bool overwrite = false;
  app.add_flag("--overwrite", overwrite,
               "replace an existing output file (else the run is refused); the run writes "
               "to its .partial.h5 and renames it only at a normal end");
  app.add_option("--set", overrides,
                 "key=value override of the scene, validated like the file (repeatable), e.g. "
                 "--set coupling.window=1e-5 --set dem.integrator=velocity-verlet")
      ->allow_extra_args(false);
  std::string resume;
  app.add_option("--resume", resume,
                 "continue an interrupted run from its checkpoint before window STEP (or "
                 "'last'; output.checkpoint_interval, docs/checkpoint.md)");
  CLI11_PARSE(app, argc, argv);
  try {
    gleb::Scene s = gleb::LoadScene(scene_path, overrides);
    if (!resume.empty()) s.resume_step = gleb::ResumeStep(s, resume);
    gleb::CheckMemory(s);
    if (s.output && !overwrite && std::filesystem::exists(s.output_file)) {
      std::fprintf(stderr,
                   "[gleb_inprocess] %s exists (a previous result): pass --overwrite to replace "
                   "it, or set output.file\n",
                   s.output_file.c_str());
      return 2;
    }
    gleb::InstallStopHandlers();
    gleb::Bus bus("memq://");
    if (spin_us >= 0) bus.SetSpin(std::chrono::microseconds(spin_us));
    return gleb::RunInProcess(&bus, s, !quiet);
  } catch (const gleb::SceneError& e) {
    std::fprintf(stderr, "[gleb_inprocess] scene error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "[gleb_inprocess] error: %s\n", e.what());
    return 1;
  }
}
