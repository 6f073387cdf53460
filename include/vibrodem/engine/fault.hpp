// Faults: what a kernel found wrong in a step, kept per thread and reported by the lowest disk id.
#pragma once

#include <cstdint>
#include <stdexcept>

namespace vibrodem {

// A run that went numerically wrong: the message names step, time, disk id and quantity.
class SimulationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// What a kernel found wrong. Of several, the one of the lowest disk id is kept, so the
// report does not depend on which thread met which disk first.
struct Fault {
  enum Kind : int { kNone = 0, kNotFinite, kEscaped, kOverlap } kind = kNone;
  std::int32_t id = 0;
  double value = 0.0;

  bool any() const noexcept { return kind != kNone; }
  void keep_lowest(Kind k, std::int32_t disk, double v) noexcept {
    if (kind == kNone || disk < id) *this = Fault{k, disk, v};
  }
  void keep_lowest(const Fault& f) noexcept {
    if (f.any()) keep_lowest(f.kind, f.id, f.value);
  }
};

// Throws the SimulationError of fault f met at this step and time.
[[noreturn]] void throw_fault(const Fault& f, std::int64_t step, double time, double max_overlap);

}  // namespace vibrodem
