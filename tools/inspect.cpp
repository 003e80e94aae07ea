// gleb_inspect: per-channel traffic of an LCM log file or of a live bus (a stand-in for lcm-spy,
// which does not start here): message count, rate, size min/mean/max, the gleb message type
// (from LCM's 8-byte fingerprint) and drops inferred from the step sequence.
//
// Every gleb message starts, after the fingerprint, with `int64_t step` (big-endian), the first
// field of every struct in lcmtypes/. Per channel the distinct steps are collected; the stride is
// the greatest common divisor of the gaps between consecutive distinct steps (1 for a step-by-step
// channel, the recording interval for DEM_STATE), unless --stride sets it; a drop is a multiple of
// the stride in [first step, last step] that never arrived. A message whose step was seen before
// on the channel is a repeat (a resend, see docs/protocol.md) and is counted apart. Channels with
// several senders (STATUS) or non-sequential steps (HEADER: always -1) give no meaningful drops.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cinttypes>
#include <cstdint>
#include <cstdio>
#include <lcm/lcm-cpp.hpp>
#include <map>
#include <numeric>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "gleb/beam_model_t.hpp"
#include "gleb/beam_state_t.hpp"
#include "gleb/contact_load_t.hpp"
#include "gleb/dem_state_t.hpp"
#include "gleb/node_status_t.hpp"
#include "gleb/run_header_t.hpp"
#include "gleb/step_cmd_t.hpp"
#if __has_include("gleb/contact_snapshot_t.hpp")
#include "gleb/contact_snapshot_t.hpp"
#define GLEB_HAVE_CONTACT_SNAPSHOT 1
#endif

namespace {

constexpr const char* kDropRule =
    "drops are inferred per channel from the big-endian int64 step that follows LCM's 8-byte "
    "fingerprint in every gleb message: missing = multiples of the stride (gcd of the gaps "
    "between distinct steps, or --stride) in [first, last] step that never arrived; repeats = "
    "messages whose step was already seen (resends), not drops; no_step = messages shorter than "
    "16 bytes; type ? = a fingerprint of no struct in this build's lcmtypes. Not meaningful for "
    "channels with several senders (STATUS) or a constant step "
    "(HEADER).";

struct ChannelStats {
  int64_t count = 0;
  int64_t bytes = 0;
  int64_t size_min = 0;
  int64_t size_max = 0;
  int64_t first_utime = 0;
  int64_t last_utime = 0;
  int64_t repeats = 0;
  int64_t no_step = 0;
  std::set<int64_t> steps;
  std::map<int64_t, int64_t> hashes;  // fingerprint -> messages
};

struct Summary {
  std::string channel;
  std::string type;
  int64_t count, size_min, size_max, repeats, no_step, missing, stride, distinct;
  int64_t first_step, last_step;
  double size_mean, rate;
};

class Collector {
 public:
  void Add(const std::string& channel, const uint8_t* data, int64_t n, int64_t utime) {
    ChannelStats& c = ch_[channel];
    if (c.count == 0) {
      c.size_min = c.size_max = n;
      c.first_utime = utime;
    }
    ++c.count;
    c.bytes += n;
    c.size_min = std::min(c.size_min, n);
    c.size_max = std::max(c.size_max, n);
    c.last_utime = utime;
    if (total_ == 0) first_utime_ = last_utime_ = utime;
    first_utime_ = std::min(first_utime_, utime);
    last_utime_ = std::max(last_utime_, utime);
    ++total_;
    if (n >= 8) ++c.hashes[BigEndian(data)];
    if (n < 16) {
      ++c.no_step;
      return;
    }
    if (!c.steps.insert(BigEndian(data + 8)).second) ++c.repeats;
  }

  /// Summaries sorted by channel name; `seconds` is the span the rates refer to.
  std::vector<Summary> Summarise(double seconds, int64_t forced_stride) const {
    std::vector<Summary> out;
    for (const auto& [name, c] : ch_) {  // std::map: sorted by name
      Summary s{};
      s.channel = name;
      s.type = TypeName(c.hashes);
      s.count = c.count;
      s.size_min = c.size_min;
      s.size_max = c.size_max;
      s.size_mean = static_cast<double>(c.bytes) / static_cast<double>(c.count);
      s.rate = seconds > 0 ? static_cast<double>(c.count) / seconds : 0.0;
      s.repeats = c.repeats;
      s.no_step = c.no_step;
      s.distinct = static_cast<int64_t>(c.steps.size());
      s.first_step = c.steps.empty() ? 0 : *c.steps.begin();
      s.last_step = c.steps.empty() ? 0 : *c.steps.rbegin();
      s.stride = forced_stride;
      if (s.stride <= 0) {
        int64_t g = 0, prev = s.first_step;
        for (int64_t v : c.steps) g = std::gcd(g, v - prev), prev = v;
        s.stride = g > 0 ? g : 1;
      }
      // Multiples of the stride (relative to the first step) in [first, last] not seen.
      int64_t expected = 0, seen_on_grid = 0;
      if (!c.steps.empty()) {
        expected = (s.last_step - s.first_step) / s.stride + 1;
        for (int64_t v : c.steps)
          if ((v - s.first_step) % s.stride == 0) ++seen_on_grid;
      }
      s.missing = expected - seen_on_grid;
      out.push_back(s);
    }
    return out;
  }

  int64_t total() const { return total_; }
  double LogSpanSeconds() const { return total_ > 1 ? (last_utime_ - first_utime_) * 1e-6 : 0.0; }

 private:
  static int64_t BigEndian(const uint8_t* p) {
    uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v = (v << 8) | p[i];
    return static_cast<int64_t>(v);
  }

  static std::string TypeName(const std::map<int64_t, int64_t>& hashes) {
    static const std::map<int64_t, std::string> known = {
        {gleb::beam_model_t::getHash(), "beam_model_t"},
        {gleb::beam_state_t::getHash(), "beam_state_t"},
        {gleb::contact_load_t::getHash(), "contact_load_t"},
        {gleb::dem_state_t::getHash(), "dem_state_t"},
        {gleb::node_status_t::getHash(), "node_status_t"},
        {gleb::run_header_t::getHash(), "run_header_t"},
        {gleb::step_cmd_t::getHash(), "step_cmd_t"},
#ifdef GLEB_HAVE_CONTACT_SNAPSHOT
        {gleb::contact_snapshot_t::getHash(), "contact_snapshot_t"},
#endif
    };
    if (hashes.empty()) return "?";
    if (hashes.size() > 1) return "mixed";
    auto it = known.find(hashes.begin()->first);
    return it == known.end() ? "?" : it->second;
  }

  std::map<std::string, ChannelStats> ch_;
  int64_t total_ = 0;
  int64_t first_utime_ = 0, last_utime_ = 0;
};

/// Only traffic that stays on this machine: memq://, or udpm:// with an explicit ttl=0 (the rule
/// gleb::Bus enforces).
void CheckUrl(const std::string& url) {
  if (url.rfind("memq://", 0) == 0) return;
  if (url.rfind("udpm://", 0) == 0) {
    const size_t q = url.find('?');
    if (q != std::string::npos) {
      std::string rest = url.substr(q + 1);
      size_t pos = 0;
      while (pos <= rest.size()) {
        size_t amp = rest.find('&', pos);
        if (amp == std::string::npos) amp = rest.size();
        if (rest.substr(pos, amp - pos) == "ttl=0") return;
        pos = amp + 1;
      }
    }
    throw std::runtime_error("bus URL '" + url +
                             "' is not allowed: udpm must carry ttl=0 (traffic stays on this "
                             "machine)");
  }
  throw std::runtime_error("bus URL '" + url + "' is not allowed: use memq:// or udpm://...?ttl=0");
}

void OnLive(const lcm::ReceiveBuffer* rbuf, const std::string& channel, Collector* col) {
  col->Add(channel, static_cast<const uint8_t*>(rbuf->data), rbuf->data_size, rbuf->recv_utime);
}

std::string JsonString(const std::string& s) {
  std::string o = "\"";
  for (unsigned char ch : s) {
    if (ch == '"' || ch == '\\') {
      o += '\\';
      o += static_cast<char>(ch);
    } else if (ch < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", ch);
      o += b;
    } else {
      o += static_cast<char>(ch);
    }
  }
  return o + "\"";
}

/// STATUS carries the steps of several nodes and HEADER a constant -1: their gaps are no drops.
bool DropsMeaningful(const Summary& s) {
  return s.type != "node_status_t" && s.type != "run_header_t";
}

void PrintTable(const std::string& source, int64_t total, double seconds, const char* span_kind,
                const std::vector<Summary>& rows) {
  std::printf("%s: %" PRId64 " messages on %zu channels over %.6f s (%s)\n", source.c_str(), total,
              rows.size(), seconds, span_kind);
  int w = 7;
  for (const Summary& s : rows) w = std::max(w, static_cast<int>(s.channel.size()));
  std::printf("%-*s %-15s %8s %10s %8s %10s %8s %12s %12s %6s %8s %8s\n", w, "channel", "type",
              "count", "rate/s", "min B", "mean B", "max B", "first step", "last step", "stride",
              "missing", "repeats");
  for (const Summary& s : rows) {
    std::string note;
    if (s.no_step > 0) note += " (" + std::to_string(s.no_step) + " without step)";
    if (!DropsMeaningful(s))
      note += " (steps of several senders or constant: drops not meaningful)";
    std::printf("%-*s %-15s %8" PRId64 " %10.2f %8" PRId64 " %10.1f %8" PRId64 " %12" PRId64
                " %12" PRId64 " %6" PRId64 " %8" PRId64 " %8" PRId64 "%s\n",
                w, s.channel.c_str(), s.type.c_str(), s.count, s.rate, s.size_min, s.size_mean,
                s.size_max, s.first_step, s.last_step, s.stride, s.missing, s.repeats,
                note.c_str());
  }
  std::printf("Note: %s\n", kDropRule);
}

void PrintJson(const std::string& source, const char* mode, int64_t total, double seconds,
               const std::vector<Summary>& rows) {
  std::printf("{\"source\":%s,\"mode\":\"%s\",\"messages\":%" PRId64
              ",\"seconds\":%.9g,\"drop_rule\":%s,\"channels\":[\n",
              JsonString(source).c_str(), mode, total, seconds, JsonString(kDropRule).c_str());
  for (size_t i = 0; i < rows.size(); ++i) {
    const Summary& s = rows[i];
    std::printf("{\"channel\":%s,\"type\":%s,\"count\":%" PRId64
                ",\"rate_hz\":%.9g,\"size_min\":%" PRId64
                ",\"size_mean\":%.9g,\"size_max\":%" PRId64 ",\"first_step\":%" PRId64
                ",\"last_step\":%" PRId64 ",\"distinct_steps\":%" PRId64 ",\"stride\":%" PRId64
                ",\"missing\":%" PRId64 ",\"repeats\":%" PRId64 ",\"no_step\":%" PRId64
                ",\"drops_meaningful\":%s}%s\n",
                JsonString(s.channel).c_str(), JsonString(s.type).c_str(), s.count, s.rate,
                s.size_min, s.size_mean, s.size_max, s.first_step, s.last_step, s.distinct,
                s.stride, s.missing, s.repeats, s.no_step, DropsMeaningful(s) ? "true" : "false",
                i + 1 < rows.size() ? "," : "");
  }
  std::printf("]}\n");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"gleb_inspect: per-channel counts, rates, sizes and step drops of LCM traffic"};
  std::string log, url;
  double seconds = 5;
  int64_t stride = 0;
  bool json = false;
  auto* log_opt = app.add_option("--log", log, "LCM log file to read (lcm-logger format)");
  auto* url_opt =
      app.add_option("--url", url, "listen live on this bus: memq:// or udpm://...?ttl=0");
  app.add_option("--seconds", seconds, "how long to listen live (s)")->check(CLI::PositiveNumber);
  app.add_option("--stride", stride,
                 "step stride for the drop count (default: gcd of the gaps per channel)")
      ->check(CLI::PositiveNumber);
  app.add_flag("--json", json, "print JSON instead of a table");
  log_opt->excludes(url_opt);
  CLI11_PARSE(app, argc, argv);
  if (log.empty() == url.empty()) {
    std::fprintf(stderr, "gleb_inspect: give either --log FILE or --url URL\n");
    return 2;
  }

  try {
    Collector col;
    std::string source;
    double span = 0;
    const char* mode;
    const char* span_kind;
    if (!log.empty()) {
      lcm::LogFile f(log, "r");
      if (!f.good()) throw std::runtime_error("cannot open LCM log '" + log + "'");
      while (const lcm::LogEvent* e = f.readNextEvent())
        col.Add(e->channel, static_cast<const uint8_t*>(e->data), e->datalen, e->timestamp);
      source = log;
      span = col.LogSpanSeconds();
      mode = "log";
      span_kind = "span of the log's event timestamps";
    } else {
      CheckUrl(url);
      lcm::LCM lcm(url);
      if (!lcm.good()) throw std::runtime_error("LCM could not start on '" + url + "'");
      lcm::Subscription* s = lcm.subscribeFunction(".*", &OnLive, &col);
      if (s == nullptr) throw std::runtime_error("LCM subscribe failed on '" + url + "'");
      s->setQueueCapacity(0);
      const auto t0 = std::chrono::steady_clock::now();
      const auto end = t0 + std::chrono::duration<double>(seconds);
      for (auto now = t0; now < end; now = std::chrono::steady_clock::now()) {
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - now);
        const int ms = static_cast<int>(std::clamp<int64_t>(left.count(), 1, 100));
        if (lcm.handleTimeout(ms) < 0) throw std::runtime_error("LCM failed while listening");
      }
      source = url;
      span = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      mode = "live";
      span_kind = "wall time listening";
    }
    const auto rows = col.Summarise(span, stride);
    if (json)
      PrintJson(source, mode, col.total(), span, rows);
    else
      PrintTable(source, col.total(), span, span_kind, rows);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gleb_inspect: %s\n", e.what());
    return 1;
  }
  return 0;
}
