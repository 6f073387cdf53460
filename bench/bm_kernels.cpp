// Micro-benchmarks of the two passes of a time step, on one thread over every band, from
// kept states of the warmed-up crystal-A bed (bench/bm_beds.cpp):
//   BM_PairPass  the force loop (distance test and compaction, relative velocities, the
//                contact law, the additions to the disks), springs not advanced.
//   BM_DiskPass  the integration: cross shares, walls, the two half kicks, the drift, the
//                displacement and wall marks (the disks move; every 64 calls they are put
//                back, outside the timing).
// phase: the kept state, 2 (of 32: free flight, ~0.02 contact pairs per disk) or 14 (the bed
// on the plate, ~2.3). Counter ns_per_disk: time of one pass over N.
#include <benchmark/benchmark.h>

#include "beds.hpp"

namespace vibrodem::bench {
namespace {

std::unique_ptr<Simulation> kept_state(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const DrivenBed& bed = driven_bed(n, kCrystal);
  const auto& kept = bed.phases[static_cast<std::size_t>(state.range(1))];
  auto sim = std::make_unique<Simulation>(scene_at_phase(bed.scene, kept.phi), kept.disks, 1);
  sim->advance(64);  // springs formed, forces of a stepped state
  return sim;
}

void BM_PairPass(benchmark::State& state) {
  auto sim = kept_state(state);
  for (auto _ : state) sim->probe_pair_pass();
  // An inverted rate is seconds per disk; counted in units of 1e9 disks it is ns per disk.
  state.counters["ns_per_disk"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * static_cast<double>(state.range(0)) * 1e-9,
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["contacts_per_disk"] =
      static_cast<double>(sim->contact_count()) / static_cast<double>(state.range(0));
}

void BM_DiskPass(benchmark::State& state) {
  auto sim = kept_state(state);
  sim->probe_pair_pass();
  std::int64_t calls = 0;
  for (auto _ : state) {
    sim->probe_disk_pass();
    if (++calls % 64 == 0) {
      state.PauseTiming();
      sim->probe_pair_pass();  // the disks back where the columns have them
      state.ResumeTiming();
    }
  }
  // An inverted rate is seconds per disk; counted in units of 1e9 disks it is ns per disk.
  state.counters["ns_per_disk"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * static_cast<double>(state.range(0)) * 1e-9,
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void args(benchmark::internal::Benchmark* b) {
  b->ArgNames({"N", "phase"});
  for (int n : {200, 1600})
    for (int phase : {2, 14}) b->Args({n, phase});
}

}  // namespace

BENCHMARK(BM_PairPass)->Apply(args)->Unit(benchmark::kMicrosecond)->Apply(add_min_max);
BENCHMARK(BM_DiskPass)->Apply(args)->Unit(benchmark::kMicrosecond)->Apply(add_min_max);

}  // namespace vibrodem::bench
