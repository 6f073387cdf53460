// Snapshot: the state of every disk ordered by original id, as output and observers see it.
#pragma once

#include <cstdint>
#include <vector>

namespace vibrodem {

struct Snapshot {
  std::int64_t step = 0;
  double time = 0.0;
  double z_bottom = 0.0;   // plate height at this instant
  double z_lid = 0.0;
  double box_width = 0.0;  // side walls at +-box_width/2
  // One entry per disk, index = original id.
  std::vector<double> x, z, vx, vz, omega, radius, mass;
  std::vector<std::uint8_t> flags;  // ParticleFlag bits (kTracer)

  std::size_t size() const noexcept { return x.size(); }
};

}  // namespace vibrodem
