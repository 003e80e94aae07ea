// gleb_replay: an LCM log of a run (the logger's own output.lcm_log, or lcm-logger's) read back
// offline into the HDF5 file the live logger writes, through the same message handling.
#include <CLI/CLI.hpp>
#include <cstdio>

#include "common/scene.hpp"
#include "logger_node/logger.hpp"

int main(int argc, char** argv) {
  CLI::App app{"gleb_replay: LCM log of a run -> HDF5, offline"};
  std::string log, scene_path, out;
  app.add_option("log", log, "LCM log file")->required();
  app.add_option("--scene", scene_path, "the run's scene file")->required();
  app.add_option("--out", out, "HDF5 file to write (default: the scene's output.file)");
  CLI11_PARSE(app, argc, argv);
  try {
    gleb::Scene s = gleb::LoadScene(scene_path);
    if (!out.empty()) s.output_file = out;
    s.lcm_log.clear();
    const int rc = gleb::logger::ReplayLog(log, s);
    std::printf("gleb_replay: wrote %s%s\n", s.output_file.c_str(),
                rc ? " (the log ended before the run's STOP: incomplete)" : "");
    return rc;
  } catch (const gleb::SceneError& e) {
    std::fprintf(stderr, "gleb_replay: scene error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gleb_replay: %s\n", e.what());
    return 1;
  }
}
