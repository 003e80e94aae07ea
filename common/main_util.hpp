#pragma once
/// The thin main() every node shares: options, the bus, one clear error line.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <string>
#include <vector>

#include "common/bus.hpp"
#include "common/checkpoint.hpp"
#include "common/node_util.hpp"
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

/// The memory a run of the scene takes on one machine, all its processes together, in bytes:
/// measured peaks (gleb_inprocess, max RSS) fitted by 30 MB + 1.3 kB per disk (the DEM's
/// arrays, the neighbour list, the DEM_STATE messages and the logger's copies: 21 MB for 159
/// disks, 33 MB for 10 000, 70 MB for 40 000) + 36 dense matrices of the beam's DOFs
/// (fem_node's M, C, K, factors and compliance, and the compliance in every BEAM_MODEL
/// message: 178 MB for 500 elements, 1.1 GB for 1000).
inline double MemoryEstimate(const Scene& s) {
  const double disks = s.needs_dem() ? static_cast<double>(s.dem.disks.size()) : 0.0;
  const double dof = s.needs_fem() ? 2.0 * (s.beam.elements + 1) : 0.0;
  return 30e6 + 1.3e3 * disks + 36.0 * 8.0 * dof * dof;
}

/// Throws SceneError when MemoryEstimate exceeds the machine's physical memory, naming the
/// keys that drive it.
/// The memory a run may use (bytes): the machine's physical memory, less where the cgroup
/// (/sys/fs/cgroup/memory.max) or $GLEB_MEMORY_LIMIT (bytes) says less.
inline double MemoryAvailable() {
  double have =
      static_cast<double>(sysconf(_SC_PHYS_PAGES)) * static_cast<double>(sysconf(_SC_PAGESIZE));
  const auto less = [&](const std::string& text) {
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (end != text.c_str() && v > 0 && (have <= 0 || v < have)) have = v;
  };
  if (FILE* f = std::fopen("/sys/fs/cgroup/memory.max", "r")) {
    char b[64] = {0};
    if (std::fgets(b, sizeof b, f)) less(b);  // "max": no limit
    std::fclose(f);
  }
  if (const char* e = std::getenv("GLEB_MEMORY_LIMIT")) less(e);
  return have;
}

inline void CheckMemory(const Scene& s) {
  const double need = MemoryEstimate(s), have = MemoryAvailable();
  if (have > 0 && need > have) {
    // In GB, or MB below 1 GB (a small limit read "0.0 GB").
    const auto size = [](double bytes) {
      char v[32];
      if (bytes >= 1e9)
        std::snprintf(v, sizeof v, "%.1f GB", bytes / 1e9);
      else
        std::snprintf(v, sizeof v, "%.0f MB", bytes / 1e6);
      return std::string(v);
    };
    char b[360];
    std::snprintf(b, sizeof b,
                  ": a run of this scene needs about %s of memory (dem disks %zu, "
                  "beam.elements %d: 1.3 kB per disk and 36 dense matrices of the beam's "
                  "degrees of freedom), this machine has %s (physical memory, its cgroup's "
                  "memory.max or $GLEB_MEMORY_LIMIT)",
                  size(need).c_str(), s.needs_dem() ? s.dem.disks.size() : size_t{0},
                  s.needs_fem() ? s.beam.elements : 0, size(have).c_str());
    throw SceneError(s.path + b);
  }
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
  std::string host;
  app.add_option("--host", host,
                 "the name this node gives its host in its STATUS and errors (default: the "
                 "hostname; the multi-host launcher passes the hosts file's name)");
  app.set_version_flag("--version", std::string("gleb ") + kVersion + " protocol " + ProtocolId());
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  if (!host.empty()) SetHostName(host);
  try {
    Scene s = LoadScene(scene_path);
    RequireBusScheme(s);
    if (!run_id.empty()) s.run_id = CheckedRunId(run_id);
    if (!resume.empty()) s.resume_step = ResumeStep(s, resume);
    CheckMemory(s);
    if (check) {
      if (app.count("--url")) Bus::Check(url);  // before anything is printed: one answer
      std::printf("scene %s: ok, run id %s, %lld steps\nnodes:%s%s%s\noutput: %s\n", s.path.c_str(),
                  s.run_id.c_str(), static_cast<long long>(s.num_steps),
                  s.needs_fem() ? " fem_node" : "", s.needs_dem() ? " dem_node" : "",
                  s.needs_logger() ? " logger_node" : "",
                  s.needs_logger() ? s.output_file.c_str() : "");
      std::printf("memory: about %.0f MB (all processes)\n", MemoryEstimate(s) / 1e6);
      // What the multi-host launcher compares between hosts (launch/run_scene.sh --hosts).
      std::printf("hash: %s\nprotocol: %s\nhost: %s\n", s.hash.c_str(), ProtocolId().c_str(),
                  HostName().c_str());
      if (app.count("--url")) std::printf("url: %s ok\n", url.c_str());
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
