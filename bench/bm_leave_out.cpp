// Leave-out variants of the shaken-bed step at N = 800 and 1600, each against BM_StepPhases of
// the same N (same kept states, same windows) unless said otherwise:
//   BM_Frictionless  contact.mu = wall.mu = 0: the engine drops the history and the spin.
//   BM_GeneralSizes  the same bed on the general kernels, which read every disk's radius, mass
//                    and inertia and every pair's contact distance and reduced mass (what a
//                    bed of several sizes runs), instead of the one-size kernels.
//   BM_StaticBox     no drive, the crystal at rest (about 4.4 contacts per disk): the public
//                    API has no force-only call, so this is the proxy for the force loop (a
//                    step = the force loop + the integrator, which is a few ns per disk).
//   BM_Observers     run_scene over a quarter period from the crystal, every measure.* on
//                    (perf_configs/observers.toml) against all off, same process, interleaved.
//   BM_WallForces    the driven crystal's windows with measure.wall_forces on (on = 1: the wall
//                    loop records each band's wall forces every step) against off (on = 0, the
//                    same as BM_StepPhases): what the recording costs in the step.
#include <benchmark/benchmark.h>

#include "beds.hpp"
#include "vibrodem/driver/run.hpp"

namespace vibrodem::bench {
namespace {

void windows(benchmark::State& state, std::vector<std::unique_ptr<Simulation>>& sims,
             std::int64_t k, double n) {
  StepTally t;
  t.n = n;
  std::size_t w = 0;
  for (auto _ : state) {
    Simulation& sim = *sims[w % sims.size()];
    const std::int64_t r0 = sim.rebuilds();
    try {
      sim.advance(k);
    } catch (const SimulationError& e) {
      state.SkipWithError(e.what());
      break;
    }
    t.rebuilds += static_cast<double>(sim.rebuilds() - r0);
    t.steps += static_cast<double>(k);
    ++w;
  }
  for (std::size_t s = 0; s < std::min(w, sims.size()); ++s) t.sample(*sims[s]);
  set_step_counters(state, t);
}

void BM_Frictionless(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const DrivenBed& bed = driven_bed(n, kCrystal);
  auto sims = phase_sims(bed, static_cast<int>(state.range(1)), {"contact.mu=0", "wall.mu=0"});
  if (sims.front()->friction()) {
    state.SkipWithError("contact.mu = 0 did not switch friction off");
    return;
  }
  windows(state, sims, window_steps(bed.derived), n);
}

void BM_GeneralSizes(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const DrivenBed& bed = driven_bed(n, kCrystal);
  auto sims = phase_sims(bed, static_cast<int>(state.range(1)), {});
  for (auto& sim : sims) sim->allow_uniform_kernel(false);
  if (sims.front()->uniform_kernel()) {
    state.SkipWithError("allow_uniform_kernel(false) did not switch to the general kernels");
    return;
  }
  windows(state, sims, window_steps(bed.derived), n);
}

void BM_StaticBox(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const StaticBed& bed = static_bed(n);
  std::vector<std::unique_ptr<Simulation>> sims;
  sims.push_back(std::make_unique<Simulation>(bed.scene, bed.disks, static_cast<int>(state.range(1))));
  // Same step count per iteration as the driven windows (the static box has no period).
  const DrivenBed& driven = driven_bed(n, kCrystal);
  windows(state, sims, window_steps(driven.derived), n);
}

void BM_Observers(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const bool on = state.range(1) != 0;
  std::vector<std::string> set = {"particles.count=" + std::to_string(n), "time.periods=0.25"};
  if (!on)
    for (const char* m : {"tracers", "temperature", "slip", "order"})
      set.push_back(std::string("measure.") + m + "=false");
  const Scene scene = load_scene(std::string(VIBRODEM_SOURCE_DIR) + "/perf_configs/observers.toml", set);
  RunOptions options;
  options.threads = 1;
  options.quiet = true;
  RunResult r;
  for (auto _ : state) {
    r = run_scene(scene, options);  // time stepping only: setup and summary are outside wall_seconds
    state.SetIterationTime(r.wall_seconds);
    if (!r.error.empty()) {
      state.SkipWithError(r.error.c_str());
      break;
    }
  }
  state.counters["ns_per_particle_step"] =
      r.particle_steps_per_second > 0 ? 1e9 / r.particle_steps_per_second : 0.0;
  state.counters["particle_steps_per_second"] = r.particle_steps_per_second;
  state.counters["bytes_per_disk"] = static_cast<double>(r.bytes) / n;
}

void BM_WallForces(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const bool on = state.range(1) != 0;
  const DrivenBed& bed = driven_bed(n, kCrystal);
  auto sims = phase_sims(bed, 1, {on ? "measure.wall_forces=true" : "measure.wall_forces=false"});
  if (sims.front()->records_wall_forces() != on) {
    state.SkipWithError("measure.wall_forces did not reach the engine");
    return;
  }
  windows(state, sims, window_steps(bed.derived), n);
}

void n_threads(benchmark::internal::Benchmark* b) {
  b->ArgNames({"N", "threads"});
  for (int n : {800, 1600}) b->Args({n, 1});
}

}  // namespace

BENCHMARK(BM_Frictionless)
    ->Apply(n_threads)
    ->Iterations(kPhases)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->Apply(add_min_max);

BENCHMARK(BM_GeneralSizes)
    ->Apply(n_threads)
    ->Iterations(kPhases)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->Apply(add_min_max);

BENCHMARK(BM_StaticBox)
    ->Apply(n_threads)
    ->Iterations(kPhases)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->Apply(add_min_max);

BENCHMARK(BM_WallForces)
    ->ArgNames({"N", "on"})
    ->ArgsProduct({{800, 1600}, {0, 1}})
    ->Iterations(kPhases)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->Apply(add_min_max);

BENCHMARK(BM_Observers)
    ->ArgNames({"N", "on"})
    ->ArgsProduct({{800, 1600}, {0, 1}})
    ->Iterations(1)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Apply(add_min_max);

}  // namespace vibrodem::bench
