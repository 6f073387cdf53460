// Shared beds of the benchmark suite: the paper's shaken bed loaded from perf_configs/, warmed
// up once per (N, initial state) and cached as disk lists at phases spread over the drive cycle.
#pragma once

#include <benchmark/benchmark.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "vibrodem/scene.hpp"
#include "vibrodem/simulation.hpp"

namespace vibrodem::bench {

enum Init : int { kCrystal = 0, kRandom = 1 };

// Phases per drive period at which a warmed-up bed is kept, and the fraction of the period each
// timed window covers: kPhases windows of steps_per_period / kWindowDivisor steps, spread evenly
// over the cycle (1/8 of the cost of a whole period).
constexpr int kPhases = 32;
constexpr int kWindowDivisor = 256;

// perf_configs/n<N>.toml (or n<N>_random.toml) with --set style overrides.
Scene paper_scene(int n, Init init, const std::vector<std::string>& overrides = {});
// The same scene restarted at drive phase phi (rad) with no ramp: what a bed cached at that
// phase continues with.
Scene scene_at_phase(const Scene& base, double phi, const std::vector<std::string>& extra = {});

// Disks of a simulation, by original id, as Simulation(scene, disks, threads) takes them.
// The tangential springs are not carried: a restarted bed starts every spring at zero.
std::vector<DiskSpec> disks_of(const Simulation& sim);

struct PhaseState {
  double phi = 0.0;                // drive phase omega t (mod 2 pi) of this state
  std::vector<DiskSpec> disks;
  double contacts_per_disk = 0.0;  // at this phase, during the warm-up
};

// A bed driven at Gamma (2 unless given): built (a random pour settles here), ramped over half a
// period, then one period at full amplitude during which kPhases states are kept. Gamma = 0 is
// the bed at rest in a still box, 1 the comoving bed, 2 the bouncing one, 3.5 a convecting one.
constexpr double kHeadlineGamma = 2.0;
struct DrivenBed {
  int n = 0;
  Init init = kCrystal;
  double gamma = kHeadlineGamma;
  Scene scene;  // the perf_configs scene (ramp 0)
  Derived derived;
  std::vector<PhaseState> phases;
  double build_seconds = 0.0;
};
const DrivenBed& driven_bed(int n, Init init, double gamma = kHeadlineGamma);

// A crystal-A bed at rest in a static box (no drive), settled for a few thousand steps.
struct StaticBed {
  Scene scene;
  std::vector<DiskSpec> disks;
};
const StaticBed& static_bed(int n);

// Steps of one timed window of a driven bed.
std::int64_t window_steps(const Derived& d);

// One Simulation per cached phase (extra overrides applied to every one).
std::vector<std::unique_ptr<Simulation>> phase_sims(const DrivenBed& bed, int threads,
                                                    const std::vector<std::string>& extra = {});

// What the step benchmarks report besides the time.
struct StepTally {
  double n = 0;
  double steps = 0;          // steps timed in all iterations
  double rebuilds = 0;       // neighbour-list rebuilds during them
  double pairs = 0;          // sum over samples of pair_count()
  double contacts = 0;       // sum over samples of contact_count()
  double bytes = 0;          // sum over samples of bytes()
  double samples = 0;
  void sample(const Simulation& sim);
};
// ns_per_particle_step and steps_per_second (rates over the measured time), pairs_per_disk,
// contacts_per_disk, bytes_per_disk (means over samples), steps_between_rebuilds (0: none),
// ns_per_contact (the time over steps x the mean contact count: meaningful in packed beds, where
// contacts dominate the cost).
void set_step_counters(benchmark::State& state, const StepTally& t);

// Registers min and max over repetitions next to Google Benchmark's mean/median/stddev/cv.
void add_min_max(benchmark::internal::Benchmark* b);

double now_seconds();

}  // namespace vibrodem::bench
