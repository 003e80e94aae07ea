// gleb_inprocess: every node of a scene as a thread on one memq:// bus, in one process.
// The nodes are the same code as the separate processes and meet only on the bus, so the
// results are bitwise those of a multi-process run.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <thread>

#include "common/bus.hpp"
#include "common/scene.hpp"
#include "coordinator/coordinator.hpp"
#include "dem_node/node.hpp"
#include "fem_node/node.hpp"
#include "logger_node/logger.hpp"

int main(int argc, char** argv) {
  CLI::App app{"gleb_inprocess: run a scene with all nodes as threads on memq://"};
  std::string scene_path;
  bool quiet = false;
  app.add_option("scene", scene_path, "scene file (TOML)")->required();
  app.add_flag("--quiet", quiet, "no progress lines");
  CLI11_PARSE(app, argc, argv);
  try {
    const gleb::Scene s = gleb::LoadScene(scene_path);
    gleb::Bus bus("memq://");
    int rc_fem = 0, rc_dem = 0, rc_log = 0;
    std::thread fem([&] { rc_fem = gleb::fem::RunFemNode(&bus, s); });
    std::thread dem, log;
    if (s.needs_dem()) dem = std::thread([&] { rc_dem = gleb::dem::RunDemNode(&bus, s); });
    if (s.needs_logger()) log = std::thread([&] { rc_log = gleb::logger::RunLoggerNode(&bus, s); });
    gleb::CoordinatorOptions o;
    o.progress = !quiet;
    const int rc = gleb::RunCoordinator(&bus, s, o);
    fem.join();
    if (dem.joinable()) dem.join();
    if (log.joinable()) log.join();
    if (rc_fem) std::fprintf(stderr, "[gleb_inprocess] fem_node failed (%d)\n", rc_fem);
    if (rc_dem) std::fprintf(stderr, "[gleb_inprocess] dem_node failed (%d)\n", rc_dem);
    if (rc_log) std::fprintf(stderr, "[gleb_inprocess] logger_node failed (%d)\n", rc_log);
    return rc || rc_fem || rc_dem || rc_log ? 1 : 0;
  } catch (const gleb::SceneError& e) {
    std::fprintf(stderr, "[gleb_inprocess] scene error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "[gleb_inprocess] error: %s\n", e.what());
    return 1;
  }
}
