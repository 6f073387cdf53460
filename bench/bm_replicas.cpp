// Independent replicas on the cores: R std::threads, each owning 1-thread Simulations, run the
// kPhases windows of BM_StepPhases (crystal-a); replica r starts r * kPhases / R windows later in
// the cycle, so the replicas are out of step as independent seeds would be, yet every replica
// does exactly the same work as the single one. Throughput = R times the particle-steps of
// one replica over the wall time: compare BM_Replicas/N/2 with BM_Replicas/N/1.
#include <benchmark/benchmark.h>

#include <atomic>
#include <thread>

#include "beds.hpp"

namespace vibrodem::bench {
namespace {

void BM_Replicas(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const int replicas = static_cast<int>(state.range(1));
  const DrivenBed& bed = driven_bed(n, kCrystal);
  const std::int64_t k = window_steps(bed.derived);
  std::vector<std::vector<std::unique_ptr<Simulation>>> sims;
  for (int r = 0; r < replicas; ++r) sims.push_back(phase_sims(bed, 1));
  double particle_steps = 0.0;
  for (auto _ : state) {
    std::atomic<int> ready{0};
    std::atomic<bool> go{false}, failed{false};
    std::vector<std::thread> workers;
    for (int r = 0; r < replicas; ++r)
      workers.emplace_back([&, r] {
        ready.fetch_add(1);
        while (!go.load(std::memory_order_acquire)) std::this_thread::yield();
        const std::size_t shift = static_cast<std::size_t>(r) * kPhases / static_cast<std::size_t>(replicas);
        try {
          for (std::size_t w = 0; w < kPhases; ++w) sims[static_cast<std::size_t>(r)][(w + shift) % kPhases]->advance(k);
        } catch (const SimulationError&) {
          failed = true;
        }
      });
    while (ready.load() < replicas) std::this_thread::yield();
    const double t0 = now_seconds();
    go.store(true, std::memory_order_release);
    for (auto& t : workers) t.join();
    state.SetIterationTime(now_seconds() - t0);
    if (failed) {
      state.SkipWithError("a replica stopped on a SimulationError");
      break;
    }
    particle_steps += static_cast<double>(replicas) * kPhases * static_cast<double>(k) * n;
  }
  using benchmark::Counter;
  const double per_iter = state.iterations() ? particle_steps / static_cast<double>(state.iterations()) : 0.0;
  state.counters["particle_steps_per_second"] = Counter(per_iter, Counter::kIsIterationInvariantRate);
  state.counters["ns_per_particle_step"] =
      Counter(per_iter * 1e-9, Counter::kIsIterationInvariantRate | Counter::kInvert);
}

}  // namespace

BENCHMARK(BM_Replicas)
    ->ArgNames({"N", "replicas"})
    ->ArgsProduct({{800, 1600}, {1, 2}})
    ->Iterations(1)
    ->UseManualTime()
    ->MeasureProcessCPUTime()
    ->Unit(benchmark::kMillisecond)
    ->Apply(add_min_max);

}  // namespace vibrodem::bench
