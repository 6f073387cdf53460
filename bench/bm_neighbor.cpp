// Neighbour-list subsystem on a packed bed (the crystal at rest in a static box, sorted by cell):
//   BM_NeighborBuild  NeighborList::build alone (cell sort + half list + full rows).
//   BM_Rebuild        Simulation::rebuild(resort): harvest of the live springs, optional
//                     re-sort of every particle column by cell, the list, the history lookup.
// Amortised per particle-step these are divided by steps_between_rebuilds of BM_StepPhases.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>

#include "beds.hpp"

namespace vibrodem::bench {
namespace {

using benchmark::Counter;

void per_disk(benchmark::State& state, double n) {
  state.counters["ns_per_disk"] = Counter(n * 1e-9, Counter::kIsIterationInvariantRate | Counter::kInvert);
}

void BM_NeighborBuild(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const StaticBed& bed = static_bed(n);
  Simulation sim(bed.scene, bed.disks, 1);  // storage order: sorted by cell
  const Particles& p = sim.particles();
  const Particles::Reals x = p.x, z = p.z, radius = p.radius;
  double r_max = 0.0;
  for (double r : radius) r_max = std::max(r_max, r);
  const Scene& s = bed.scene;
  const double a = std::fabs(sim.derived().amplitude), skin = s.neighbor.skin;
  CellList cells;
  cells.configure(-0.5 * s.box.width, 0.5 * s.box.width, -0.5 * s.box.height - a - 1.0,
                  0.5 * s.box.height + a + 1.0, 2.0 * r_max + skin);
  NeighborList list;
  for (auto _ : state) {
    list.build(x.data(), z.data(), radius.data(), x.size(), skin, cells);
    benchmark::DoNotOptimize(list.pair_count());
  }
  per_disk(state, n);
  state.counters["pairs_per_disk"] = static_cast<double>(list.pair_count()) / n;
}

void BM_Rebuild(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const bool resort = state.range(1) != 0;
  const StaticBed& bed = static_bed(n);
  Simulation sim(bed.scene, bed.disks, 1);
  sim.advance(200);  // the springs of the resting contacts are live again
  for (auto _ : state) sim.rebuild(resort);
  per_disk(state, n);
  state.counters["pairs_per_disk"] = static_cast<double>(sim.neighbors().pair_count()) / n;
  state.counters["contacts_per_disk"] = static_cast<double>(sim.contact_count()) / n;
}

}  // namespace

BENCHMARK(BM_NeighborBuild)->ArgName("N")->Arg(200)->Arg(800)->Arg(1600)->Unit(benchmark::kMicrosecond)->Apply(add_min_max);
BENCHMARK(BM_Rebuild)
    ->ArgNames({"N", "resort"})
    ->ArgsProduct({{200, 800, 1600}, {0, 1}})
    ->Unit(benchmark::kMicrosecond)
    ->Apply(add_min_max);

}  // namespace vibrodem::bench
