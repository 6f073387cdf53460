// Full time steps of the paper's shaken bed (docs/model.md: Lx = 20, Lz = 100, Gamma = 2, omega = 1,
// paper contact values, dt = t_c/50), averaged over the drive cycle.
//
// The cost of a step changes strongly over a period (impact vs free flight), so every timed
// figure here covers the whole cycle:
//   BM_StepPhases  (headline) kPhases windows of 1/kWindowDivisor period each, restarted from
//                  states kept at phases evenly spread over one warmed-up period: 1/8 of the
//                  steps of a period, every phase weighted equally.
//   BM_StepPeriod  one continuous period from the first kept state (the check on the above).
//   BM_PhaseProfile the windows of BM_StepPhases timed one by one (cost against phase).
// The tangential springs restart at zero in each window (a kept state carries positions,
// velocities and spins only); they rebuild within a contact time.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "beds.hpp"

namespace vibrodem::bench {
namespace {

// Advances sims[w] by k steps in iteration w; per_window (if given) gets each window's
// ns per particle-step.
void run_windows(benchmark::State& state, std::vector<std::unique_ptr<Simulation>>& sims,
                 std::int64_t k, double n, std::vector<double>* per_window) {
  StepTally t;
  t.n = n;
  std::size_t w = 0;
  for (auto _ : state) {
    Simulation& sim = *sims[w % sims.size()];
    const std::int64_t r0 = sim.rebuilds();
    const double t0 = per_window ? now_seconds() : 0.0;
    try {
      sim.advance(k);
    } catch (const SimulationError& e) {
      state.SkipWithError(e.what());
      break;
    }
    if (per_window)
      per_window->push_back((now_seconds() - t0) * 1e9 / (n * static_cast<double>(k)));
    t.rebuilds += static_cast<double>(sim.rebuilds() - r0);
    t.steps += static_cast<double>(k);
    ++w;
  }
  for (std::size_t s = 0; s < std::min(w, sims.size()); ++s) t.sample(*sims[s]);
  set_step_counters(state, t);
}

void BM_StepPhases(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  const DrivenBed& bed = driven_bed(n, static_cast<Init>(state.range(2)));
  auto sims = phase_sims(bed, threads);
  run_windows(state, sims, window_steps(bed.derived), n, nullptr);
  // The count an automatic run starts from at this N (it then measures and may move:
  // BM_AutoThreads; the report checks those rows against one thread when it has them).
  state.counters["auto_threads"] = Simulation::automatic_threads(static_cast<std::size_t>(n));
}

// The regimes a study visits, at the same N: Gamma = 0 (at rest in a still box), 1 (comoving),
// 2 (bouncing: the headline bed) and 3.5 (convecting); the windows of BM_StepPhases. Arg
// gamma10 is 10 Gamma.
void BM_Regimes(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  const double gamma = static_cast<double>(state.range(3)) / 10.0;
  const DrivenBed& bed = driven_bed(n, static_cast<Init>(state.range(2)), gamma);
  auto sims = phase_sims(bed, threads);
  run_windows(state, sims, window_steps(bed.derived), n, nullptr);
}

// The cost of the touch onset (docs/accuracy.md): the windows of BM_StepPhases with
// contact.onset and wall.onset "step" (0, the classic start) or "touch" (1, the default), on the
// same warmed-up states, so the two rows of a pair differ only in the onset rule.
void BM_Onset(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  const char* onset = state.range(3) != 0 ? "touch" : "step";
  const DrivenBed& bed = driven_bed(n, static_cast<Init>(state.range(2)));
  auto sims = phase_sims(
      bed, threads, {std::string("contact.onset=") + onset, std::string("wall.onset=") + onset});
  run_windows(state, sims, window_steps(bed.derived), n, nullptr);
}

void BM_PhaseProfile(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  const DrivenBed& bed = driven_bed(n, static_cast<Init>(state.range(2)));
  auto sims = phase_sims(bed, threads);
  std::vector<double> ns;
  run_windows(state, sims, window_steps(bed.derived), n, &ns);
  // t_PP: ns per particle-step in the window starting at phase PP/kPhases of the period after the
  // ramp (phase 0 = drive phase pi: the plate at mid-stroke moving down); c_PP: contacts per
  // disk at its start.
  char name[32];
  for (std::size_t k = 0; k < ns.size() && k < bed.phases.size(); ++k) {
    std::snprintf(name, sizeof name, "t_%02zu", k);
    state.counters[name] = ns[k];
    std::snprintf(name, sizeof name, "c_%02zu", k);
    state.counters[name] = bed.phases[k].contacts_per_disk;
  }
}

// One whole period of one simulation, in kPhases slices (the windows of BM_StepPhases are too
// short for the threads' split to move: see BM_ThreadSplit).
void step_period(benchmark::State& state, bool balanced, double gamma = 2.0) {
  const int n = static_cast<int>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  const DrivenBed& bed = driven_bed(n, static_cast<Init>(state.range(2)), gamma);
  const PhaseState& p = bed.phases.front();
  Simulation sim(scene_at_phase(bed.scene, p.phi), p.disks, threads);
  sim.balance_threads(balanced);
  const double spp = bed.derived.steps_per_period;
  StepTally t;
  t.n = n;
  std::int64_t w = 0;
  const std::int64_t r0 = sim.rebuilds();
  for (auto _ : state) {
    // kPhases slices whose ends fall on whole steps of one period.
    const std::int64_t target = std::llround(spp * static_cast<double>(w + 1) / kPhases);
    try {
      sim.advance(target - sim.step_count());
    } catch (const SimulationError& e) {
      state.SkipWithError(e.what());
      break;
    }
    state.PauseTiming();
    t.sample(sim);
    state.ResumeTiming();
    ++w;
  }
  t.steps = static_cast<double>(sim.step_count());
  t.rebuilds = static_cast<double>(sim.rebuilds() - r0);
  set_step_counters(state, t);
  state.counters["split_changes"] = static_cast<double>(sim.split_changes());
  const ThreadChoice& choice = sim.thread_choice();
  state.counters["one_thread_share"] = static_cast<double>(choice.steps_on_one()) /
                                       static_cast<double>(std::max<std::int64_t>(
                                           1, choice.steps_on_one() + choice.steps_on_team()));
  state.counters["thread_switches"] = static_cast<double>(choice.switches());
}

void BM_StepPeriod(benchmark::State& state) { step_period(state, true); }

// The threads' split of the bands following the measured band costs (balanced:1, the default)
// against the equal split (0), over one whole period; run with repetitions and
// --benchmark_enable_random_interleaving=true so that the two alternate (docs/performance.md).
void BM_ThreadSplit(benchmark::State& state) {
  step_period(state, state.range(4) != 0, static_cast<double>(state.range(3)) / 10.0);
}

// The automatic thread count (threads:0: chunks on one thread or two, whichever the run
// measures faster) against one and two threads fixed, over one whole period of the bouncing
// bed and of the bed at rest; run with repetitions and random interleaving.
void BM_AutoThreads(benchmark::State& state) {
  step_period(state, true, static_cast<double>(state.range(3)) / 10.0);
}

void step_args(benchmark::internal::Benchmark* b) {
  b->ArgNames({"N", "threads", "init"});  // init: 0 = crystal-a, 1 = random
  for (int init : {0, 1})
    for (int threads : {1, 2})
      for (int n : {200, 400, 800, 1200, 1600}) b->Args({n, threads, init});
}

}  // namespace

BENCHMARK(BM_StepPhases)
    ->Apply(step_args)
    ->Iterations(kPhases)
    ->UseRealTime()
    ->MeasureProcessCPUTime()
    ->Unit(benchmark::kMillisecond)
    ->Apply(add_min_max);

BENCHMARK(BM_Regimes)
    ->ArgNames({"N", "threads", "init", "gamma10"})
    ->ArgsProduct({{200, 800, 1600}, {1, 2}, {0, 1}, {0, 10, 20, 35}})
    ->Iterations(kPhases)
    ->UseRealTime()
    ->MeasureProcessCPUTime()
    ->Unit(benchmark::kMillisecond)
    ->Apply(add_min_max);

BENCHMARK(BM_Onset)
    ->ArgNames({"N", "threads", "init", "touch"})
    ->ArgsProduct({{200, 800, 1600}, {1, 2}, {0, 1}, {0, 1}})
    ->Iterations(kPhases)
    ->UseRealTime()
    ->MeasureProcessCPUTime()
    ->Unit(benchmark::kMillisecond)
    ->Apply(add_min_max);

BENCHMARK(BM_PhaseProfile)
    ->ArgNames({"N", "threads", "init"})
    ->Args({800, 1, 0})
    ->Args({1600, 1, 0})
    ->Args({1600, 2, 0})
    ->Iterations(kPhases)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->Apply(add_min_max);

// A whole period is 8x the work of BM_StepPhases: one repetition, a subset of the rows.
BENCHMARK(BM_StepPeriod)
    ->ArgNames({"N", "threads", "init"})
    ->ArgsProduct({{400, 800, 1600}, {1, 2}, {0}})
    ->Args({1600, 1, 1})
    ->Iterations(kPhases)
    ->Repetitions(1)
    ->UseRealTime()
    ->MeasureProcessCPUTime()
    ->Unit(benchmark::kMillisecond);

BENCHMARK(BM_ThreadSplit)
    ->ArgNames({"N", "threads", "init", "gamma10", "balanced"})
    ->ArgsProduct({{1600}, {2}, {0}, {20, 35}, {0, 1}})
    ->Iterations(kPhases)
    ->UseRealTime()
    ->MeasureProcessCPUTime()
    ->Unit(benchmark::kMillisecond);

BENCHMARK(BM_AutoThreads)
    ->ArgNames({"N", "threads", "init", "gamma10"})
    ->ArgsProduct({{400, 800, 1600}, {1, 2, 0}, {0}, {0, 20}})
    ->Iterations(kPhases)
    ->UseRealTime()
    ->MeasureProcessCPUTime()
    ->Unit(benchmark::kMillisecond)
    ->Apply(add_min_max);

}  // namespace vibrodem::bench
