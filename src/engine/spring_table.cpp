// SpringTable: harvest of the live springs by pair of original ids, and their lookup after a
// rebuild.
#include "vibrodem/engine/spring_table.hpp"

namespace vibrodem {

void SpringTable::reserve(std::size_t pairs, std::size_t history_entries) {
  for (int b = 0; b < 2; ++b) {
    value[b].reserve(pairs);
    stamp[b].reserve(pairs);
  }
  // The harvest runs on one thread (thread 0, between barriers): one shard.
  history_.set_threads(1);
  history_.shard(0).reserve(history_entries);
}

void SpringTable::harvest(const NeighborList& list, const std::vector<std::int32_t>& id,
                          SpringClock c) {
  HistoryShard& shard = history_.shard(0);
  shard.clear();
  const std::size_t pairs = list.pair_count();
  const auto& first = list.first();
  const auto& second = list.second();
  for (std::size_t p = 0; p < pairs; ++p)
    if (stamp[c.parity][p] == c.stamp && value[c.parity][p] != 0.0)
      shard.insert(pair_key(id[first[p]], id[second[p]]), value[c.parity][p]);
}

void SpringTable::attach(const NeighborList& list, const std::vector<std::int32_t>& id,
                         SpringClock c, bool friction) {
  const std::size_t pairs = list.pair_count();
  for (int b = 0; b < 2; ++b) {
    value[b].resize(pairs);
    stamp[b].assign(pairs, c.stamp - 1);
  }
  if (!friction || history_.size() == 0) return;
  const auto& first = list.first();
  const auto& second = list.second();
  for (std::size_t p = 0; p < pairs; ++p) {
    double s = 0.0;
    if (history_.find(pair_key(id[first[p]], id[second[p]]), s)) {
      value[c.parity][p] = s;
      stamp[c.parity][p] = c.stamp;
    }
  }
}

std::size_t SpringTable::bytes() const noexcept {
  return history_.bytes() + (value[0].capacity() + value[1].capacity()) * sizeof(double) +
         (stamp[0].capacity() + stamp[1].capacity()) * sizeof(std::uint32_t);
}

}  // namespace vibrodem
