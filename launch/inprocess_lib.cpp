#include <cstdio>
#include <thread>

#include "common/node_util.hpp"
#include "coordinator/coordinator.hpp"
#include "dem_node/node.hpp"
#include "fem_node/node.hpp"
#include "launch/inprocess.hpp"
#include "logger_node/logger.hpp"

namespace gleb {

int RunInProcess(Bus* bus, const Scene& s, bool progress) {
  RequireBusScheme(s);
  int rc_fem = 0, rc_dem = 0, rc_log = 0;
  std::thread fem, dem, log;  // only the nodes the scene needs (no fem_node without [beam])
  if (s.needs_fem()) fem = std::thread([&] { rc_fem = fem::RunFemNode(bus, s); });
  if (s.needs_dem()) dem = std::thread([&] { rc_dem = dem::RunDemNode(bus, s); });
  if (s.needs_logger()) log = std::thread([&] { rc_log = logger::RunLoggerNode(bus, s); });
  CoordinatorOptions o;
  o.progress = progress;
  const int rc = RunCoordinator(bus, s, o);
  if (fem.joinable()) fem.join();
  if (dem.joinable()) dem.join();
  if (log.joinable()) log.join();
  if (rc_fem) std::fprintf(stderr, "[inprocess] fem_node failed (%d)\n", rc_fem);
  if (rc_dem) std::fprintf(stderr, "[inprocess] dem_node failed (%d)\n", rc_dem);
  if (rc_log) std::fprintf(stderr, "[inprocess] logger_node failed (%d)\n", rc_log);
  return rc || rc_fem || rc_dem || rc_log ? 1 : 0;
}

}  // namespace gleb
