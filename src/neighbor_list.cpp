// NeighborList: half list from the cell stencil, then the full per-disk rows.
#include "vibrodem/neighbor_list.hpp"

#include <algorithm>

namespace vibrodem {

void NeighborList::build(const double* x, const double* z, const double* radius, std::size_t n,
                         double skin, CellList& cells) {
  cells.build(x, z, n);
  const auto& start = cells.cell_start();
  const auto& order = cells.order();
  const auto& cell = cells.cell_index();
  const int nx = cells.nx(), nz = cells.nz();
  first_.clear();
  second_.clear();
  // Half list: for each disk i (slot order), partners j > i in the 3x3 stencil.
  half_start_.resize(n + 1);
  for (std::size_t i = 0; i < n; ++i) {
    half_start_[i] = static_cast<std::int32_t>(first_.size());
    const int c = cell[i], cx = c % nx, cz = c / nx;
    for (int dz = -1; dz <= 1; ++dz) {
      const int zz = cz + dz;
      if (zz < 0 || zz >= nz) continue;
      for (int dx = -1; dx <= 1; ++dx) {
        const int xx = cx + dx;
        if (xx < 0 || xx >= nx) continue;
        const int cc = zz * nx + xx;
        for (std::int32_t k = start[cc]; k < start[cc + 1]; ++k) {
          const std::int32_t j = order[k];
          if (j <= static_cast<std::int32_t>(i)) continue;
          const double rx = x[i] - x[j], rz = z[i] - z[j];
          const double cut = radius[i] + radius[j] + skin;
          if (rx * rx + rz * rz < cut * cut) {
            first_.push_back(static_cast<std::int32_t>(i));
            second_.push_back(j);
          }
        }
      }
    }
  }
  half_start_[n] = static_cast<std::int32_t>(first_.size());
  // Full rows by counting; within a row partners appear in pair order.
  row_start_.assign(n + 1, 0);
  for (std::size_t p = 0; p < first_.size(); ++p) {
    ++row_start_[first_[p] + 1];
    ++row_start_[second_[p] + 1];
  }
  for (std::size_t i = 0; i < n; ++i) row_start_[i + 1] += row_start_[i];
  partner_.resize(2 * first_.size());
  pair_.resize(2 * first_.size());
  side_.resize(2 * first_.size());
  cursor_.assign(row_start_.begin(), row_start_.end() - 1);
  for (std::size_t p = 0; p < first_.size(); ++p) {
    const std::int32_t a = first_[p], b = second_[p];
    const auto pi = static_cast<std::int32_t>(p);
    partner_[cursor_[a]] = b;
    side_[cursor_[a]] = 2 * pi;
    pair_[cursor_[a]++] = pi;
    partner_[cursor_[b]] = a;
    side_[cursor_[b]] = 2 * pi + 1;
    pair_[cursor_[b]++] = pi;
  }
}

std::size_t NeighborList::bytes() const noexcept {
  return (first_.capacity() + second_.capacity() + row_start_.capacity() + partner_.capacity() +
          pair_.capacity() + side_.capacity() + cursor_.capacity() + half_start_.capacity()) *
         sizeof(std::int32_t);
}

}  // namespace vibrodem
