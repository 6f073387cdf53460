// SpringTable: the tangential spring of each pair of the neighbour list, by step parity, and its
// carry-over through a rebuild.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "vibrodem/contact_history.hpp"
#include "vibrodem/neighbor_list.hpp"

namespace vibrodem {

// The clock of the spring buffers. A step reads buffer `parity` and writes buffer
// parity ^ 1; `stamp` counts the steps whose springs were committed (mod 2^32), and a
// spring is valid for this step when its stamp equals `stamp`. A pair out of contact writes
// nothing: its spring goes stale by itself.
struct SpringClock {
  int parity = 0;
  std::uint32_t stamp = 1;
  void advance() noexcept {
    parity ^= 1;
    ++stamp;
  }
  void advance(std::int64_t steps) noexcept {
    parity = static_cast<int>((parity + steps) & 1);
    stamp += static_cast<std::uint32_t>(steps);
  }
};

// Springs aligned with the pairs of the list: value[b][p] and stamp[b][p] are pair p's in
// buffer b. A list rebuild moves the live springs through a table keyed by the pairs'
// original ids (harvest before the build, attach after it), so they survive a re-sort.
class SpringTable {
 public:
  std::vector<double> value[2];
  std::vector<std::uint32_t> stamp[2];
  SpringClock clock;  // the committed one (outside Simulation::advance)

  void reserve(std::size_t pairs, std::size_t history_entries);
  bool valid(std::size_t pair) const noexcept { return stamp[clock.parity][pair] == clock.stamp; }
  // Pair p's spring at the committed clock (0 when stale).
  double at(std::size_t pair) const noexcept {
    return valid(pair) ? value[clock.parity][pair] : 0.0;
  }
  // Before a list rebuild: every live spring valid at clock c, keyed by original ids.
  void harvest(const NeighborList& list, const std::vector<std::int32_t>& id, SpringClock c);
  // After it: buffers of the new list's size, every spring stale but those found by id.
  void attach(const NeighborList& list, const std::vector<std::int32_t>& id, SpringClock c,
              bool friction);
  std::size_t bytes() const noexcept;

 private:
  ContactHistory history_;
};

}  // namespace vibrodem
