// HistoryShard, ContactHistory and pair_key (include/vibrodem/contact_history.hpp).
#include "vibrodem/contact_history.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <vector>

namespace vibrodem {
namespace {

TEST(PairKey, SymmetricAndDistinct) {
  EXPECT_EQ(pair_key(3, 7), pair_key(7, 3));
  EXPECT_EQ(pair_key(0, 1), pair_key(1, 0));
  EXPECT_NE(pair_key(3, 7), pair_key(3, 8));
  EXPECT_NE(pair_key(1, 2), pair_key(2, 3));
  // The key holds both ids: (lo << 32) | hi.
  EXPECT_EQ(pair_key(7, 3), (std::uint64_t{3} << 32) | 7u);
  const std::int32_t big = std::numeric_limits<std::int32_t>::max();
  EXPECT_EQ(pair_key(big, big - 1), pair_key(big - 1, big));
  EXPECT_NE(pair_key(big, big - 1), pair_key(big, big - 2));
  // No collisions among all pairs of the first 300 ids.
  std::set<std::uint64_t> keys;
  for (std::int32_t a = 0; a < 300; ++a)
    for (std::int32_t b = a + 1; b < 300; ++b) {
      EXPECT_EQ(pair_key(a, b), pair_key(b, a));
      keys.insert(pair_key(a, b));
    }
  EXPECT_EQ(keys.size(), 300u * 299u / 2u);
}

TEST(HistoryShard, InsertFind) {
  HistoryShard shard;
  double xi = 42.0;
  EXPECT_FALSE(shard.find(pair_key(1, 2), xi));  // empty, never reserved
  EXPECT_EQ(xi, 42.0);                           // untouched when not found
  shard.insert(pair_key(1, 2), 0.25);
  shard.insert(pair_key(5, 3), -1.5e-4);
  EXPECT_EQ(shard.size(), 2u);
  ASSERT_TRUE(shard.find(pair_key(2, 1), xi));
  EXPECT_EQ(xi, 0.25);
  ASSERT_TRUE(shard.find(pair_key(3, 5), xi));
  EXPECT_EQ(xi, -1.5e-4);
  xi = 7.0;
  EXPECT_FALSE(shard.find(pair_key(1, 3), xi));
  EXPECT_EQ(xi, 7.0);
  // Key 0 (ids 0 and 0 is no pair, but ids (0, 1) give a small key) works like any other.
  shard.insert(pair_key(0, 1), 3.0);
  ASSERT_TRUE(shard.find(pair_key(1, 0), xi));
  EXPECT_EQ(xi, 3.0);
  shard.clear();
  EXPECT_EQ(shard.size(), 0u);
  EXPECT_FALSE(shard.find(pair_key(1, 2), xi));
  shard.insert(pair_key(1, 2), 9.0);
  ASSERT_TRUE(shard.find(pair_key(1, 2), xi));
  EXPECT_EQ(xi, 9.0);
}

// Many keys inserted without reserve: the table grows, and every value (bit for bit)
// is found again; keys never inserted are not found; for_each visits each entry once.
TEST(HistoryShard, ManyKeysAndGrowth) {
  HistoryShard shard;
  std::mt19937_64 rng(2024);
  std::uniform_int_distribution<std::int32_t> id(0, 2000000);
  std::normal_distribution<double> value(0.0, 1e-3);
  std::map<std::uint64_t, double> truth;
  std::size_t bytes_before = shard.bytes();
  while (truth.size() < 100000) {
    const std::int32_t a = id(rng), b = id(rng);
    if (a == b) continue;
    const std::uint64_t k = pair_key(a, b);
    if (truth.count(k)) continue;
    const double v = value(rng);
    truth[k] = v;
    shard.insert(k, v);
  }
  EXPECT_EQ(shard.size(), truth.size());
  EXPECT_GT(shard.bytes(), bytes_before);
  EXPECT_GE(shard.bytes(), 2 * truth.size() * (sizeof(std::uint64_t) + sizeof(double)));  // load <= 1/2
  for (const auto& [k, v] : truth) {
    double got = 0.0;
    ASSERT_TRUE(shard.find(k, got)) << "key " << k;
    EXPECT_EQ(got, v);
  }
  for (int t = 0; t < 10000; ++t) {
    const std::uint64_t k = pair_key(id(rng) + 3000000, id(rng));
    double got = -1.0;
    EXPECT_FALSE(shard.find(k, got));
    EXPECT_EQ(got, -1.0);
  }
  std::size_t visited = 0;
  shard.for_each([&](std::uint64_t k, double v) {
    ++visited;
    auto it = truth.find(k);
    ASSERT_NE(it, truth.end());
    EXPECT_EQ(v, it->second);
  });
  EXPECT_EQ(visited, truth.size());
  // clear keeps the table: refilling allocates nothing.
  const std::size_t bytes_full = shard.bytes();
  shard.clear();
  for (const auto& [k, v] : truth) shard.insert(k, -v);
  EXPECT_EQ(shard.bytes(), bytes_full);
  double got = 0.0;
  ASSERT_TRUE(shard.find(truth.begin()->first, got));
  EXPECT_EQ(got, -truth.begin()->second);
}

TEST(HistoryShard, ReserveKeepsEntries) {
  HistoryShard shard;
  for (std::int32_t i = 0; i < 100; ++i) shard.insert(pair_key(i, i + 1), 0.5 * i);
  shard.reserve(10000);
  EXPECT_EQ(shard.size(), 100u);
  for (std::int32_t i = 0; i < 100; ++i) {
    double xi = -1.0;
    ASSERT_TRUE(shard.find(pair_key(i + 1, i), xi));
    EXPECT_EQ(xi, 0.5 * i);
  }
  const std::size_t bytes = shard.bytes();
  shard.reserve(10);  // never shrinks
  EXPECT_EQ(shard.bytes(), bytes);
  EXPECT_EQ(shard.size(), 100u);
}

// Keys spread over shards are all found by ContactHistory::find, whichever shard holds them.
TEST(ContactHistory, FindsAcrossShards) {
  ContactHistory history;
  history.set_threads(3);
  ASSERT_EQ(history.shards(), 3);
  for (std::int32_t i = 0; i < 3000; ++i) history.shard(i % 3).insert(pair_key(i, i + 7), 1e-6 * i);
  EXPECT_EQ(history.size(), 3000u);
  for (std::int32_t i = 0; i < 3000; ++i) {
    double xi = -1.0;
    ASSERT_TRUE(history.find(pair_key(i + 7, i), xi)) << i;
    EXPECT_EQ(xi, 1e-6 * i);
  }
  double xi = -1.0;
  EXPECT_FALSE(history.find(pair_key(0, 1), xi));
  EXPECT_EQ(xi, -1.0);
  history.shard(1).clear();
  EXPECT_EQ(history.size(), 2000u);
  EXPECT_FALSE(history.find(pair_key(1, 8), xi));
  EXPECT_TRUE(history.find(pair_key(0, 7), xi));
  history.set_threads(0);  // at least one shard
  EXPECT_GE(history.shards(), 1);
}

}  // namespace
}  // namespace vibrodem
