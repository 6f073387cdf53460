// NeighborSearch and the free-surface height (include/vibrodem/observers/neighbor_search.hpp).
#include "vibrodem/observers/neighbor_search.hpp"

#include <algorithm>
#include <cmath>

namespace vibrodem {

void NeighborSearch::build(const Snapshot& s, double cutoff) {
  const std::size_t n = s.size();
  start_.assign(n + 1, 0);
  list_.clear();
  if (n == 0) return;
  double x_lo = s.x[0], x_hi = s.x[0], z_lo = s.z[0], z_hi = s.z[0];
  for (std::size_t i = 1; i < n; ++i) {
    x_lo = std::min(x_lo, s.x[i]);
    x_hi = std::max(x_hi, s.x[i]);
    z_lo = std::min(z_lo, s.z[i]);
    z_hi = std::max(z_hi, s.z[i]);
  }
  if (!(std::isfinite(x_lo) && std::isfinite(x_hi) && std::isfinite(z_lo) && std::isfinite(z_hi))) {
    x_lo = z_lo = -1.0;  // NaN disks land in edge cells and have no neighbours
    x_hi = z_hi = 1.0;
  }
  cells_.configure(x_lo, x_hi + 1e-9, z_lo, z_hi + 1e-9, cutoff);
  cells_.build(s.x.data(), s.z.data(), n);
  const int nx = cells_.nx(), nz = cells_.nz();
  const auto& cell_start = cells_.cell_start();
  const auto& order = cells_.order();
  const auto& cell = cells_.cell_index();
  const double c2 = cutoff * cutoff;
  for (std::size_t i = 0; i < n; ++i) {
    const int ci = cell[i], cx = ci % nx, cz = ci / nx;
    for (int dz = -1; dz <= 1; ++dz) {
      const int z = cz + dz;
      if (z < 0 || z >= nz) continue;
      for (int dx = -1; dx <= 1; ++dx) {
        const int x = cx + dx;
        if (x < 0 || x >= nx) continue;
        const int c = z * nx + x;
        for (std::int32_t e = cell_start[c]; e < cell_start[c + 1]; ++e) {
          const auto j = static_cast<std::size_t>(order[e]);
          if (j == i) continue;
          const double rx = s.x[i] - s.x[j], rz = s.z[i] - s.z[j];
          if (rx * rx + rz * rz < c2) list_.push_back(static_cast<std::int32_t>(j));
        }
      }
    }
    start_[i + 1] = static_cast<std::int32_t>(list_.size());
  }
}

double free_surface_height(const Snapshot& s, double column_width, std::vector<double>& scratch) {
  const std::size_t n = s.size();
  if (n == 0) return 0.0;
  double x_lo = -0.5 * s.box_width, x_hi = 0.5 * s.box_width;
  if (!(s.box_width > 0.0)) {
    x_lo = *std::min_element(s.x.begin(), s.x.end());
    x_hi = *std::max_element(s.x.begin(), s.x.end());
  }
  const double width = x_hi - x_lo;
  const int columns =
      width > 0.0 && column_width > 0.0 ? std::max(1, static_cast<int>(std::floor(width / column_width))) : 1;
  const double inv_w = columns / std::max(width, 1e-300);
  const double kEmpty = -INFINITY;
  scratch.assign(static_cast<std::size_t>(columns), kEmpty);
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(s.z[i]) || !std::isfinite(s.x[i])) continue;
    const double f = std::min(std::max((s.x[i] - x_lo) * inv_w, 0.0), columns - 1.0);
    double& top = scratch[static_cast<std::size_t>(f)];
    top = std::max(top, s.z[i]);
  }
  const auto end = std::remove(scratch.begin(), scratch.end(), kEmpty);
  const std::size_t m = static_cast<std::size_t>(end - scratch.begin());
  if (m == 0) return 0.0;
  const auto mid = scratch.begin() + static_cast<std::ptrdiff_t>(m / 2);
  std::nth_element(scratch.begin(), mid, end);
  if (m % 2 == 1) return *mid;
  const double upper = *mid;
  const double lower = *std::max_element(scratch.begin(), mid);
  return 0.5 * (lower + upper);
}

double mean_diameter(const Snapshot& s) noexcept {
  if (s.size() == 0) return 1.0;
  double sum = 0.0;
  for (double r : s.radius) sum += 2.0 * r;
  return sum / static_cast<double>(s.size());
}

}  // namespace vibrodem
