// StopSignals: SIGINT and SIGTERM ask a run to stop cleanly (checkpoint, summary) while in scope.
#pragma once

#include <signal.h>

namespace vibrodem::driver {

// SIGINT and SIGTERM set a flag for the time loop while in scope; the old handlers return after.
class StopSignals {
 public:
  explicit StopSignals(bool install);
  ~StopSignals();
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;
  int caught() const noexcept;

 private:
  bool installed_;
  struct sigaction old_int_ {}, old_term_ {};
};

}  // namespace vibrodem::driver
