// gleb_test_forger: an adversary on a run's bus, for tests/integration/cosim_test.cpp. For
// `seconds` (at most 10) it listens to every channel and, for each BEAM_STATE, CONTACT_LOAD or
// DEM_STATE it hears, sends (at most `max` in all, bounded):
//   - the datagram again, verbatim (a replay: a valid tag, an old step),
//   - the datagram with one payload byte changed (the tag no longer matches),
//   - the payload without its tag and with the step advanced by one (a well-formed message
//     of the next step, as a forger who can read the bus but lacks the key would send).
// With a fourth argument, the run's key file, it is an insider instead (a node with a bug, or
// someone who has the key): for every message it hears on the run's channels it sends, with a
// valid tag, the malformed variants of tests/faults/faults_test: the run id's string length
// -1 and 0, the length of the string after it -1 (HEADER, STATUS), the array size after it
// -1 and 2^31-1 (the state and load messages), a NaN where NaN is not allowed (the first value
// after that size), the message cut in half, and with 8 bytes too many.
// Only ever to the URL given (udpm with ttl=0 inside the test's own network namespace).
#include <openssl/evp.h>
#include <openssl/hmac.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <lcm/lcm-cpp.hpp>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  if (argc != 4 && argc != 5) {
    std::fprintf(stderr, "usage: gleb_test_forger URL SECONDS MAX [KEY_FILE]\n");
    return 2;
  }
  std::vector<uint8_t> key;
  if (argc == 5) {
    std::ifstream k(argv[4], std::ios::binary);
    key.assign(std::istreambuf_iterator<char>(k), std::istreambuf_iterator<char>());
    if (key.size() < 16) return 2;
  }
  const std::string url = argv[1];
  if (url.find("ttl=0") == std::string::npos) return 2;
  const double seconds = std::min(10.0, std::atof(argv[2]));
  const long max = std::min(100000L, std::atol(argv[3]));
  lcm::LCM lcm(url);
  if (!lcm.good()) return 1;
  struct Heard {
    std::string channel;
    std::vector<uint8_t> data;
  };
  std::vector<Heard> heard;
  lcm.subscribeFunction(
      ".*",
      +[](const lcm::ReceiveBuffer* b, const std::string& ch, std::vector<Heard>* h) {
        const auto ends = [&](const char* s) {
          const std::string e(s);
          return ch.size() > e.size() && ch.compare(ch.size() - e.size(), e.size(), e) == 0;
        };
        // The insider also mangles HEADER and STATUS (not STEP, BEAM_MODEL or CONTACTS, whose
        // field after the run id is not a size: a changed byte there is a well-formed message
        // with another meaning, which the key entitles its holder to send anyway).
        const bool insider = h->capacity() > 1000;
        if (h->size() < 64 && (ends("_BEAM_STATE") || ends("_CONTACT_LOAD") || ends("_DEM_STATE") ||
                               (insider && (ends("_HEADER") || ends("_STATUS")))))
          h->push_back(
              {ch, std::vector<uint8_t>(static_cast<const uint8_t*>(b->data),
                                        static_cast<const uint8_t*>(b->data) + b->data_size)});
      },
      &heard);
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  long sent = 0;
  // Spread over the whole time (about every 5 ms), so that the forgeries overlap the run.
  const long per_loop = std::max(3L, static_cast<long>(3.0 * max * 0.005 / (3.0 * seconds)) * 3);
  if (!key.empty()) heard.reserve(1001);  // (marks the insider for the handler above)
  // The insider's variants of a message (its tag removed), each tagged with the key.
  const auto tagged = [&](const std::string& ch, std::vector<uint8_t> m) {
    unsigned char tag[32];
    unsigned len = 0;
    std::vector<uint8_t> in(m);
    in.insert(in.end(), ch.begin(), ch.end());
    in.push_back(0);
    HMAC(EVP_sha256(), key.data(), static_cast<int>(key.size()), in.data(), in.size(), tag, &len);
    m.insert(m.end(), tag, tag + 32);
    return m;
  };
  const auto put32 = [](std::vector<uint8_t>* m, size_t at, uint32_t v) {
    if (at + 4 > m->size()) return false;
    for (int i = 0; i < 4; ++i) (*m)[at + i] = static_cast<uint8_t>(v >> (24 - 8 * i));
    return true;
  };
  const auto get32 = [](const std::vector<uint8_t>& m, size_t at) {
    uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v = (v << 8) | m[at + i];
    return v;
  };
  const auto variants = [&](const std::string& ch, const std::vector<uint8_t>& raw) {
    std::vector<std::vector<uint8_t>> out;
    if (raw.size() < 32 + 20) return out;
    const std::vector<uint8_t> m(raw.begin(), raw.end() - 32);
    const uint32_t L = get32(m, 16);  // the run id's length, its NUL included
    const size_t after = 20 + L;      // the field after the run id
    for (uint32_t v : {0xFFFFFFFFu, 0u}) {
      auto x = m;
      put32(&x, 16, v);
      out.push_back(x);
    }
    const bool strings = ch.size() > 7 && (ch.compare(ch.size() - 7, 7, "_HEADER") == 0 ||
                                           ch.compare(ch.size() - 7, 7, "_STATUS") == 0);
    if (after + 4 <= m.size()) {
      for (uint32_t v : strings ? std::vector<uint32_t>{0xFFFFFFFFu}
                                : std::vector<uint32_t>{0xFFFFFFFFu, 0x7FFFFFFFu}) {
        auto x = m;
        put32(&x, after, v);
        out.push_back(x);
      }
      if (!strings && after + 12 <= m.size()) {  // a NaN as the first array value
        auto x = m;
        const uint8_t nan[8] = {0x7F, 0xF8, 0, 0, 0, 0, 0, 1};
        std::memcpy(x.data() + after + 4, nan, 8);
        out.push_back(x);
      }
    }
    out.emplace_back(m.begin(), m.begin() + static_cast<long>(m.size() / 2));
    auto longer = m;
    longer.insert(longer.end(), 8, 0x55);
    out.push_back(longer);
    for (auto& x : out) x = tagged(ch, x);
    return out;
  };
  while (std::chrono::steady_clock::now() < end && sent < max) {
    lcm.handleTimeout(5);
    if (!key.empty()) {
      for (auto& m : heard)
        for (auto& v : variants(m.channel, m.data)) {
          if (sent >= max) break;
          lcm.publish(m.channel, v.data(), static_cast<unsigned>(v.size()));
          ++sent;
        }
      heard.clear();
      continue;
    }
    long this_loop = 0;
    for (auto& m : heard) {
      if (sent + 3 > max || this_loop + 3 > per_loop || m.data.size() < 8 + 8 + 32) continue;
      this_loop += 3;
      lcm.publish(m.channel, m.data.data(), static_cast<unsigned>(m.data.size()));  // replay
      auto changed = m.data;
      changed[changed.size() - 40] ^= 0x10;  // a payload byte before the tag
      lcm.publish(m.channel, changed.data(), static_cast<unsigned>(changed.size()));
      auto next = std::vector<uint8_t>(m.data.begin(), m.data.end() - 32);  // no tag
      for (int i = 15; i >= 8; --i)  // step (int64, big-endian, after the fingerprint) + 1
        if (++next[i] != 0) break;
      lcm.publish(m.channel, next.data(), static_cast<unsigned>(next.size()));
      sent += 3;
    }
    heard.clear();
  }
  std::printf("forger: sent %ld messages\n", sent);
  return 0;
}
