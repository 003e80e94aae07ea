#pragma once
/// The thin main() every node shares: options, the bus, one clear error line.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <string>

#include "common/bus.hpp"
#include "common/scene.hpp"
#include "common/stop_signal.hpp"

namespace gleb {

inline constexpr const char* kDefaultUrl = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=8388608";

/// Parses --scene/--url, loads the scene, builds the bus, runs `run`; returns the exit code.
inline int NodeMain(const char* name, int argc, char** argv,
                    const std::function<int(Bus*, const Scene&)>& run) {
  CLI::App app{std::string(name) + ": a gleb node (see README.md)"};
  std::string scene_path, url = kDefaultUrl;
  app.add_option("--scene", scene_path, "scene file (TOML)")->required();
  app.add_option("--url", url, "LCM URL: udpm://...?ttl=0 or memq://");
  bool check = false;
  app.add_flag("--check", check, "validate the scene, print the nodes it needs, and exit");
  std::string key_file;
  app.add_option("--key-file", key_file,
                 "the run's key (>= 16 bytes; default: $GLEB_RUN_KEY_FILE): every message is "
                 "authenticated with HMAC-SHA256 under it, and messages without a valid tag "
                 "are dropped (the launcher draws a key per launch)");
  std::string run_id;
  app.add_option("--run-id", run_id,
                 "this launch's run id ([A-Za-z0-9]{1,20}; the launcher draws one at random "
                 "per launch, so that two runs of one scene never share channels); default: "
                 "from the scene");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    Scene s = LoadScene(scene_path);
    if (!run_id.empty()) s.run_id = CheckedRunId(run_id);
    if (check) {
      std::printf("scene %s: ok, run id %s, %lld steps\nnodes:%s%s%s\noutput: %s\n", s.path.c_str(),
                  s.run_id.c_str(), static_cast<long long>(s.num_steps),
                  s.needs_fem() ? " fem_node" : "", s.needs_dem() ? " dem_node" : "",
                  s.needs_logger() ? " logger_node" : "",
                  s.needs_logger() ? s.output_file.c_str() : "");
      return 0;
    }
    InstallStopHandlers();
    Bus bus(url);
    if (key_file.empty() && std::getenv("GLEB_RUN_KEY_FILE"))
      key_file = std::getenv("GLEB_RUN_KEY_FILE");
    if (!key_file.empty()) {
      const std::string k = ReadTextFile(key_file, "run key file");
      bus.SetKey(std::vector<uint8_t>(k.begin(), k.end()));
    }
    return run(&bus, s);
  } catch (const SceneError& e) {
    std::fprintf(stderr, "[%s] scene error: %s\n", name, e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "[%s] error: %s\n", name, e.what());
    return 1;
  }
}

}  // namespace gleb
