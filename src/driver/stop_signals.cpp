// StopSignals: the process's SIGINT/SIGTERM handlers during a run (src/driver/stop_signals.hpp).
#include "stop_signals.hpp"

#include <csignal>

namespace vibrodem::driver {
namespace {

volatile std::sig_atomic_t g_stop_signal = 0;
// The first signal asks the loop to stop between chunks; a second one (the loop is stuck,
// or the user insists) gets the default action at once.
extern "C" void on_stop_signal(int sig) {
  if (g_stop_signal != 0) {
    std::signal(sig, SIG_DFL);
    std::raise(sig);
  }
  g_stop_signal = sig;
}

}  // namespace

StopSignals::StopSignals(bool install) : installed_(install) {
  g_stop_signal = 0;
  if (!installed_) return;
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  sigaction(SIGINT, &sa, &old_int_);
  sigaction(SIGTERM, &sa, &old_term_);
}

StopSignals::~StopSignals() {
  if (!installed_) return;
  sigaction(SIGINT, &old_int_, nullptr);
  sigaction(SIGTERM, &old_term_, nullptr);
}

int StopSignals::caught() const noexcept { return static_cast<int>(g_stop_signal); }

}  // namespace vibrodem::driver
