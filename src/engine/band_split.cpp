// BandSplit: bands of equal work from the neighbour list, and the cross slots of the pairs between
// them.
#include "vibrodem/engine/band_split.hpp"

#include <algorithm>

namespace vibrodem {

int BandSplit::band_count(std::size_t n) {
  int count = 1;
  while (count < 16 && static_cast<std::size_t>(2 * count) * 200 <= n) count *= 2;
  return count;
}

void BandSplit::reserve(std::size_t n) {
  bands = band_count(n);
  cross_slot.reserve(4 * n);
  cross_force.reserve(n);
  received.reserve(n);
  receivers.reserve(n);
}

void BandSplit::build(const NeighborList& list, const Particles& p, PairConstants& pc,
                      std::vector<std::int32_t>& scratch) {
  const std::size_t n = p.size();
  cut(list, n);
  assign_cross_slots(list, p, pc);
  list_receivers(list, n, scratch);
}

// Band edges at equal shares of the work, chosen from the list alone.
void BandSplit::cut(const NeighborList& list, std::size_t n) {
  const auto& half = list.half_start();
  const auto count = static_cast<std::size_t>(bands);
  band_begin.assign(count + 1, n);
  band_begin[0] = 0;
  const double total = static_cast<double>(half[n]) + 2.0 * static_cast<double>(n);
  std::size_t i = 0;
  for (std::size_t b = 1; b < count; ++b) {
    const double target = total * static_cast<double>(b) / static_cast<double>(count);
    while (i < n && static_cast<double>(half[i]) + 2.0 * static_cast<double>(i) < target) ++i;
    band_begin[b] = i;
  }
  max_band_pairs = 0;
  for (std::size_t b = 0; b < count; ++b)
    max_band_pairs = std::max(
        max_band_pairs, static_cast<std::size_t>(half[band_begin[b + 1]] - half[band_begin[b]]));
}

// The pair constants, and a cross slot for each pair whose second disk lies in a later band
// (in pair order); received_begin counts each disk's cross shares.
void BandSplit::assign_cross_slots(const NeighborList& list, const Particles& p,
                                   PairConstants& pc) {
  const std::size_t n = p.size(), pairs = list.pair_count();
  const auto& half = list.half_start();
  const auto& first = list.first();
  const auto& second = list.second();
  const auto count = static_cast<std::size_t>(bands);
  pc.d.resize(pairs);
  pc.m_eff.resize(pairs);
  pc.r_a.resize(pairs);
  pc.r_c.resize(pairs);
  cross_slot.assign(pairs, -1);
  cross_begin.assign(count + 1, 0);
  received_begin.assign(n + 1, 0);
  std::int32_t slots = 0;
  adjacent = true;
  for (std::size_t b = 0; b < count; ++b) {
    cross_begin[b] = static_cast<std::size_t>(slots);
    for (auto q = static_cast<std::size_t>(half[band_begin[b]]);
         q < static_cast<std::size_t>(half[band_begin[b + 1]]); ++q) {
      const auto a = static_cast<std::size_t>(first[q]), c = static_cast<std::size_t>(second[q]);
      pc.d[q] = p.radius[a] + p.radius[c];
      pc.r_a[q] = p.radius[a];
      pc.r_c[q] = p.radius[c];
      pc.m_eff[q] = 1.0 / (p.inv_mass[a] + p.inv_mass[c]);
      if (c >= band_begin[b + 1]) {
        if (b + 2 <= count && c >= band_begin[std::min(b + 2, count)]) adjacent = false;
        cross_slot[q] = slots++;
        ++received_begin[c + 1];
      }
    }
  }
  cross_begin[count] = static_cast<std::size_t>(slots);
  cross_force.assign(static_cast<std::size_t>(slots), CrossForce{});
}

// Each disk's received cross slots in pair order, and the receiving disks band by band.
void BandSplit::list_receivers(const NeighborList& list, std::size_t n,
                               std::vector<std::int32_t>& cursor) {
  const auto count = static_cast<std::size_t>(bands);
  for (std::size_t j = 0; j < n; ++j) received_begin[j + 1] += received_begin[j];
  receivers.clear();
  receiver_begin.assign(count + 1, 0);
  for (std::size_t b = 0; b < count; ++b) {
    receiver_begin[b] = receivers.size();
    for (std::size_t j = band_begin[b]; j < band_begin[b + 1]; ++j)
      if (received_begin[j + 1] > received_begin[j])
        receivers.push_back(static_cast<std::int32_t>(j));
  }
  receiver_begin[count] = receivers.size();
  received.resize(cross_force.size());
  cursor.assign(received_begin.begin(), received_begin.end() - 1);
  const auto& second = list.second();
  for (std::size_t q = 0; q < list.pair_count(); ++q)
    if (cross_slot[q] >= 0)
      received[static_cast<std::size_t>(cursor[static_cast<std::size_t>(second[q])]++)] =
          cross_slot[q];
}

std::size_t BandSplit::bytes() const noexcept {
  return (band_begin.capacity() + cross_begin.capacity() + receiver_begin.capacity()) *
             sizeof(std::size_t) +
         cross_force.capacity() * sizeof(CrossForce) +
         (cross_slot.capacity() + received.capacity() + received_begin.capacity() +
          receivers.capacity()) *
             sizeof(std::int32_t);
}

}  // namespace vibrodem
