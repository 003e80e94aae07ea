// The wire check (common/wire.hpp) and Decode over it: no datagram makes a decoder throw,
// allocate without bound or crash (issue 15, item 1).
// - Every valid encoding of every message type passes, with random sizes: the layouts read
//   from lcmtypes/*.lcm match LCM's generated code field for field (a layout off by one field
//   or one type size leaves bytes over or short, and fails).
// - The malformed cases an adversary sent (string length -1 or 0, array sizes -1 and 2^31-1,
//   NaN, truncation, trailing bytes) are refused with a reason, and Decode returns false.
// - A deterministic mutation fuzzer (bit flips, int32 overwrites with boundary values,
//   truncation, extension, splices; a fixed seed and count) on every type: Decode never throws,
//   and whatever it accepts re-encodes to the same bytes. Under ASan + UBSan in CI.
#include "common/wire.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "common/bus.hpp"
#include "gleb/beam_model_t.hpp"
#include "gleb/beam_state_t.hpp"
#include "gleb/contact_load_t.hpp"
#include "gleb/contact_snapshot_t.hpp"
#include "gleb/dem_state_t.hpp"
#include "gleb/node_status_t.hpp"
#include "gleb/run_header_t.hpp"
#include "gleb/step_cmd_t.hpp"

namespace gleb {
namespace {

using Rng = std::mt19937_64;

double Num(Rng& r) { return std::uniform_real_distribution<double>(-1e3, 1e3)(r); }
std::string Str(Rng& r) {
  std::string s(std::uniform_int_distribution<int>(0, 12)(r), 'a');
  for (char& c : s) c = static_cast<char>('a' + r() % 26);
  return s;
}
std::vector<double> Vec(Rng& r, int n) {
  std::vector<double> v(n);
  for (double& x : v) x = Num(r);
  return v;
}

// One random valid message of each type.
beam_state_t Make(Rng& r, beam_state_t*) {
  beam_state_t m;
  m.step = static_cast<int64_t>(r() % 1000);
  m.run_id = Str(r);
  m.num_nodes = static_cast<int32_t>(r() % 6);
  m.w = Vec(r, m.num_nodes), m.theta = Vec(r, m.num_nodes);
  m.w_dot = Vec(r, m.num_nodes), m.theta_dot = Vec(r, m.num_nodes);
  m.kinetic_energy = Num(r), m.potential_energy = Num(r), m.load_work = Num(r);
  m.num_pred = static_cast<int32_t>(r() % 2) * m.num_nodes;
  m.w_free = Vec(r, m.num_pred), m.theta_free = Vec(r, m.num_pred);
  m.w_dot_free = Vec(r, m.num_pred), m.theta_dot_free = Vec(r, m.num_pred);
  return m;
}
beam_model_t Make(Rng& r, beam_model_t*) {
  beam_model_t m;
  m.step = 0;
  m.run_id = Str(r);
  m.implementation = Str(r);
  m.interpolation = Str(r);
  m.num_nodes = static_cast<int32_t>(r() % 5);
  m.x = Vec(r, m.num_nodes);
  m.half_thickness = Num(r);
  m.num_dof = static_cast<int32_t>(r() % 4);
  m.compliance.assign(m.num_dof, Vec(r, m.num_dof));
  m.velocity_factor = Num(r);
  return m;
}
contact_load_t Make(Rng& r, contact_load_t*) {
  contact_load_t m;
  m.step = static_cast<int64_t>(r() % 1000);
  m.run_id = Str(r);
  m.num_nodes = static_cast<int32_t>(r() % 6);
  m.force = Vec(r, m.num_nodes), m.moment = Vec(r, m.num_nodes);
  m.num_beam_contacts = static_cast<int32_t>(r() % 9);
  return m;
}
contact_snapshot_t Make(Rng& r, contact_snapshot_t*) {
  contact_snapshot_t m;
  m.step = 3;
  m.run_id = Str(r);
  m.num_contacts = static_cast<int32_t>(r() % 5);
  for (int i = 0; i < m.num_contacts; ++i)
    m.body_a.push_back(i), m.body_b.push_back(static_cast<int32_t>(i) - 4);
  m.x = Vec(r, m.num_contacts), m.y = Vec(r, m.num_contacts);
  m.fn = Vec(r, m.num_contacts), m.ft = Vec(r, m.num_contacts);
  return m;
}
dem_state_t Make(Rng& r, dem_state_t*) {
  dem_state_t m;
  m.step = 7;
  m.run_id = Str(r);
  m.num_disks = static_cast<int32_t>(r() % 5);
  m.x = Vec(r, m.num_disks), m.y = Vec(r, m.num_disks), m.phi = Vec(r, m.num_disks);
  m.vx = Vec(r, m.num_disks), m.vy = Vec(r, m.num_disks), m.omega = Vec(r, m.num_disks);
  m.max_overlap = Num(r);
  m.num_beam_contacts = 2;
  for (int i = 0; i < 7; ++i) m.reactions[i] = Num(r), m.impulses[i] = Num(r);
  m.num_events = static_cast<int32_t>(r() % 4);
  m.event_time = Vec(r, m.num_events);
  m.event_kind.assign(m.num_events, 1);
  m.event_disk.assign(m.num_events, 0);
  return m;
}
node_status_t Make(Rng& r, node_status_t*) {
  node_status_t m;
  m.step = -1;
  m.run_id = Str(r);
  m.node = Str(r);
  m.state = node_status_t::READY;
  m.scene_hash = Str(r);
  m.text = Str(r);
  m.dropped = 0;
  return m;
}
run_header_t Make(Rng& r, run_header_t*) {
  run_header_t m;
  m.step = -1;
  m.run_id = Str(r);
  m.scene_path = Str(r);
  m.scene_hash = Str(r);
  m.scene_text = Str(r);
  m.version = Str(r);
  m.window = 1e-6;
  m.num_steps = 100;
  m.substeps = 1;
  return m;
}
step_cmd_t Make(Rng& r, step_cmd_t*) {
  step_cmd_t m;
  m.step = static_cast<int64_t>(r() % 100);
  m.horizon = m.step + 3;
  m.run_id = Str(r);
  m.action = step_cmd_t::ACTION_STEP;
  m.attempt = 0;
  m.record = 1;
  m.ok = 1;
  m.reason = Str(r);
  return m;
}

template <class T>
std::vector<uint8_t> Encode(const T& m) {
  std::vector<uint8_t> b(m.getEncodedSize());
  EXPECT_EQ(m.encode(b.data(), 0, static_cast<int>(b.size())), static_cast<int>(b.size()));
  return b;
}

template <class T>
std::string CheckBytes(const std::vector<uint8_t>& b) {
  return wire::Check(T::getTypeName(), T::getHash(), b.data(), b.size());
}

/// Byte offset of field `name` in the encoding of `m` (walking the layout like the check).
template <class T>
size_t Offset(const T& m, const std::string& name) {
  // Encode the message truncated after each field to find where `name` starts: simpler to
  // walk the layout with the actual bytes.
  const auto b = Encode(m);
  size_t pos = 8;
  std::map<std::string, int64_t> ints;
  for (const auto& f : wire::Layout(T::getTypeName())) {
    if (f.name == name) return pos;
    int64_t count = 1;
    for (const auto& d : f.dims) count *= std::isdigit(d[0]) ? std::stoll(d) : ints.at(d);
    if (f.type == "string") {
      for (int64_t k = 0; k < count; ++k) {
        int32_t len = 0;
        for (int i = 0; i < 4; ++i) len = (len << 8) | b[pos + i];
        pos += 4 + static_cast<size_t>(len);
      }
      continue;
    }
    const int es = f.type == "int8_t" || f.type == "boolean" || f.type == "byte" ? 1
                   : f.type == "int16_t"                                         ? 2
                   : f.type == "int32_t" || f.type == "float"                    ? 4
                                                                                 : 8;
    if (f.dims.empty() && es == 4) {
      int32_t v = 0;
      for (int i = 0; i < 4; ++i) v = (v << 8) | b[pos + i];
      ints[f.name] = v;
    }
    pos += static_cast<size_t>(count * es);
  }
  ADD_FAILURE() << "no field " << name;
  return 0;
}

void PutInt32(std::vector<uint8_t>* b, size_t at, int32_t v) {
  for (int i = 0; i < 4; ++i) (*b)[at + i] = static_cast<uint8_t>(uint32_t(v) >> (24 - 8 * i));
}

template <class T>
class Wire : public ::testing::Test {};
using Types = ::testing::Types<beam_state_t, beam_model_t, contact_load_t, contact_snapshot_t,
                               dem_state_t, node_status_t, run_header_t, step_cmd_t>;
TYPED_TEST_SUITE(Wire, Types);

TYPED_TEST(Wire, EveryValidEncodingPasses) {
  Rng r(12345);
  for (int i = 0; i < 200; ++i) {
    const auto m = Make(r, static_cast<TypeParam*>(nullptr));
    const auto b = Encode(m);
    ASSERT_EQ(CheckBytes<TypeParam>(b), "") << i;
    TypeParam back;
    ASSERT_TRUE(Decode(BusMessage{"c", b}, &back));
  }
}

TYPED_TEST(Wire, RefusesTruncatedLongAndForeignDatagrams) {
  Rng r(7);
  const auto b = Encode(Make(r, static_cast<TypeParam*>(nullptr)));
  for (size_t n = 0; n < b.size(); ++n) {
    const std::vector<uint8_t> cut(b.begin(), b.begin() + static_cast<long>(n));
    EXPECT_NE(CheckBytes<TypeParam>(cut), "") << "truncated to " << n;
  }
  auto longer = b;
  longer.push_back(0);
  EXPECT_NE(CheckBytes<TypeParam>(longer).find("bytes after the last field"), std::string::npos);
  auto foreign = b;
  foreign[3] ^= 1;
  EXPECT_NE(CheckBytes<TypeParam>(foreign).find("fingerprint"), std::string::npos);
}

TYPED_TEST(Wire, MutatedDatagramsNeverThrowAndWhatPassesRoundTrips) {
  Rng r(20261222);
  const int32_t edge[] = {-1,
                          0,
                          1,
                          2,
                          7,
                          255,
                          65536,
                          std::numeric_limits<int32_t>::max(),
                          std::numeric_limits<int32_t>::min()};
  int accepted = 0;
  const int n = 4000;  // per type; about 0.1 s under ASan
  for (int i = 0; i < n; ++i) {
    auto b = Encode(Make(r, static_cast<TypeParam*>(nullptr)));
    const int edits = 1 + static_cast<int>(r() % 3);
    for (int e = 0; e < edits && !b.empty(); ++e) {
      const size_t at = r() % b.size();
      switch (r() % 6) {
        case 0:  // bit flip (after the fingerprint, mostly)
          b[std::max<size_t>(at, 8) % b.size()] ^= static_cast<uint8_t>(1u << (r() % 8));
          break;
        case 1:  // an int32 with a boundary value
          if (at + 4 <= b.size())
            PutInt32(&b, std::max<size_t>(at, 8) % (b.size() - 3), edge[r() % 9]);
          break;
        case 2:  // truncate
          b.resize(at);
          break;
        case 3:  // extend
          b.insert(b.begin() + static_cast<long>(at), 1 + r() % 16, static_cast<uint8_t>(r()));
          break;
        case 4:  // a random byte
          b[std::max<size_t>(at, 8) % b.size()] = static_cast<uint8_t>(r());
          break;
        default: {  // NaN / inf in 8 bytes
          const double bad[] = {std::nan(""), HUGE_VAL, -HUGE_VAL};
          uint64_t bits;
          std::memcpy(&bits, &bad[r() % 3], 8);
          if (at + 8 <= b.size())
            for (int k = 0; k < 8; ++k) b[at + k] = static_cast<uint8_t>(bits >> (56 - 8 * k));
        }
      }
    }
    TypeParam m;
    bool ok = false;
    ASSERT_NO_THROW(ok = Decode(BusMessage{"c", b}, &m)) << "input " << i;
    if (!ok) continue;
    ++accepted;
    ASSERT_EQ(Encode(m), b) << "input " << i << ": accepted but does not re-encode";
  }
  // The fuzzer reaches both outcomes (a test of the fuzzer itself).
  EXPECT_GT(accepted, 0);
  EXPECT_LT(accepted, n);
}

// The adversarial cases of issue 15, each by name.
TEST(WireCases, StringLengthsMinusOneAndZeroAreRefused) {
  Rng r(1);
  node_status_t st = Make(r, static_cast<node_status_t*>(nullptr));
  st.run_id = "abc";
  for (int32_t len : {-1, 0, 1 << 30}) {
    auto b = Encode(st);
    PutInt32(&b, Offset(st, "run_id"), len);
    const std::string why = CheckBytes<node_status_t>(b);
    EXPECT_NE(why.find("string 'run_id' has length " + std::to_string(len)), std::string::npos)
        << why;
    node_status_t out;
    EXPECT_FALSE(Decode(BusMessage{"c", b}, &out));
  }
  auto b = Encode(st);
  b[Offset(st, "run_id") + 4 + 3] = 'x';  // the NUL of "abc"
  EXPECT_NE(CheckBytes<node_status_t>(b).find("does not end in NUL"), std::string::npos);
}

TEST(WireCases, ArraySizesMinusOneAndHugeAreRefusedWithoutAllocating) {
  Rng r(2);
  const auto bs = Make(r, static_cast<beam_state_t*>(nullptr));
  for (int32_t n : {-1, std::numeric_limits<int32_t>::max(), 1000}) {
    auto b = Encode(bs);
    PutInt32(&b, Offset(bs, "num_nodes"), n);
    const std::string why = CheckBytes<beam_state_t>(b);
    EXPECT_NE(why.find("num_nodes"), std::string::npos) << why;
    const auto t0 = std::chrono::steady_clock::now();
    beam_state_t out;
    EXPECT_FALSE(Decode(BusMessage{"c", b}, &out));
    EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(100));
  }
  const auto ds = Make(r, static_cast<dem_state_t*>(nullptr));
  for (const char* f : {"num_disks", "num_events"}) {
    auto b = Encode(ds);
    PutInt32(&b, Offset(ds, f), -1);
    EXPECT_NE(CheckBytes<dem_state_t>(b).find("< 0"), std::string::npos) << f;
  }
}

TEST(WireCases, NonFiniteNumbersAreRefusedByName) {
  Rng r(3);
  contact_load_t l = Make(r, static_cast<contact_load_t*>(nullptr));
  l.num_nodes = 3;
  l.force = {1, 2, 3};
  l.moment = {4, std::nan(""), 6};
  EXPECT_EQ(CheckBytes<contact_load_t>(Encode(l)), "field 'moment[1]' is not finite");
  l.moment[1] = 5;
  l.force[0] = -HUGE_VAL;
  EXPECT_EQ(CheckBytes<contact_load_t>(Encode(l)), "field 'force[0]' is not finite");
  l.force[0] = 1;
  EXPECT_EQ(CheckBytes<contact_load_t>(Encode(l)), "");

  Rng r2(4);
  beam_state_t b = Make(r2, static_cast<beam_state_t*>(nullptr));
  b.kinetic_energy = b.potential_energy = b.load_work = std::nan("");
  EXPECT_EQ(CheckBytes<beam_state_t>(Encode(b)), "");  // "not computed"
  b.load_work = HUGE_VAL;
  EXPECT_EQ(CheckBytes<beam_state_t>(Encode(b)), "field 'load_work' is not finite");
  b.load_work = 0;
  if (b.num_nodes > 0) {
    b.w[0] = std::nan("");
    EXPECT_EQ(CheckBytes<beam_state_t>(Encode(b)), "field 'w[0]' is not finite");
  }
}

TEST(WireCases, LayoutsAreReadFromTheLcmFiles) {
  const auto& f = wire::Layout("beam_model_t");
  ASSERT_GE(f.size(), 9u);
  EXPECT_EQ(f[0].name, "step");
  bool compliance = false;
  for (const auto& x : f)
    if (x.name == "compliance") {
      compliance = true;
      EXPECT_EQ(x.dims, (std::vector<std::string>{"num_dof", "num_dof"}));
    }
  EXPECT_TRUE(compliance);
  EXPECT_THROW(wire::Layout("no_such_t"), std::logic_error);
  // The beam energies' NaN sentinel (docs/protocol.md) is marked in the .lcm file; only there.
  for (const auto& x : wire::Layout("beam_state_t"))
    EXPECT_EQ(x.nan_allowed,
              x.name == "kinetic_energy" || x.name == "potential_energy" || x.name == "load_work")
        << x.name;
  EXPECT_NE(std::string(wire::EmbeddedSchema()).find("struct step_cmd_t"), std::string::npos);
}

}  // namespace
}  // namespace gleb
