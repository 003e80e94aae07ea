// gleb_test_forger: an adversary on a run's bus, for tests/integration/cosim_test.cpp. For
// `seconds` (at most 10) it listens to every channel and, for each BEAM_STATE, CONTACT_LOAD or
// DEM_STATE it hears, sends (at most `max` in all, bounded):
//   - the datagram again, verbatim (a replay: a valid tag, an old step),
//   - the datagram with one payload byte changed (the tag no longer matches),
//   - the payload without its tag and with the step advanced by one (a well-formed message
//     of the next step, as a forger who can read the bus but lacks the key would send).
// Only ever to the URL given (udpm with ttl=0 inside the test's own network namespace).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <lcm/lcm-cpp.hpp>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: gleb_test_forger URL SECONDS MAX\n");
    return 2;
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
        if (h->size() < 64 && (ends("_BEAM_STATE") || ends("_CONTACT_LOAD") || ends("_DEM_STATE")))
          h->push_back(
              {ch, std::vector<uint8_t>(static_cast<const uint8_t*>(b->data),
                                        static_cast<const uint8_t*>(b->data) + b->data_size)});
      },
      &heard);
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  long sent = 0;
  // Spread over the whole time (about every 5 ms), so that the forgeries overlap the run.
  const long per_loop = std::max(3L, static_cast<long>(3.0 * max * 0.005 / (3.0 * seconds)) * 3);
  while (std::chrono::steady_clock::now() < end && sent < max) {
    lcm.handleTimeout(5);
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
