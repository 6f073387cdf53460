// Mirrors: interleaved copies of the position and velocity columns, for the kernels' vector loads.
#pragma once

#include <cstddef>

#include "vibrodem/aligned.hpp"
#include "vibrodem/particles.hpp"

namespace vibrodem {

// (x, z) of slot i at xz[2 i], (vx, vz, omega, R) at vw[4 i]: the pair pass builds its
// vectors from 16- and 32-byte loads of these records (src/pair_gather.hpp), much cheaper
// here than hardware gathers from the separate columns. Inside a batch of steps the mirrors
// are the state: the step region fills them from the columns after its opening kick, the
// disk passes advance them, and the columns are filled back before a rebuild, when the
// batch stops on a fault and before the closing half kick. With EngineParams::predict the
// velocities are the exception: the columns keep v(t + dt/2) and the mirror's velocities are
// the forces' prediction v(t + dt/2) + dt/2 a(t). The start-up and Gear force evaluations
// fill them from the columns.
struct Mirrors {
  AlignedVector<double> xz, vw;

  void resize(std::size_t n);
  // Slots lo .. hi of the columns into the mirrors, and back (R is not written back).
  // predict > 0: the mirror's velocities are the columns' kicked by their forces over that
  // time (EngineParams::predict: the columns hold v(t + dt/2), the mirror the forces'
  // v(t + dt/2) + dt/2 a(t), the same bits as the disk pass gives it). velocities = false:
  // store writes back the positions only (the columns' velocities are the state).
  void fill(const Particles& p, std::size_t lo, std::size_t hi, double predict = 0.0) noexcept;
  void store(Particles& p, std::size_t lo, std::size_t hi, bool velocities = true) const noexcept;
  std::size_t bytes() const noexcept { return (xz.capacity() + vw.capacity()) * sizeof(double); }
};

}  // namespace vibrodem
