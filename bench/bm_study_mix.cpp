// The study-mix row: what the paper's whole grid costs per particle-step on this machine, run
// the way a sweep runs it (two single-thread jobs side by side).
//
// The grid is read from the paper study file (perf_configs/study/paper.toml, or the sweep file
// in $VIBRODEM_STUDY_MIX). Each of its points is stood in for by the nearest of a few warmed-up
// beds: N in {200, 800, 1600} (nearest in log N), crystal for crystal-a and crystal-b, random for
// random, and the regime of its Gamma (Gamma < 1.5: the comoving bed at Gamma = 1; Gamma < 2.75:
// the bouncing bed at 2; above: the convecting bed at 3.5). A point weighs its own particles x
// steps. Per iteration every stand-in bed runs the kPhases windows of BM_StepPhases in two
// replicas at once (the second half a cycle out of step, as an independent seed would be), and
// its cost is the wall time over the particle-steps of both. The row's ns_per_particle_step is
// the weighted mean of the stand-ins' costs, i.e. the machine's wall time per particle-step of
// the whole grid with two jobs; paper_study_hours is that times the grid's particle-steps.
#include <benchmark/benchmark.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <map>
#include <stdexcept>
#include <thread>
#include <tuple>

#include "beds.hpp"
#include "vibrodem/driver/sweep.hpp"

#ifndef VIBRODEM_SOURCE_DIR
#define VIBRODEM_SOURCE_DIR "."
#endif

namespace vibrodem::bench {
namespace {

struct StandIn {
  int n;
  Init init;
  double gamma;
  bool operator<(const StandIn& o) const {
    return std::tie(n, init, gamma) < std::tie(o.n, o.init, o.gamma);
  }
};

StandIn stand_in(const SweepPoint& p) {
  int n = 200;
  for (int c : {800, 1600})
    if (std::fabs(std::log(static_cast<double>(p.particles) / c)) <
        std::fabs(std::log(static_cast<double>(p.particles) / n)))
      n = c;
  const double g = p.derived.gamma;
  const double gamma = g < 1.5 ? 1.0 : g < 2.75 ? 2.0 : 3.5;
  return StandIn{n, p.init == "random" ? kRandom : kCrystal, gamma};
}

// Stand-in -> the particle-steps of the grid points it stands for.
std::map<StandIn, double> study_mix(double& total_particle_steps) {
  const char* env = std::getenv("VIBRODEM_STUDY_MIX");
  const std::string file =
      env != nullptr && *env != '\0' ? env : std::string(VIBRODEM_SOURCE_DIR) + "/perf_configs/study/paper.toml";
  const Sweep sweep = load_sweep(file);
  std::map<StandIn, double> weights;
  total_particle_steps = 0.0;
  for (const SweepPoint& p : sweep.points) {
    const double ps = static_cast<double>(p.particles) * static_cast<double>(p.derived.total_steps);
    weights[stand_in(p)] += ps;
    total_particle_steps += ps;
  }
  return weights;
}

// Wall seconds for two replicas of `bed` to run all kPhases windows each.
double two_jobs(std::vector<std::unique_ptr<Simulation>> (&sims)[2], std::int64_t k) {
  std::atomic<int> ready{0};
  std::atomic<bool> go{false}, failed{false};
  std::vector<std::thread> workers;
  for (int r = 0; r < 2; ++r)
    workers.emplace_back([&, r] {
      ready.fetch_add(1);
      while (!go.load(std::memory_order_acquire)) std::this_thread::yield();
      const std::size_t shift = static_cast<std::size_t>(r) * kPhases / 2;
      try {
        for (std::size_t w = 0; w < kPhases; ++w) sims[r][(w + shift) % kPhases]->advance(k);
      } catch (const SimulationError&) {
        failed = true;
      }
    });
  while (ready.load() < 2) std::this_thread::yield();
  const double t0 = now_seconds();
  go.store(true, std::memory_order_release);
  for (auto& t : workers) t.join();
  if (failed) throw std::runtime_error("a replica stopped on a SimulationError");
  return now_seconds() - t0;
}

void BM_StudyMix(benchmark::State& state) {
  double total = 0.0;
  std::map<StandIn, double> weights;
  try {
    weights = study_mix(total);
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    return;
  }
  struct Bed {
    double weight;
    std::int64_t k;
    int n;
    std::vector<std::unique_ptr<Simulation>> sims[2];
  };
  std::vector<Bed> beds;
  for (const auto& [s, ps] : weights) {
    const DrivenBed& bed = driven_bed(s.n, s.init, s.gamma);
    Bed b{ps / total, window_steps(bed.derived), s.n, {}};
    for (auto& r : b.sims) r = phase_sims(bed, 1);
    beds.push_back(std::move(b));
  }
  double mix_ns = 0.0;  // weighted ns per particle-step, summed over iterations
  for (auto _ : state) {
    double wall = 0.0, ns = 0.0;
    for (Bed& b : beds) {
      double t = 0.0;
      try {
        t = two_jobs(b.sims, b.k);
      } catch (const std::exception& e) {
        state.SkipWithError(e.what());
        return;
      }
      wall += t;
      ns += b.weight * t * 1e9 / (2.0 * kPhases * static_cast<double>(b.k) * b.n);
    }
    state.SetIterationTime(wall);
    mix_ns += ns;
  }
  const double iters = std::max<double>(1.0, static_cast<double>(state.iterations()));
  state.counters["ns_per_particle_step"] = mix_ns / iters;
  state.counters["stand_in_beds"] = static_cast<double>(beds.size());
  state.counters["paper_particle_steps"] = total;
  state.counters["paper_study_hours"] = total * (mix_ns / iters) * 1e-9 / 3600.0;
}

}  // namespace

BENCHMARK(BM_StudyMix)->Iterations(1)->UseManualTime()->Unit(benchmark::kMillisecond)->Apply(add_min_max);

}  // namespace vibrodem::bench
