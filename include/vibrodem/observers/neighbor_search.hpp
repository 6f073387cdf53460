// NeighborSearch: every disk's neighbours within a cutoff in one Snapshot, found with a cell grid.
#pragma once

#include <cstdint>
#include <vector>

#include "vibrodem/cell_list.hpp"
#include "vibrodem/snapshot.hpp"

namespace vibrodem {

// Neighbours of disk i (index = original id) are the disks j != i whose centres
// are closer than the cutoff: |r_i - r_j| < cutoff. Result in compressed rows:
// the neighbours of i are list()[start()[i] .. start()[i+1]). O(N) with cells of
// side >= cutoff; the buffers keep their capacity, so repeated builds on beds of
// the same size do not allocate.
class NeighborSearch {
 public:
  void build(const Snapshot& s, double cutoff);

  const std::vector<std::int32_t>& start() const noexcept { return start_; }
  const std::vector<std::int32_t>& list() const noexcept { return list_; }
  std::int32_t count(std::size_t i) const noexcept { return start_[i + 1] - start_[i]; }

 private:
  CellList cells_;
  std::vector<std::int32_t> start_, list_;
};

// Height of the free surface of the bed in s, measured: the box width is cut into
// columns no narrower than column_width (the mean diameter in the observers); the
// top of a column is the highest disk centre in it; the surface is the median of
// the tops of the non-empty columns (the median, not the mean, so that a few disks
// thrown above the bed do not lift it). The side walls are at +-box_width/2, or,
// when box_width is 0, the extreme disk centres bound the columns. Returns 0 for
// an empty snapshot. scratch is reused between calls.
double free_surface_height(const Snapshot& s, double column_width, std::vector<double>& scratch);

// Mean diameter 2 <radius> of the disks of s (1 for an empty snapshot).
double mean_diameter(const Snapshot& s) noexcept;

}  // namespace vibrodem
