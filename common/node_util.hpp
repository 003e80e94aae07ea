#pragma once
/// What every node shares: run-id checks with drop counting, logging, the record rule.
#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <string>

#include "common/bus.hpp"
#include "common/scene.hpp"

namespace gleb {

inline constexpr const char* kVersion = "0.1.0";

/// The nodes on the bus run every coupling scheme but "implicit", whose windows are iterated
/// in one process (launch/implicit.hpp: the protocol carries no iterations). Throws SceneError
/// naming the program that runs it.
inline void RequireBusScheme(const Scene& s) {
  if (s.scheme.implicit_window)
    throw SceneError(s.path +
                     ": coupling.scheme = \"implicit\" runs in one process, not on the bus: "
                     "build/launch/gleb_implicit " +
                     s.path +
                     " (launch/run_scene.sh starts it so; docs/coupling.md, \"Implicit "
                     "windows\")");
}

/// The build's protocol: kVersion and the LCM fingerprints of every message type, e.g.
/// "0.1.0+3f2a..." (16 hex digits). Nodes of builds that differ in it cannot run together: the
/// coordinator's HEADER carries it (version) and every node's READY (protocol); a difference
/// is refused naming the node and its host (docs/multihost.md), as far as HEADER and STATUS
/// still decode (the multi-host launcher compares it before the start in any case).
std::string ProtocolId();

/// The host name this node reports (STATUS host, errors): SetHostName (--host), else the
/// machine's hostname.
const std::string& HostName();
void SetHostName(const std::string& name);

/// Channel names (namespaced by run id, see Channel()).
inline constexpr const char* kStep = "STEP";
inline constexpr const char* kHeader = "HEADER";
inline constexpr const char* kStatus = "STATUS";
inline constexpr const char* kBeamState = "BEAM_STATE";
inline constexpr const char* kBeamModel = "BEAM_MODEL";
inline constexpr const char* kContactLoad = "CONTACT_LOAD";
inline constexpr const char* kDemState = "DEM_STATE";
inline constexpr const char* kContacts = "CONTACTS";

/// Messages dropped by a node, counted, with the reason logged (first few, then every 1000th).
class DropCounter {
 public:
  explicit DropCounter(std::string node) : node_(std::move(node)) {}
  /// Counts one dropped message (logged for the first 5 and every 1000th).
  void Drop(const std::string& channel, const std::string& reason);
  int64_t count() const { return count_; }
  /// Counts by (channel without the run's prefix, kind of reason): the kind is the reason up
  /// to its first ':' with quoted parts left out ("malformed", "run id '...' is not this
  /// run's"). At most kMaxKinds pairs; later new ones count under ("*", "other").
  const std::map<std::pair<std::string, std::string>, int64_t>& by_kind() const { return kinds_; }
  /// "" if none, else e.g. "3 dropped: STATE malformed x 2, HEADER run id '...' is not ... x 1".
  std::string Summary() const;
  static constexpr size_t kMaxKinds = 64;

 private:
  std::string node_;
  int64_t count_ = 0;
  std::map<std::pair<std::string, std::string>, int64_t> kinds_;
};

/// Decodes a message of this run: nullopt, dropped and counted by `drops` with the reason
/// ("malformed", or the other run id), if the bytes do not decode as a T or carry another
/// run_id. `drops` may be null (nothing counted). T is any lcmtypes struct with a run_id.
template <class T>
std::optional<T> DecodeFor(const BusMessage& m, const std::string& run_id, DropCounter* drops) {
  T t;
  std::string why;
  if (!Decode(m, &t, &why)) {
    if (drops) drops->Drop(m.channel, "malformed: " + why);
    return std::nullopt;
  }
  if (t.run_id != run_id) {
    if (drops) drops->Drop(m.channel, "run id '" + t.run_id + "' is not this run's");
    return std::nullopt;
  }
  return t;
}

/// Checks a HEADER message: false (dropped and counted) if it is malformed or of another run;
/// throws if the coordinator runs another scene than this node loaded.
/// With check_hash = false a header of another scene is accepted (the logger replaying a run
/// under a scene that differs in its output settings).
bool AcceptHeader(const BusMessage& m, const Scene& s, DropCounter* drops, bool check_hash = true);

/// Publishes a node_status_t of this run on its STATUS channel.
void PublishStatus(Bus* bus, const Scene& s, const char* node, int8_t state, int64_t step,
                   const std::string& text, int64_t dropped);

/// Logs one line to stderr as "[node] text".
void Log(const std::string& node, const std::string& text);

/// The logger records the state at t_k when this is true (k = 0 .. num_steps).
inline bool IsRecordStep(const Scene& s, int64_t k) {
  return k == 0 || k == s.num_steps || (k % s.record_every) == 0 || s.IsSnapshotStep(k);
}

/// How long a node waits without any coordinator message before it decides the coordinator
/// has vanished and exits.
inline std::chrono::milliseconds HeartbeatTimeout(const Scene& s) {
  return std::chrono::milliseconds(static_cast<int64_t>(s.timeout_ms) * (s.max_tries + 4) + 2000);
}

}  // namespace gleb
