// Simulation::save_state / load_state: the engine's side of checkpoint and restart (io/checkpoint.hpp).
#include <string>

#include "vibrodem/io/checkpoint.hpp"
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
  s.particles = p_;
  for (int b = 0; b < 2; ++b) {
    s.xi[b] = xi_[b];
    s.stamp[b] = stamp_[b];
  }
  s.parity = parity_;
  s.tick = tick_;
  s.step = step_;
  s.dt = dt_;
  s.rebuilds = rebuilds_;
  s.rebuilds_since_resort = rebuilds_since_resort_;
  s.threads = threads_;
  s.pair_count = list_.pair_count();
  s.pair_checksum = list_checksum(list_);
  s.integrator = StateRecord{};
  if (gear_) {
    StateRecord& g = s.integrator;
    g.put_int("gear4", 1);
    for (int k = 0; k < 3; ++k) {
      g.put_reals("bx" + std::to_string(k), gear_state_.bx[k]);
      g.put_reals("bz" + std::to_string(k), gear_state_.bz[k]);
    }
    for (int k = 0; k < 4; ++k) g.put_reals("s" + std::to_string(k), gear_state_.s[k]);
    g.put_ints("id", gear_state_.id);
  }
}

void Simulation::load_state(const EngineState& s) {
  const std::size_t n = p_.size();
  const Particles& q = s.particles;
  if (q.size() != n) mismatch(std::to_string(q.size()) + " disks saved, " + std::to_string(n) + " here");
  const std::vector<double>* columns[] = {&q.x, &q.z, &q.vx, &q.vz, &q.omega, &q.fx, &q.fz,
                                          &q.torque, &q.radius, &q.mass, &q.inv_mass,
                                          &q.inv_inertia, &q.x0, &q.z0, &q.wall_xi[0],
                                          &q.wall_xi[1], &q.wall_xi[2], &q.wall_xi[3]};
  for (const auto* c : columns)
    if (c->size() != n) mismatch("a particle column has " + std::to_string(c->size()) + " entries");
  if (q.id.size() != n || q.flags.size() != n) mismatch("id or flags column of the wrong length");
  if (s.dt != dt_) mismatch("time step differs from the scene's dt");
  for (int b = 0; b < 2; ++b)
    if (s.xi[b].size() != s.pair_count || s.stamp[b].size() != s.pair_count)
      mismatch("spring buffers do not match the saved pair count");
  if (s.parity != 0 && s.parity != 1) mismatch("parity " + std::to_string(s.parity));
  if (gear_ != s.integrator.contains("gear4"))
    mismatch(gear_ ? "the scene uses gear4 but no Gear state was saved"
                   : "Gear state saved but the scene does not use gear4");

  p_ = q;
  for (int b = 0; b < 2; ++b) {
    xi_[b] = s.xi[b];
    stamp_[b] = s.stamp[b];
  }
  parity_ = s.parity;
  tick_ = s.tick;
  step_ = s.step;
  time_ = static_cast<double>(step_) * dt_;
  rebuilds_ = s.rebuilds;
  rebuilds_since_resort_ = s.rebuilds_since_resort;
  if (gear_) {
    const StateRecord& g = s.integrator;
    for (int k = 0; k < 3; ++k) {
      gear_state_.bx[k] = g.real_array("bx" + std::to_string(k));
      gear_state_.bz[k] = g.real_array("bz" + std::to_string(k));
    }
    for (int k = 0; k < 4; ++k) gear_state_.s[k] = g.real_array("s" + std::to_string(k));
    g.int_array("id", gear_state_.id);
  }

  // The list exactly as its last build made it: same positions, same storage order, same
  // cell grid. Not through rebuild_impl, which would harvest and re-stamp the springs.
  list_.build(p_.x0.data(), p_.z0.data(), p_.radius.data(), n, skin_, cells_);
  if (list_.pair_count() != s.pair_count || list_checksum(list_) != s.pair_checksum)
    mismatch("the neighbour list rebuilt from the saved positions has " +
             std::to_string(list_.pair_count()) + " pairs (saved: " +
             std::to_string(s.pair_count) + ") or a different pair order");
  split_work();
}

}  // namespace vibrodem
