#pragma once
/// fem_node: the beam. Channels (GLEB_<run>_...):
///   in:  HEADER, STEP, CONTACT_LOAD (step -1 = the load at t = 0)
///   out: STATUS (READY / ERROR / DONE), BEAM_MODEL (until the run starts), BEAM_STATE
/// Result of STEP s is BEAM_STATE s+1. Serial schemes use CONTACT_LOAD s, the parallel
/// scheme CONTACT_LOAD s-1.
#include "common/bus.hpp"
#include "common/scene.hpp"

namespace gleb::fem {

int RunFemNode(Bus* bus, const Scene& scene);

}  // namespace gleb::fem
