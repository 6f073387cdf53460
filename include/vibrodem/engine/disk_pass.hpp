// The disk pass: cross shares, walls, then the integrator's kicks and drift, band by band.
#pragma once

#include <cstdint>

#include "vibrodem/engine/engine.hpp"

namespace vibrodem {

// Pass 2, for the disks of bands b0 .. b1, in three named steps (src/engine/disk_pass.cpp):
//   add_cross_shares: the shares of pairs from earlier bands, in pair order;
//   wall_forces:      the walls, for the disks marked near one (box at this step, `box`);
//   kick_drift:       with I::kKicks > 0 the kicks of the integrator policy I, the drift,
//                     the displacement since the list build (largest into max_d2) and the
//                     wall marks for the next step (box `next_box`).
// With record_walls each band's wall forces are added to e.wall_sums.band[b] (the choice is
// made once, outside the wall loop). Only the disk's own thread writes the disk. Positions,
// velocities and spins are read and written in e.mirrors. near: room for one slot per disk of the
// bands, plus one. Instantiated for VIBRODEM_FEATURE_SETS and the three policies of
// engine/integrator.hpp; call it through with_features.
template <class F, class I>
void disk_pass(Engine& e, int b0, int b1, const BoxState& box, const BoxState& next_box,
               std::int32_t* near, Fault& fault, double& max_d2, bool record_walls) noexcept;

// Marks the disks of bands b0 .. b1 that the wall step must visit at time t (from the
// columns): clear of no wall, not finite, or holding a live wall spring.
void mark_near_walls(Engine& e, int b0, int b1, double t) noexcept;

}  // namespace vibrodem
