#pragma once
/// What every node shares: run-id checks with drop counting, logging, the record rule.
#include <chrono>
#include <cstdint>
#include <string>

#include "common/bus.hpp"
#include "common/scene.hpp"

namespace gleb {

inline constexpr const char* kVersion = "0.1.0";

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
  void Drop(const std::string& channel, const std::string& reason);
  int64_t count() const { return count_; }

 private:
  std::string node_;
  int64_t count_ = 0;
};

/// Checks a HEADER message: false (dropped and counted) if it is malformed or of another run;
/// throws if the coordinator runs another scene than this node loaded.
bool AcceptHeader(const BusMessage& m, const Scene& s, DropCounter* drops);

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
