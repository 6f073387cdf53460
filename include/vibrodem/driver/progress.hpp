// Progress of a run on stderr, and the wall clock the driver times itself with.
#pragma once

#include <cstdint>

namespace vibrodem {

// Progress line on stderr: a bar with rate and ETA on a terminal, sparse plain lines otherwise.
class Progress {
 public:
  Progress(std::int64_t total, bool quiet);
  void update(std::int64_t done);
  void finish(std::int64_t done);

 private:
  std::int64_t total_;
  bool quiet_, tty_;
  double start_, last_;
  int last_decile_ = -1;
};

// Seconds of a steady clock (for differences).
double wall_clock() noexcept;

}  // namespace vibrodem
