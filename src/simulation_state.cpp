// Simulation::save_state / load_state: the engine's side of checkpoint and restart
// (engine/engine_state.hpp).
#include <string>

#include "vibrodem/engine/engine_state.hpp"
#include "vibrodem/simulation.hpp"

namespace vibrodem {

namespace {

std::uint64_t list_checksum(const NeighborList& list) {
  const auto& first = list.first();
  const auto& second = list.second();
  std::uint64_t h = fnv1a64(first.data(), first.size() * sizeof(std::int32_t));
  return fnv1a64(second.data(), second.size() * sizeof(std::int32_t), h);
}

[[noreturn]] void mismatch(const std::string& what) {
  throw CheckpointError("engine state does not fit this simulation: " + what);
}

}  // namespace

void Simulation::save_state(EngineState& s) const {
  const SpringTable& springs = engine_.springs;
  s.particles = engine_.p;
  for (int b = 0; b < 2; ++b) {
    s.xi[b] = springs.value[b];
    s.stamp[b] = springs.stamp[b];
  }
  s.parity = springs.clock.parity;
  s.tick = springs.clock.stamp;
  s.step = step_;
  s.dt = dt();
  s.rebuilds = engine_.rebuilds;
  s.rebuilds_since_resort = engine_.rebuilds_since_resort;
  s.threads = threads();
  s.pair_count = engine_.list.pair_count();
  s.pair_checksum = list_checksum(engine_.list);
  s.integrator = StateRecord{};
  if (gear_) gear_state_.save(s.integrator);
  if (engine_.wall_sums.on) {  // measure.wall_forces: the sums since the last sample, per band
    std::vector<double> sums;
    for (const auto& row : engine_.wall_sums.band) sums.insert(sums.end(), row.begin(), row.end());
    s.integrator.put_reals("walls.band_sums", sums);
    s.integrator.put_int("walls.steps", engine_.wall_sums.steps);
  }
}

namespace {

// Refuses a saved state that does not fit a simulation of n disks and this time step.
void check_fits(const EngineState& s, std::size_t n, double dt, bool gear) {
  const Particles& q = s.particles;
  if (q.size() != n)
    mismatch(std::to_string(q.size()) + " disks saved, " + std::to_string(n) + " here");
  const Particles::Reals* columns[] = {
      &q.x,  &q.z,      &q.vx,         &q.vz,         &q.omega,      &q.fx,
      &q.fz, &q.torque, &q.radius,     &q.mass,       &q.inv_mass,   &q.inv_inertia,
      &q.x0, &q.z0,     &q.wall_xi[0], &q.wall_xi[1], &q.wall_xi[2], &q.wall_xi[3]};
  for (const auto* c : columns)
    if (c->size() != n) mismatch("a particle column has " + std::to_string(c->size()) + " entries");
  if (q.id.size() != n || q.flags.size() != n) mismatch("id or flags column of the wrong length");
  if (s.dt != dt) mismatch("time step differs from the scene's dt");
  for (int b = 0; b < 2; ++b)
    if (s.xi[b].size() != s.pair_count || s.stamp[b].size() != s.pair_count)
      mismatch("spring buffers do not match the saved pair count");
  if (s.parity != 0 && s.parity != 1) mismatch("parity " + std::to_string(s.parity));
  if (gear != s.integrator.contains("gear4"))
    mismatch(gear ? "the scene uses gear4 but no Gear state was saved"
                  : "Gear state saved but the scene does not use gear4");
}

}  // namespace

void Simulation::load_state(const EngineState& s) {
  check_fits(s, engine_.p.size(), dt(), gear_);
  Engine& e = engine_;
  e.p = s.particles;
  for (int b = 0; b < 2; ++b) {
    e.springs.value[b] = s.xi[b];
    e.springs.stamp[b] = s.stamp[b];
  }
  e.springs.clock.parity = s.parity;
  e.springs.clock.stamp = s.tick;
  step_ = s.step;
  time_ = static_cast<double>(step_) * dt();
  e.rebuilds = s.rebuilds;
  e.rebuilds_since_resort = s.rebuilds_since_resort;
  if (gear_) gear_state_.load(s.integrator);
  if (e.wall_sums.on) {
    if (!s.integrator.contains("walls.band_sums"))
      mismatch("the scene measures wall forces but the checkpoint holds no wall-force sums");
    const auto& sums = s.integrator.real_array("walls.band_sums");
    if (sums.size() != e.wall_sums.band.size() * WallForceSums::kValues)
      mismatch("wall-force sums of " + std::to_string(sums.size()) + " values");
    for (std::size_t k = 0; k < sums.size(); ++k)
      e.wall_sums.band[k / WallForceSums::kValues][k % WallForceSums::kValues] = sums[k];
    e.wall_sums.steps = s.integrator.integer("walls.steps");
  }

  // The list exactly as its last build made it: same positions, same storage order, same
  // cell grid. Not through Engine::rebuild, which would harvest and re-stamp the springs.
  e.list.build(e.p.x0.data(), e.p.z0.data(), e.p.radius.data(), e.p.size(), e.params.skin, e.cells);
  if (e.list.pair_count() != s.pair_count || list_checksum(e.list) != s.pair_checksum)
    mismatch("the neighbour list rebuilt from the saved positions has " +
             std::to_string(e.list.pair_count()) +
             " pairs (saved: " + std::to_string(s.pair_count) + ") or a different pair order");
  e.split_bands();
}

}  // namespace vibrodem
