// CellList: counting sort of disks into cells.
#include "vibrodem/cell_list.hpp"

#include <algorithm>
#include <cmath>

namespace vibrodem {

void CellList::configure(double x_lo, double x_hi, double z_lo, double z_hi, double min_cell) {
  x_lo_ = x_lo;
  z_lo_ = z_lo;
  nx_ = std::max(1, static_cast<int>(std::floor((x_hi - x_lo) / min_cell)));
  nz_ = std::max(1, static_cast<int>(std::floor((z_hi - z_lo) / min_cell)));
  inv_w_ = nx_ / (x_hi - x_lo);
  inv_h_ = nz_ / (z_hi - z_lo);
  cell_start_.assign(static_cast<std::size_t>(nx_) * nz_ + 1, 0);
}

int CellList::cell_of(double x, double z) const noexcept {
  // Clamp before converting: NaN and far-away disks land in edge cells.
  double fx = (x - x_lo_) * inv_w_, fz = (z - z_lo_) * inv_h_;
  fx = std::min(std::max(fx, 0.0), nx_ - 1.0);
  fz = std::min(std::max(fz, 0.0), nz_ - 1.0);
  if (!(fx == fx)) fx = 0;
  if (!(fz == fz)) fz = 0;
  return static_cast<int>(fz) * nx_ + static_cast<int>(fx);
}

void CellList::build(const double* x, const double* z, std::size_t n) {
  cell_.resize(n);
  order_.resize(n);
  std::fill(cell_start_.begin(), cell_start_.end(), 0);
  for (std::size_t i = 0; i < n; ++i) {
    cell_[i] = cell_of(x[i], z[i]);
    ++cell_start_[cell_[i] + 1];
  }
  for (std::size_t c = 1; c < cell_start_.size(); ++c) cell_start_[c] += cell_start_[c - 1];
  // Fill using a running cursor per cell; cell_start_ is restored afterwards.
  for (std::size_t i = 0; i < n; ++i) order_[cell_start_[cell_[i]]++] = static_cast<std::int32_t>(i);
  for (std::size_t c = cell_start_.size() - 1; c > 0; --c) cell_start_[c] = cell_start_[c - 1];
  cell_start_[0] = 0;
}

std::size_t CellList::bytes() const noexcept {
  return (cell_.capacity() + cell_start_.capacity() + order_.capacity()) * sizeof(std::int32_t);
}

}  // namespace vibrodem
