// Contact history carry-over across a list rebuild: ContactHistory insert (harvest of the
// springs) and find (lookup of every new pair) for 3N keys shaped like the pairs of a
// hexagonal bed with rows of 20 and 19 disks: (i, i+1), (i, i+19), (i, i+20).
#include <benchmark/benchmark.h>

#include <cstdint>
#include <vector>

#include "beds.hpp"
#include "vibrodem/contact_history.hpp"

namespace vibrodem::bench {
namespace {

using benchmark::Counter;

std::vector<std::uint64_t> bed_keys(int n, std::int32_t offset) {
  std::vector<std::uint64_t> keys;
  for (std::int32_t i = 0; i < n; ++i)
    for (std::int32_t d : {1, 19, 20}) keys.push_back(pair_key(i + offset, i + offset + d));
  return keys;
}

void BM_HistoryInsert(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const auto keys = bed_keys(n, 0);
  ContactHistory h;
  h.set_threads(1);
  h.shard(0).reserve(4 * static_cast<std::size_t>(n) + 16);  // as the engine sizes it
  for (auto _ : state) {
    HistoryShard& s = h.shard(0);
    s.clear();
    for (std::size_t k = 0; k < keys.size(); ++k) s.insert(keys[k], 1e-6 * static_cast<double>(k + 1));
    benchmark::DoNotOptimize(s.size());
  }
  state.counters["ns_per_key"] =
      Counter(static_cast<double>(keys.size()) * 1e-9, Counter::kIsIterationInvariantRate | Counter::kInvert);
  state.counters["bytes_per_key"] = static_cast<double>(h.bytes()) / static_cast<double>(keys.size());
}

// hit = 1: every key is stored; hit = 0: none is (most pairs of a new list are not in contact).
void BM_HistoryFind(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const auto stored = bed_keys(n, 0);
  const auto probe = state.range(1) ? stored : bed_keys(n, n + 100);
  ContactHistory h;
  h.set_threads(1);
  h.shard(0).reserve(4 * static_cast<std::size_t>(n) + 16);
  for (std::size_t k = 0; k < stored.size(); ++k) h.shard(0).insert(stored[k], 1e-6 * static_cast<double>(k + 1));
  for (auto _ : state) {
    double sum = 0.0, xi = 0.0;
    for (const auto key : probe)
      if (h.find(key, xi)) sum += xi;
    benchmark::DoNotOptimize(sum);
  }
  state.counters["ns_per_key"] =
      Counter(static_cast<double>(probe.size()) * 1e-9, Counter::kIsIterationInvariantRate | Counter::kInvert);
}

}  // namespace

BENCHMARK(BM_HistoryInsert)->ArgName("N")->Arg(200)->Arg(1600)->Unit(benchmark::kMicrosecond)->Apply(add_min_max);
BENCHMARK(BM_HistoryFind)
    ->ArgNames({"N", "hit"})
    ->ArgsProduct({{200, 1600}, {0, 1}})
    ->Unit(benchmark::kMicrosecond)
    ->Apply(add_min_max);

}  // namespace vibrodem::bench
