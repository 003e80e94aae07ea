#include "common/node_util.hpp"

#include <unistd.h>

#include <cstdio>
#include <gleb/beam_model_t.hpp>
#include <gleb/beam_state_t.hpp>
#include <gleb/contact_load_t.hpp>
#include <gleb/contact_snapshot_t.hpp>
#include <gleb/dem_state_t.hpp>
#include <gleb/node_status_t.hpp>
#include <gleb/run_header_t.hpp>
#include <gleb/step_cmd_t.hpp>
#include <stdexcept>

namespace gleb {

namespace {
/// "GLEB_<run>_BEAM_STATE" -> "BEAM_STATE".
std::string ShortChannel(const std::string& c) {
  if (c.rfind("GLEB_", 0) != 0) return c;
  const size_t u = c.find('_', 5);
  return u == std::string::npos ? c : c.substr(u + 1);
}
/// The reason up to its first ':' (outside quotes), quoted parts as '...'.
std::string Kind(const std::string& r) {
  std::string k;
  bool quoted = false;
  for (char ch : r) {
    if (ch == '\'') {
      k += quoted ? "...'" : "'";
      quoted = !quoted;
      continue;
    }
    if (quoted) continue;
    if (ch == ':') break;
    k += ch;
  }
  return k;
}
}  // namespace

std::string DropCounter::Summary() const {
  if (count_ == 0) return "";
  std::string s = std::to_string(count_) + " dropped:";
  bool first = true;
  for (const auto& [key, n] : kinds_) {
    s += (first ? " " : ", ") + key.first + " " + key.second + " x " + std::to_string(n);
    first = false;
  }
  return s;
}

void DropCounter::Drop(const std::string& channel, const std::string& reason) {
  ++count_;
  std::pair<std::string, std::string> key{ShortChannel(channel), Kind(reason)};
  if (kinds_.size() >= kMaxKinds && !kinds_.count(key)) key = {"*", "other"};
  ++kinds_[key];
  if (count_ <= 5 || count_ % 1000 == 0)
    Log(node_, "dropped a message on " + channel + ": " + reason + " (" + std::to_string(count_) +
                   " dropped so far)");
}

std::string ProtocolId() {
  uint64_t h = 1469598103934665603ull;  // FNV-1a 64
  const auto mix = [&h](uint64_t v) {
    for (int i = 0; i < 8; ++i) {
      h ^= (v >> (8 * i)) & 0xff;
      h *= 1099511628211ull;
    }
  };
  for (const char* c = kVersion; *c; ++c) mix(static_cast<unsigned char>(*c));
  for (const int64_t f :
       {beam_model_t::getHash(), beam_state_t::getHash(), contact_load_t::getHash(),
        contact_snapshot_t::getHash(), dem_state_t::getHash(), node_status_t::getHash(),
        run_header_t::getHash(), step_cmd_t::getHash()})
    mix(static_cast<uint64_t>(f));
  char b[40];
  std::snprintf(b, sizeof b, "%s+%016llx", kVersion, static_cast<unsigned long long>(h));
  return b;
}

namespace {
std::string& HostNameSlot() {
  static std::string name;
  return name;
}
}  // namespace

const std::string& HostName() {
  std::string& n = HostNameSlot();
  if (n.empty()) {
    char b[256] = {};
    n = gethostname(b, sizeof b - 1) == 0 && b[0] ? b : "localhost";
  }
  return n;
}

void SetHostName(const std::string& name) { HostNameSlot() = name; }

bool AcceptHeader(const BusMessage& m, const Scene& s, DropCounter* drops, bool check_hash) {
  const auto h = DecodeFor<run_header_t>(m, s.run_id, drops);
  if (!h) return false;
  if (h->version != ProtocolId())
    throw std::runtime_error("the coordinator's build speaks protocol " + h->version +
                             ", this node's (on host " + HostName() + ") " + ProtocolId() +
                             ": run builds of one source on every host");
  if (check_hash && h->scene_hash != s.hash)
    throw std::runtime_error("the coordinator runs scene " + h->scene_hash + " (" + h->scene_path +
                             "), this node loaded " + s.hash);
  return true;
}

void PublishStatus(Bus* bus, const Scene& s, const char* node, int8_t state, int64_t step,
                   const std::string& text, int64_t dropped) {
  node_status_t st;
  st.run_id = s.run_id;
  st.node = node;
  st.step = step;
  st.state = state;
  st.scene_hash = s.hash;
  st.text = text;
  st.dropped = dropped;
  st.host = HostName();
  st.protocol = ProtocolId();
  bus->Publish(Channel(s.run_id, kStatus), st);
}

void Log(const std::string& node, const std::string& text) {
  std::fprintf(stderr, "[%s] %s\n", node.c_str(), text.c_str());
  std::fflush(stderr);
}

}  // namespace gleb
