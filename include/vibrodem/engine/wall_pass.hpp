// The wall step of the disk pass (src/engine/wall_pass.cpp).
#pragma once

#include <cstdint>

#include "vibrodem/engine/engine.hpp"

namespace vibrodem {

// The four walls on the disks of slots lo .. hi marked near one (kNearWall: a superset of
// those touching), box at this step: forces, torques and wall springs (with F::kCommit),
// faults for a centre outside the box, a position that is not finite or an overlap beyond
// safety.max_overlap. kRecord: the step's wall forces of these disks, summed in slot order,
// are added to *row. near: room for hi - lo slots. Instantiated for VIBRODEM_FEATURE_SETS.
// Eight marked disks at a time through lane-parallel loops (the classic law of every wall,
// the touch law again for the wall contacts with an onset event, the sums); a disk with a
// fault goes through a scalar loop that records it.
template <class F, bool kRecord>
void wall_forces(Engine& e, std::size_t lo, std::size_t hi, const BoxState& b, std::int32_t* near,
                 Fault& fault, WallForceSums::Row* row) noexcept;

}  // namespace vibrodem
