// ContactHistory: tangential springs kept across neighbour-list rebuilds, in shards of flat hash
// maps keyed by original ids.
#pragma once

#include <cstdint>
#include <vector>

namespace vibrodem {

// Key of an unordered pair of original ids.
inline std::uint64_t pair_key(std::int32_t id_a, std::int32_t id_b) noexcept {
  const auto lo = static_cast<std::uint32_t>(id_a < id_b ? id_a : id_b);
  const auto hi = static_cast<std::uint32_t>(id_a < id_b ? id_b : id_a);
  return (static_cast<std::uint64_t>(lo) << 32) | hi;
}

// Open-addressing hash map from pair key to spring length. Its table only grows
// (on the first rebuilds), so steady-state rebuilds allocate nothing.
class HistoryShard {
 public:
  void clear() noexcept;
  void reserve(std::size_t entries);
  void insert(std::uint64_t key, double xi);  // key must not be present
  bool find(std::uint64_t key, double& xi) const noexcept;
  std::size_t size() const noexcept { return size_; }
  std::size_t bytes() const noexcept;
  // Entries in table order (for checkpoints and tests).
  template <class F>
  void for_each(F&& f) const {
    for (std::size_t s = 0; s < keys_.size(); ++s)
      if (keys_[s] != kEmpty) f(keys_[s], values_[s]);
  }

 private:
  static constexpr std::uint64_t kEmpty = ~std::uint64_t{0};
  std::vector<std::uint64_t> keys_;
  std::vector<double> values_;
  std::size_t size_ = 0, mask_ = 0;
};

// Shards of springs. A key is inserted into one shard only, and a lookup searches every
// shard, so what is found does not depend on which shard holds it: a harvest split over
// threads could give each thread its own shard. The engine harvests on one thread (thread
// 0, between barriers of the step region) and sets up one shard (SpringTable).
class ContactHistory {
 public:
  void set_threads(int threads);
  HistoryShard& shard(int t) noexcept { return shards_[static_cast<std::size_t>(t)]; }
  int shards() const noexcept { return static_cast<int>(shards_.size()); }
  bool find(std::uint64_t key, double& xi) const noexcept;
  std::size_t size() const noexcept;
  std::size_t bytes() const noexcept;

 private:
  std::vector<HistoryShard> shards_;
};

}  // namespace vibrodem
