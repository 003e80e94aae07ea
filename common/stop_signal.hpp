#pragma once
/// SIGINT and SIGTERM as a request to stop (docs/protocol.md, "Stopping"): the handler only
/// records the signal; every node's receive loop and the coordinator's step loop look at it
/// after each wait (at most 100 ms apart), so a run ends within about 0.1 s of the signal, its
/// HDF5 file closed and marked incomplete. Programs that run nodes (the node mains,
/// gleb_inprocess) install the handlers; a library user that does not sees no change.
#include <csignal>

namespace gleb {

/// Installs the handlers for SIGINT and SIGTERM (also where the parent ignored SIGINT, as a
/// non-interactive shell does for background jobs: Ctrl-C must still stop them).
void InstallStopHandlers();
/// The signal that asked to stop, 0 if none.
int StopSignal();
/// For tests: as if `sig` had arrived (0 clears).
void RequestStop(int sig);

}  // namespace gleb
