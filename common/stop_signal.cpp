#include "common/stop_signal.hpp"

namespace gleb {
namespace {
volatile std::sig_atomic_t g_stop = 0;
extern "C" void OnStopSignal(int sig) { g_stop = sig; }
}  // namespace

void InstallStopHandlers() {
  struct sigaction sa {};
  sa.sa_handler = OnStopSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: a blocking wait returns early
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

int StopSignal() { return g_stop; }
void RequestStop(int sig) { g_stop = sig; }

}  // namespace gleb
