// Writes one valid datagram of every message type (first byte: the type's index in
// fuzz_messages.cpp) into DIR, the seed corpus of fuzz_messages: without valid fingerprints
// and layouts the fuzzer would not get past the first check.
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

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
void Write(const std::string& dir, int index, const T& m) {
  std::vector<uint8_t> b(1 + static_cast<size_t>(m.getEncodedSize()));
  b[0] = static_cast<uint8_t>(index);
  m.encode(b.data() + 1, 0, static_cast<int>(b.size() - 1));
  std::ofstream(dir + "/seed_" + std::to_string(index), std::ios::binary)
      .write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}
}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  const std::string d = argv[1];
  gleb::beam_model_t bm{};
  bm.run_id = "r";
  bm.implementation = "galerkin-newmark";
  bm.interpolation = "hermite";
  bm.num_nodes = 3;
  bm.x = {0, 0.5, 1};
  bm.num_dof = 2;
  bm.compliance = {{1, 2}, {3, 4}};
  Write(d, 0, bm);
  gleb::beam_state_t bs{};
  bs.run_id = "r";
  bs.num_nodes = 2;
  bs.w = bs.theta = bs.w_dot = bs.theta_dot = {1, 2};
  bs.num_pred = 2;
  bs.w_free = bs.theta_free = bs.w_dot_free = bs.theta_dot_free = {3, 4};
  Write(d, 1, bs);
  gleb::contact_load_t cl{};
  cl.run_id = "r";
  cl.num_nodes = 2;
  cl.force = cl.moment = {1, 2};
  Write(d, 2, cl);
  gleb::contact_snapshot_t cs{};
  cs.run_id = "r";
  cs.num_contacts = 1;
  cs.body_a = {0};
  cs.body_b = {-4};
  cs.x = cs.y = cs.fn = cs.ft = {1};
  Write(d, 3, cs);
  gleb::dem_state_t ds{};
  ds.run_id = "r";
  ds.num_disks = 1;
  ds.x = ds.y = ds.phi = ds.vx = ds.vy = ds.omega = {1};
  ds.num_events = 1;
  ds.event_time = {0.5};
  ds.event_kind = {1};
  ds.event_disk = {0};
  Write(d, 4, ds);
  gleb::node_status_t st{};
  st.run_id = "r";
  st.node = "dem_node";
  st.scene_hash = "abc";
  st.text = "t";
  Write(d, 5, st);
  gleb::run_header_t h{};
  h.run_id = "r";
  h.scene_path = "p";
  h.scene_hash = "h";
  h.scene_text = "[run]";
  h.version = "v";
  h.window = 1e-6;
  Write(d, 6, h);
  gleb::step_cmd_t c{};
  c.run_id = "r";
  c.reason = "";
  Write(d, 7, c);
  return 0;
}
