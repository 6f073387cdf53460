// Shared beds of the benchmark suite (see beds.hpp): scene loading, warm-up, caches.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <iomanip>
#include <map>
#include <sstream>
#include <tuple>
#include <utility>

#include "beds.hpp"
#include "vibrodem/initial_state.hpp"

#ifndef VIBRODEM_SOURCE_DIR
#define VIBRODEM_SOURCE_DIR "."
#endif

namespace vibrodem::bench {

namespace {

constexpr double kTwoPi = 6.283185307179586476925286766559;
constexpr const char* kCacheVersion = "vibrodem-bench-cache 1";

std::string number(double v) {
  std::ostringstream s;
  s << std::setprecision(17) << v;
  return s.str();
}

std::string config_path(int n, Init init) {
  return std::string(VIBRODEM_SOURCE_DIR) + "/perf_configs/n" + std::to_string(n) +
         (init == kRandom ? "_random" : "") + ".toml";
}

// Warmed-up states are kept on disk between runs of the suite (a random pour of 1600 disks
// takes a minute to settle): in $VIBRODEM_BENCH_CACHE, "" or "off" disables it.
std::string cache_dir() {
  const char* env = std::getenv("VIBRODEM_BENCH_CACHE");
  if (env == nullptr) return "";
  const std::string dir(env);
  return dir == "off" ? "" : dir;
}

std::string cache_file(const std::string& what, const Scene& scene) {
  const std::string dir = cache_dir();
  if (dir.empty()) return "";
  std::string key = scene.text;
  for (const auto& o : scene.overrides) key += "\n" + o.first + "=" + o.second;
  std::ostringstream name;
  name << dir << "/" << what << "_" << std::hex << std::hash<std::string>{}(key) << ".txt";
  return name.str();
}

void write_disks(std::ostream& out, const std::vector<DiskSpec>& disks) {
  out << disks.size() << "\n" << std::setprecision(17);
  for (const auto& d : disks)
    out << d.x << " " << d.z << " " << d.vx << " " << d.vz << " " << d.omega << " " << d.diameter
        << " " << (d.tracer ? 1 : 0) << "\n";
}

bool read_disks(std::istream& in, std::vector<DiskSpec>& disks) {
  std::size_t count = 0;
  if (!(in >> count)) return false;
  disks.assign(count, DiskSpec{});
  for (auto& d : disks) {
    int tracer = 0;
    if (!(in >> d.x >> d.z >> d.vx >> d.vz >> d.omega >> d.diameter >> tracer)) return false;
    d.tracer = tracer != 0;
  }
  return true;
}

bool load_phases(const std::string& file, std::size_t n, std::vector<PhaseState>& phases) {
  if (file.empty()) return false;
  std::ifstream in(file);
  std::string version;
  if (!in || !std::getline(in, version) || version != kCacheVersion) return false;
  int count = 0;
  if (!(in >> count) || count != kPhases) return false;
  phases.assign(static_cast<std::size_t>(count), PhaseState{});
  for (auto& p : phases)
    if (!(in >> p.phi >> p.contacts_per_disk) || !read_disks(in, p.disks) || p.disks.size() != n)
      return false;
  return true;
}

void save_phases(const std::string& file, const std::vector<PhaseState>& phases) {
  if (file.empty()) return;
  const std::string tmp = file + ".tmp";
  {
    std::ofstream out(tmp);
    out << kCacheVersion << "\n" << phases.size() << "\n";
    for (const auto& p : phases) {
      out << std::setprecision(17) << p.phi << " " << p.contacts_per_disk << "\n";
      write_disks(out, p.disks);
    }
    if (!out) return;
  }
  std::rename(tmp.c_str(), file.c_str());
}

// The headline bed keeps its scene without a Gamma override (the same cache file and scene text
// as before beds of other Gamma existed).
std::vector<std::string> gamma_override(double gamma) {
  if (gamma == kHeadlineGamma) return {};
  return {"drive.gamma=" + number(gamma)};
}

DrivenBed warm_up(int n, Init init, double gamma) {
  DrivenBed bed;
  bed.n = n;
  bed.init = init;
  bed.gamma = gamma;
  bed.scene = paper_scene(n, init, gamma_override(gamma));
  bed.derived = derive(bed.scene);
  const std::string file = cache_file("driven", bed.scene);
  if (load_phases(file, static_cast<std::size_t>(n), bed.phases)) return bed;

  const double t0 = now_seconds();
  std::vector<std::string> ramp = gamma_override(gamma);
  ramp.push_back("drive.ramp_periods=0.5");
  const Scene ramped = paper_scene(n, init, ramp);
  Simulation sim(ramped, make_initial_disks(ramped, 1), 1);  // a random pour settles here
  const double spp = bed.derived.steps_per_period;
  sim.advance(std::llround(0.5 * spp));
  const std::int64_t start = sim.step_count();
  for (int k = 0; k < kPhases; ++k) {
    const std::int64_t target = start + std::llround(spp * k / kPhases);
    sim.advance(target - sim.step_count());
    PhaseState p;
    p.phi = std::fmod(bed.scene.drive.omega * sim.time() + bed.scene.drive.phase, kTwoPi);
    p.disks = disks_of(sim);
    p.contacts_per_disk = static_cast<double>(sim.contact_count()) / n;
    bed.phases.push_back(std::move(p));
  }
  bed.build_seconds = now_seconds() - t0;
  std::fprintf(stderr, "bench: warmed up N = %d %s at Gamma = %g in %.1f s\n", n,
               init == kRandom ? "random" : "crystal-a", gamma, bed.build_seconds);
  save_phases(file, bed.phases);
  return bed;
}

}  // namespace

double now_seconds() {
  using clock = std::chrono::steady_clock;
  return std::chrono::duration<double>(clock::now().time_since_epoch()).count();
}

Scene paper_scene(int n, Init init, const std::vector<std::string>& overrides) {
  std::vector<std::string> all = {"particles.count=" + std::to_string(n)};
  all.insert(all.end(), overrides.begin(), overrides.end());
  return load_scene(config_path(n, init), all);
}

Scene scene_at_phase(const Scene& base, double phi, const std::vector<std::string>& extra) {
  std::vector<std::string> all;
  for (const auto& o : base.overrides) all.push_back(o.first + "=" + o.second);
  all.push_back("drive.phase=" + number(phi));
  all.push_back("drive.ramp_periods=0");
  all.insert(all.end(), extra.begin(), extra.end());
  return load_scene(base.source, all);
}

std::vector<DiskSpec> disks_of(const Simulation& sim) {
  const Snapshot s = sim.snapshot();
  std::vector<DiskSpec> disks(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    DiskSpec& d = disks[i];
    d.x = s.x[i];
    d.z = s.z[i];
    d.vx = s.vx[i];
    d.vz = s.vz[i];
    d.omega = s.omega[i];
    d.diameter = 2.0 * s.radius[i];
    d.tracer = (s.flags[i] & kTracer) != 0;
  }
  return disks;
}

const DrivenBed& driven_bed(int n, Init init, double gamma) {
  static std::map<std::tuple<int, int, double>, DrivenBed> cache;
  const auto key = std::make_tuple(n, static_cast<int>(init), gamma);
  auto it = cache.find(key);
  if (it == cache.end()) it = cache.emplace(key, warm_up(n, init, gamma)).first;
  return it->second;
}

const StaticBed& static_bed(int n) {
  static std::map<int, StaticBed> cache;
  auto it = cache.find(n);
  if (it != cache.end()) return it->second;
  StaticBed bed;
  bed.scene = paper_scene(n, kCrystal, {"drive.gamma=0"});
  Simulation sim(bed.scene, make_initial_disks(bed.scene, 1), 1);
  sim.advance(3000);  // the crystal sinks into its springs under its own weight
  bed.disks = disks_of(sim);
  return cache.emplace(n, std::move(bed)).first->second;
}

std::int64_t window_steps(const Derived& d) {
  return std::max<std::int64_t>(1, std::llround(d.steps_per_period / kWindowDivisor));
}

std::vector<std::unique_ptr<Simulation>> phase_sims(const DrivenBed& bed, int threads,
                                                    const std::vector<std::string>& extra) {
  std::vector<std::unique_ptr<Simulation>> sims;
  for (const auto& p : bed.phases)
    sims.push_back(std::make_unique<Simulation>(scene_at_phase(bed.scene, p.phi, extra), p.disks,
                                                threads));
  return sims;
}

void StepTally::sample(const Simulation& sim) {
  pairs += static_cast<double>(sim.neighbors().pair_count());
  contacts += static_cast<double>(sim.contact_count());
  bytes += static_cast<double>(sim.bytes());
  samples += 1;
}

void set_step_counters(benchmark::State& state, const StepTally& t) {
  using benchmark::Counter;
  const double iters = static_cast<double>(state.iterations());
  const double per_iter = iters > 0 ? t.steps / iters : 0.0;
  // Rates over the measured (real or manual) time; the 1e-9 turns s into ns after inversion.
  state.counters["ns_per_particle_step"] =
      Counter(t.n * per_iter * 1e-9, Counter::kIsIterationInvariantRate | Counter::kInvert);
  state.counters["steps_per_second"] = Counter(per_iter, Counter::kIsIterationInvariantRate);
  const double s = std::max(t.samples, 1.0);
  state.counters["pairs_per_disk"] = t.pairs / s / t.n;
  state.counters["contacts_per_disk"] = t.contacts / s / t.n;
  state.counters["bytes_per_disk"] = t.bytes / s / t.n;
  state.counters["steps_between_rebuilds"] = t.rebuilds > 0 ? t.steps / t.rebuilds : 0.0;
  const double contacts = t.contacts / s;  // mean contacts in the bed
  state.counters["ns_per_contact"] =
      contacts > 0 ? Counter(contacts * per_iter * 1e-9, Counter::kIsIterationInvariantRate | Counter::kInvert)
                   : Counter(0.0);
}

void add_min_max(benchmark::internal::Benchmark* b) {
  b->ComputeStatistics("min", [](const std::vector<double>& v) {
    return v.empty() ? 0.0 : *std::min_element(v.begin(), v.end());
  });
  b->ComputeStatistics("max", [](const std::vector<double>& v) {
    return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end());
  });
}

}  // namespace vibrodem::bench
