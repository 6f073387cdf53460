// EngineState: every bit of the engine a checkpoint keeps (Simulation::save_state, load_state).
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "vibrodem/particles.hpp"

namespace vibrodem {

// A checkpoint that cannot be written or read: the message names the file and the problem
// ("run.ckpt.h5: dataset /engine/particles/x has 1599 elements, expected 1600").
class CheckpointError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Named arrays of doubles and integers: the accumulators of the observers and any
// integrator-specific engine state. Doubles are stored as IEEE binary64, so they round-trip
// bit for bit. The accessors throw CheckpointError naming a missing or misshapen key.
struct StateRecord {
  std::map<std::string, std::vector<double>> reals;
  std::map<std::string, std::vector<std::int64_t>> ints;

  void put(const std::string& key, double v) { reals[key] = {v}; }
  void put_int(const std::string& key, std::int64_t v) { ints[key] = {v}; }
  void put_reals(const std::string& key, const std::vector<double>& v) { reals[key] = v; }
  template <class T>
  void put_ints(const std::string& key, const std::vector<T>& v) {
    ints[key].assign(v.begin(), v.end());
  }

  double real(const std::string& key) const;
  std::int64_t integer(const std::string& key) const;
  bool flag(const std::string& key) const { return integer(key) != 0; }
  const std::vector<double>& real_array(const std::string& key) const;
  const std::vector<std::int64_t>& int_array(const std::string& key) const;
  template <class T>
  void int_array(const std::string& key, std::vector<T>& out) const {
    const auto& v = int_array(key);
    out.assign(v.size(), T{});
    for (std::size_t i = 0; i < v.size(); ++i) out[i] = static_cast<T>(v[i]);
  }
  bool contains(const std::string& key) const { return reals.count(key) || ints.count(key); }
  // Same keys and the same bits in every value.
  bool identical(const StateRecord& other) const;
};

// Everything Simulation needs to continue exactly where it stopped (Simulation::save_state,
// load_state). The neighbour list is not stored: it is rebuilt from particles.x0/z0 (the
// positions at its last build, same storage order) and checked against pair_count and
// pair_checksum. The engine draws random numbers only while building the initial state
// (random pour), so there is no generator state to keep.
struct EngineState {
  Particles particles;        // every column in storage order, forces included
  std::vector<double> xi[2];  // tangential springs per pair, both parity buffers
  std::vector<std::uint32_t> stamp[2];
  int parity = 0;
  std::uint32_t tick = 1;
  std::int64_t step = 0;
  double dt = 0.0;  // checked against the scene's dt on load
  std::int64_t rebuilds = 0;
  int rebuilds_since_resort = 0;
  int threads = 0;                  // informational: threads of the run that saved it
  std::uint64_t pair_count = 0;     // neighbour list at save time
  std::uint64_t pair_checksum = 0;  // neighbor_list_checksum of its first/second
  // Integrator-specific columns (none for velocity Verlet) and, with measure.wall_forces,
  // the wall-force sums since the last sample ("walls.band_sums", "walls.steps").
  StateRecord integrator;
};

// (StateRecord's accessors and fnv1a64 are defined in src/io/checkpoint.cpp.)

// 64-bit FNV-1a of a byte range (seed: a previous hash to chain ranges).
std::uint64_t fnv1a64(const void* data, std::size_t bytes,
                      std::uint64_t seed = 14695981039346656037ull) noexcept;

}  // namespace vibrodem
