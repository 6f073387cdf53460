// The message of a fault: step, time, disk id and the quantity that went wrong.
#include "vibrodem/engine/fault.hpp"

#include <sstream>

namespace vibrodem {

void throw_fault(const Fault& f, std::int64_t step, double time, double max_overlap) {
  std::ostringstream msg;
  msg.precision(9);
  msg << "step " << step << " (t = " << time << "): disk " << f.id << ": ";
  switch (f.kind) {
    case Fault::kNotFinite:
      msg << "position is not finite (" << f.value << ")";
      break;
    case Fault::kEscaped:
      msg << "left the box (x or z = " << f.value << ")";
      break;
    case Fault::kOverlap:
      msg << "overlap " << f.value
          << " of the contact diameter exceeds safety.max_overlap = " << max_overlap;
      break;
    case Fault::kNone:
      break;
  }
  throw SimulationError(msg.str());
}

}  // namespace vibrodem
