// libFuzzer target: every message type's decoding (common/wire.hpp, then LCM's decoder).
// The first byte picks the type, the rest is the datagram. Must never crash, throw or hang;
// whatever decodes must re-encode to the same bytes. Built by scripts/fuzz.sh (clang).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "common/bus.hpp"
#include "gleb/beam_model_t.hpp"
#include "gleb/beam_state_t.hpp"
#include "gleb/contact_load_t.hpp"
#include "gleb/contact_snapshot_t.hpp"
#include "gleb/dem_state_t.hpp"
#include "gleb/node_status_t.hpp"
#include "gleb/run_header_t.hpp"
#include "gleb/step_cmd_t.hpp"

namespace {
template <class T>
void One(const uint8_t* data, size_t size) {
  gleb::BusMessage m{"F", std::vector<uint8_t>(data, data + size)};
  T t;
  if (!gleb::Decode(m, &t)) return;
  std::vector<uint8_t> back(static_cast<size_t>(t.getEncodedSize()));
  t.encode(back.data(), 0, static_cast<int>(back.size()));
  if (back != m.data) std::abort();  // accepted, yet not what was sent
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const uint8_t* d = data + 1;
  const size_t n = size - 1;
  switch (data[0] % 8) {
    case 0:
      One<gleb::beam_model_t>(d, n);
      break;
    case 1:
      One<gleb::beam_state_t>(d, n);
      break;
    case 2:
      One<gleb::contact_load_t>(d, n);
      break;
    case 3:
      One<gleb::contact_snapshot_t>(d, n);
      break;
    case 4:
      One<gleb::dem_state_t>(d, n);
      break;
    case 5:
      One<gleb::node_status_t>(d, n);
      break;
    case 6:
      One<gleb::run_header_t>(d, n);
      break;
    default:
      One<gleb::step_cmd_t>(d, n);
      break;
  }
  return 0;
}
