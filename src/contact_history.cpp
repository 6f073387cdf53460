// ContactHistory: flat hash shards of tangential springs keyed by pair ids.
#include "vibrodem/contact_history.hpp"

#include <algorithm>

namespace vibrodem {

namespace {
std::size_t slot_of(std::uint64_t key, std::size_t mask) noexcept {
  key ^= key >> 33;
  key *= 0xff51afd7ed558ccdULL;
  key ^= key >> 33;
  return static_cast<std::size_t>(key) & mask;
}
}  // namespace

void HistoryShard::clear() noexcept {
  std::fill(keys_.begin(), keys_.end(), kEmpty);
  size_ = 0;
}

void HistoryShard::reserve(std::size_t entries) {
  std::size_t cap = 16;
  while (cap < 2 * entries) cap *= 2;  // load factor <= 1/2
  if (cap <= keys_.size()) return;
  std::vector<std::uint64_t> old_keys(cap, kEmpty);
  std::vector<double> old_values(cap, 0.0);
  old_keys.swap(keys_);
  old_values.swap(values_);
  mask_ = cap - 1;
  size_ = 0;
  for (std::size_t s = 0; s < old_keys.size(); ++s)
    if (old_keys[s] != kEmpty) insert(old_keys[s], old_values[s]);
}

void HistoryShard::insert(std::uint64_t key, double xi) {
  if (2 * (size_ + 1) > keys_.size()) reserve(size_ + 1);
  std::size_t s = slot_of(key, mask_);
  while (keys_[s] != kEmpty) s = (s + 1) & mask_;
  keys_[s] = key;
  values_[s] = xi;
  ++size_;
}

bool HistoryShard::find(std::uint64_t key, double& xi) const noexcept {
  if (size_ == 0) return false;
  std::size_t s = slot_of(key, mask_);
  while (keys_[s] != kEmpty) {
    if (keys_[s] == key) {
      xi = values_[s];
      return true;
    }
    s = (s + 1) & mask_;
  }
  return false;
}

std::size_t HistoryShard::bytes() const noexcept {
  return keys_.capacity() * sizeof(std::uint64_t) + values_.capacity() * sizeof(double);
}

void ContactHistory::set_threads(int threads) {
  shards_.resize(static_cast<std::size_t>(std::max(1, threads)));
}

bool ContactHistory::find(std::uint64_t key, double& xi) const noexcept {
  for (const auto& s : shards_)
    if (s.find(key, xi)) return true;
  return false;
}

std::size_t ContactHistory::size() const noexcept {
  std::size_t n = 0;
  for (const auto& s : shards_) n += s.size();
  return n;
}

std::size_t ContactHistory::bytes() const noexcept {
  std::size_t n = 0;
  for (const auto& s : shards_) n += s.bytes();
  return n;
}

}  // namespace vibrodem
