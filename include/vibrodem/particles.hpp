// Particles: structure-of-arrays storage, one contiguous column per quantity.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "vibrodem/aligned.hpp"

namespace vibrodem {

enum ParticleFlag : std::uint8_t {
  kTracer = 1u << 0,
  kWallSpring = 1u << 1,  // some wall_xi of this disk is live (engine-internal)
  // Touches a wall, holds a live wall spring, or is not finite (engine-internal).
  kNearWall = 1u << 2,
};

// Mass of a disk of this diameter (in 2D: density per unit area).
inline double disk_mass(double density, double diameter) noexcept {
  return density * M_PI * diameter * diameter / 4.0;
}

// Columns are indexed by the current storage slot; the storage is re-sorted by
// cell from time to time, and id[] carries each disk's original index.
//
// The columns of doubles start on a cache line (AlignedVector), so the kernels' 32- and 64-byte
// loads of whole lanes never straddle two lines.
struct Particles {
  using Reals = AlignedVector<double>;
  Reals x, z;    // position
  Reals vx, vz;  // velocity
  Reals omega;   // spin (counter-clockwise in the x-z plane)
  Reals fx, fz;  // force
  Reals torque;
  Reals radius;
  Reals mass, inv_mass, inv_inertia;
  Reals x0, z0;                  // positions at the last neighbour-list build
  Reals wall_xi[4];              // tangential spring against each wall (left, right, bottom, lid)
  std::vector<std::int32_t> id;  // original index
  std::vector<std::uint8_t> flags;

  std::size_t size() const noexcept { return x.size(); }
  void resize(std::size_t n);
  // Add one disk at the end (setup only).
  void push_back(double px, double pz, double pvx, double pvz, double pomega, double diameter,
                 double mass, std::uint8_t flag);
  // Reorder every column so that new slot k holds old slot order[k].
  void permute(const std::vector<std::int32_t>& order, std::vector<double>& scratch_d,
               std::vector<std::int32_t>& scratch_i, std::vector<std::uint8_t>& scratch_u8);
  // Slot of each original id (inverse of id[]).
  void slots_by_id(std::vector<std::int32_t>& slot) const;
  std::size_t bytes() const noexcept;
};

}  // namespace vibrodem
