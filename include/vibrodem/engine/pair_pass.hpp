// The pair pass: each band's disks start from gravity and receive the forces of the band's pairs.
#pragma once

#include <cstdint>

#include "vibrodem/contact_batch.hpp"
#include "vibrodem/engine/engine.hpp"

namespace vibrodem {

// Pass 1 of the forces, over whole bands b0 .. b1: each band starts its disks from gravity,
// then evaluates its pairs in pair order once each and adds the force (+-(f_n n + f_t t))
// and torque (-R f_t on both disks, docs/model.md) to both disks when they share the band;
// a pair into a later band stores its second disk's share in its cross slot (zero when out
// of contact) for the disk pass. Only the owner of a pair writes its spring (F::kCommit),
// into the buffer of the next parity, stamped for the next step, so pairs out of contact
// write nothing. Positions and velocities are read from e.mirrors. Instantiated for
// VIBRODEM_FEATURE_SETS in src/engine/pair_pass.cpp; call it through with_features.
template <class F>
void pair_pass(Engine& e, int b0, int b1, SpringClock clock, ContactBatch& batch,
               Fault& fault) noexcept;

}  // namespace vibrodem
