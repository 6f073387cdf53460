// CellList: counting sort of disks into square cells; cell_start and order give each cell's disks.
#pragma once

#include <cstdint>
#include <vector>

namespace vibrodem {

class CellList {
 public:
  // Grid over [x_lo, x_hi] x [z_lo, z_hi] with cells no smaller than min_cell.
  void configure(double x_lo, double x_hi, double z_lo, double z_hi, double min_cell);
  // Counting sort: afterwards the disks of cell c are order[cell_start[c] .. cell_start[c+1]).
  // Disks outside the grid go to the nearest edge cell. Stable: equal cells keep slot order.
  void build(const double* x, const double* z, std::size_t n);

  int nx() const noexcept { return nx_; }
  int nz() const noexcept { return nz_; }
  int cell_of(double x, double z) const noexcept;
  const std::vector<std::int32_t>& cell_start() const noexcept { return cell_start_; }
  const std::vector<std::int32_t>& order() const noexcept { return order_; }
  const std::vector<std::int32_t>& cell_index() const noexcept { return cell_; }
  std::size_t bytes() const noexcept;

 private:
  double x_lo_ = 0, z_lo_ = 0, inv_w_ = 1, inv_h_ = 1;
  int nx_ = 1, nz_ = 1;
  std::vector<std::int32_t> cell_;        // cell of each slot
  std::vector<std::int32_t> cell_start_;  // size nx*nz + 1
  std::vector<std::int32_t> order_;       // slots sorted by cell
};

}  // namespace vibrodem
