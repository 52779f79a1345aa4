#include "train/signals.h"

#include <csignal>

namespace dtcl::train {
namespace {

volatile std::sig_atomic_t g_signal = 0;

extern "C" void on_stop_signal(int sig) {
  if (g_signal != 0 && sig == SIGINT) {
    // Second Ctrl-C: the user wants out now.
    std::signal(SIGINT, SIG_DFL);
    std::raise(SIGINT);
    return;
  }
  g_signal = sig;
}

}  // namespace

void StopSignals::install() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  std::signal(SIGXFSZ, SIG_IGN);
}

bool StopSignals::requested() { return g_signal != 0; }
int StopSignals::signal_number() { return static_cast<int>(g_signal); }
int StopSignals::exit_code() {
  return 128 + (g_signal != 0 ? static_cast<int>(g_signal) : SIGTERM);
}
void StopSignals::reset() { g_signal = 0; }

}  // namespace dtcl::train
