#pragma once
/// Every node of a scene as a thread on one bus (normally memq://), in one process. The nodes
/// are the same code as the separate processes and meet only on the bus, so the results are
/// bitwise those of a multi-process run.
#include "common/bus.hpp"
#include "common/scene.hpp"

namespace gleb {

/// Runs the scene to the end; returns 0 if the coordinator and every node succeeded.
int RunInProcess(Bus* bus, const Scene& scene, bool progress);

}  // namespace gleb
