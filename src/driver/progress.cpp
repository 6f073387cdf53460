// Progress of a run on stderr (include/vibrodem/driver/progress.hpp).
#include "vibrodem/driver/progress.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>

namespace vibrodem {

double wall_clock() noexcept {
  using clock = std::chrono::steady_clock;
  return std::chrono::duration<double>(clock::now().time_since_epoch()).count();
}

Progress::Progress(std::int64_t total, bool quiet)
    : total_(std::max<std::int64_t>(total, 1)), quiet_(quiet), tty_(isatty(STDERR_FILENO) != 0) {
  start_ = last_ = wall_clock();
}

void Progress::update(std::int64_t done) {
  if (quiet_) return;
  const double now = wall_clock();
  const double fraction = static_cast<double>(done) / static_cast<double>(total_);
  const double elapsed = now - start_;
  const double rate = elapsed > 0 ? done / elapsed : 0.0;
  const double eta = rate > 0 ? (total_ - done) / rate : 0.0;
  if (tty_) {
    if (now - last_ < 0.25) return;
    last_ = now;
    const int width = 30, filled = static_cast<int>(fraction * width);
    std::fprintf(stderr, "\r[%.*s%*s] %5.1f%%  %.3g steps/s  ETA %.0f s ", filled,
                 "##############################", width - filled, "", 100.0 * fraction, rate, eta);
    std::fflush(stderr);
  } else {
    const int decile = static_cast<int>(fraction * 10);
    if (decile == last_decile_ || now - last_ < 10.0) return;
    last_decile_ = decile;
    last_ = now;
    std::fprintf(stderr, "vibrodem: %5.1f%% (%lld of %lld steps, %.3g steps/s, ETA %.0f s)\n",
                 100.0 * fraction, static_cast<long long>(done), static_cast<long long>(total_),
                 rate, eta);
  }
}

void Progress::finish(std::int64_t done) {
  if (quiet_) return;
  if (tty_) std::fprintf(stderr, "\r%*s\r", 80, "");
  std::fprintf(stderr, "vibrodem: %lld steps in %.2f s\n", static_cast<long long>(done),
               wall_clock() - start_);
}

}  // namespace vibrodem
