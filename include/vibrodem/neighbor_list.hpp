// NeighborList: Verlet list of pairs within (R_i + R_j + skin), built from the cell list.
#pragma once

#include <cstdint>
#include <vector>

#include "vibrodem/cell_list.hpp"

namespace vibrodem {

// Each unordered pair p = (first[p], second[p]) (storage slots, first < second) owns one
// history slot p. The full list gives every disk all its partners: row i is
// entries row_start[i] .. row_start[i+1], each a partner slot and the pair index,
// so a disk sums its own forces in a fixed order and no two threads write the same disk.
class NeighborList {
 public:
  // Builds from positions and radii with the given skin. cells must be configured.
  void build(const double* x, const double* z, const double* radius, std::size_t n, double skin,
             CellList& cells);

  std::size_t pair_count() const noexcept { return first_.size(); }
  const std::vector<std::int32_t>& first() const noexcept { return first_; }
  const std::vector<std::int32_t>& second() const noexcept { return second_; }
  const std::vector<std::int32_t>& row_start() const noexcept { return row_start_; }
  const std::vector<std::int32_t>& partner() const noexcept { return partner_; }
  const std::vector<std::int32_t>& pair_of_entry() const noexcept { return pair_; }
  // For entry e of row i: 2 p + 0 when i is the pair's first disk, 2 p + 1 when second.
  const std::vector<std::int32_t>& side_of_entry() const noexcept { return side_; }
  // Pairs whose first disk is slot i are half_start[i] .. half_start[i+1].
  const std::vector<std::int32_t>& half_start() const noexcept { return half_start_; }
  std::size_t bytes() const noexcept;

 private:
  std::vector<std::int32_t> first_, second_;
  std::vector<std::int32_t> row_start_, partner_, pair_, side_, half_start_;
  std::vector<std::int32_t> cursor_;
};

}  // namespace vibrodem
