// BandSplit: the storage slots cut into bands of equal work, the threads' share of them, and the
// cross slots between bands.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "vibrodem/neighbor_list.hpp"
#include "vibrodem/particles.hpp"

namespace vibrodem {

// The share of a pair's force and torque that its second disk, in a later band, receives.
struct CrossForce {
  double fx = 0.0, fz = 0.0, tq = 0.0;
};

// Constants of each pair p of the list, for the pair pass.
struct PairConstants {
  std::vector<double> d;      // contact distance R_a + R_c (a = first[p], c = second[p])
  std::vector<double> m_eff;  // m_a m_c / (m_a + m_c)
  std::vector<double> r_a, r_c;
};

// Bands: a fixed split of the storage slots into contiguous ranges (slots are sorted by
// cell, so bands are height slabs) that depends on the list only, never on the thread
// count; a thread takes whole bands. A band owns the pairs of the half list whose first
// disk is in it. In the pair pass a pair whose two disks share a band adds its force to
// both directly, in pair order; a pair that crosses into a later band (a cross pair) leaves
// its second disk's share in its cross slot, which the disk pass adds afterwards in pair
// order. So every disk's sum has a fixed order whatever the threads.
struct BandSplit {
  int bands = 1;
  std::vector<std::size_t> band_begin;   // slots of band b: band_begin[b] .. band_begin[b + 1]
  bool adjacent = true;                  // every cross pair ends in the next band
  std::size_t max_band_pairs = 0;        // pairs of the band that has most
  std::vector<std::int32_t> cross_slot;  // cross slot of pair p, or -1
  std::vector<std::size_t> cross_begin;  // cross slots of band b's pairs: cross_begin[b] .. [b + 1]
  std::vector<CrossForce> cross_force;   // per cross slot, written by the pair pass
  // Cross slots that disk i receives, in pair order: received[received_begin[i] .. [i + 1]].
  std::vector<std::int32_t> received_begin, received;
  // Disks receiving any cross share, ascending; those of band b:
  // receivers[receiver_begin[b] .. receiver_begin[b + 1]].
  std::vector<std::int32_t> receivers;
  std::vector<std::size_t> receiver_begin;

  // A power of two near N/200 (at most 16), so a band holds some hundreds of disks and the
  // pairs crossing band edges stay a few per cent. It depends on N only: the sums, and so
  // the bits, do not depend on the thread count.
  static int band_count(std::size_t disks);

  void reserve(std::size_t disks);
  // At every list build: bands of about equal work (a disk counts 2, each of its half-list
  // pairs 1), the pair constants and the cross slots. (The threads' share of the bands is
  // StepRegion's.)
  void build(const NeighborList& list, const Particles& p, PairConstants& pc,
             std::vector<std::int32_t>& scratch);
  std::size_t begin_of(int band) const noexcept {
    return band_begin[static_cast<std::size_t>(band)];
  }
  std::size_t bytes() const noexcept;

 private:
  void cut(const NeighborList& list, std::size_t n);
  void assign_cross_slots(const NeighborList& list, const Particles& p, PairConstants& pc);
  void list_receivers(const NeighborList& list, std::size_t n, std::vector<std::int32_t>& cursor);
};

}  // namespace vibrodem
