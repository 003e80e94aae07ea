#pragma once
/// DemSystem's per-thread scratch (dem.cpp, dem_checkpoint.cpp).
#include <vector>

#include "dem_node/dem.hpp"

namespace gleb::dem {

/// One thread's scratch of a step (its own cache lines).
struct alignas(64) DemSystem::Work {
  double moved = 0;  ///< largest squared displacement of its disks since the list build
  int cand = 0;      ///< disk–beam candidates of its block, in slots [base, base + cand)
  int base = 0;
  std::vector<ContactEvent> events;
};

}  // namespace gleb::dem
