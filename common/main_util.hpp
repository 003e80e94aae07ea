#pragma once
/// The thin main() every node shares: options, the bus, one clear error line.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <string>
#include <vector>

#include "common/bus.hpp"
#include "common/checkpoint.hpp"
#include "common/scene.hpp"
#include "common/stop_signal.hpp"

namespace gleb {

inline constexpr const char* kDefaultUrl = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=8388608";

/// The nodes a scene's run has (those that write checkpoints: all but the coordinator).
inline std::vector<std::string> RunNodes(const Scene& s) {
  std::vector<std::string> n;
  if (s.needs_fem()) n.push_back("fem_node");
  if (s.needs_dem()) n.push_back("dem_node");
  if (s.needs_logger()) n.push_back("logger_node");
  return n;
}

/// The boundary `arg` names ("last" or a step) with every node's checkpoint there; throws
/// SceneError saying what is missing.
inline int64_t ResumeStep(const Scene& s, const std::string& arg) {
  if (s.checkpoint_every <= 0)
    throw SceneError(s.path + ": --resume needs output.checkpoint_interval > 0 in the scene");
  const std::vector<std::string> nodes = RunNodes(s);
  if (arg == "last") {
    const int64_t k = ckpt::LastComplete(s, nodes);
    if (k < 0)
      throw SceneError("--resume last: no complete checkpoint in " + ckpt::Dir(s) +
                       " (every one of its nodes' files, of this scene)");
    return k;
  }
  int64_t k = -1;
  try {
    size_t used = 0;
    k = std::stoll(arg, &used);
    if (used != arg.size()) k = -1;
  } catch (const std::exception&) {
  }
  if (!ckpt::IsCheckpointStep(s, k))
    throw SceneError("--resume " + arg + ": not a checkpoint boundary of " + s.path +
                     " (multiples of " + std::to_string(s.checkpoint_every) +
                     " windows inside the run, or 'last')");
  for (const auto& n : nodes) ckpt::Reader r(s, k, n);  // throws naming the file
  return k;
}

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
  std::string resume;
  app.add_option("--resume", resume,
                 "continue the run from its checkpoint at the boundary before window STEP "
                 "(a number, or 'last': the last complete one; output.checkpoint_interval, "
                 "docs/checkpoint.md)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    Scene s = LoadScene(scene_path);
    if (!run_id.empty()) s.run_id = CheckedRunId(run_id);
    if (!resume.empty()) s.resume_step = ResumeStep(s, resume);
    if (check) {
      std::printf("scene %s: ok, run id %s, %lld steps\nnodes:%s%s%s\noutput: %s\n", s.path.c_str(),
                  s.run_id.c_str(), static_cast<long long>(s.num_steps),
                  s.needs_fem() ? " fem_node" : "", s.needs_dem() ? " dem_node" : "",
                  s.needs_logger() ? " logger_node" : "",
                  s.needs_logger() ? s.output_file.c_str() : "");
      if (s.resume_step > 0)
        std::printf("resume: %lld (t = %.9g s)\n", static_cast<long long>(s.resume_step),
                    s.time(s.resume_step));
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
