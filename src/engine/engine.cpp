// Engine: set-up from a scene, list rebuilds and the force evaluation outside the step region.
#include "vibrodem/engine/engine.hpp"

#include <algorithm>
#include <cmath>

#include "vibrodem/engine/disk_pass.hpp"
#include "vibrodem/engine/pair_pass.hpp"

namespace vibrodem {

UniformDisk UniformDisk::of(const Particles& p) noexcept {
  UniformDisk u;
  const std::size_t n = p.size();
  if (n == 0) return u;
  u.valid = true;
  for (std::size_t i = 1; i < n; ++i)
    u.valid = u.valid && p.radius[i] == p.radius[0] && p.mass[i] == p.mass[0] &&
              p.inv_mass[i] == p.inv_mass[0] && p.inv_inertia[i] == p.inv_inertia[0];
  // The same expressions as the per-pair constants of BandSplit.
  u.radius = p.radius[0];
  u.d = p.radius[0] + p.radius[0];
  u.mass = p.mass[0];
  u.inv_mass = p.inv_mass[0];
  u.inv_inertia = p.inv_inertia[0];
  u.m_eff = 1.0 / (p.inv_mass[0] + p.inv_mass[0]);
  return u;
}

namespace {

bool has_friction(const ContactParams& c) { return c.mu > 0.0 && (c.k_t > 0.0 || c.gamma_t > 0.0); }

EngineParams params_of(const Scene& s, const Derived& derived) {
  EngineParams e;
  e.dt = derived.dt;
  e.gravity = s.gravity;
  e.skin = s.neighbor.skin;
  e.max_overlap = s.safety.max_overlap;
  e.resort_every = s.neighbor.resort_every;
  e.friction = has_friction(s.contact) || has_friction(s.wall);
  e.kicks = s.time.integrator == IntegratorKind::kSemiImplicitEuler ? Kicks::kSemiImplicitEuler
            : s.time.integrator == IntegratorKind::kGear4           ? Kicks::kForcesOnly
                                                                    : Kicks::kVelocityVerlet;
  e.predict = e.kicks == Kicks::kVelocityVerlet && s.contact.onset == ContactOnset::kTouch;
  e.pair_model = LinearSpringDashpot::from(s.contact);
  e.wall_model = LinearSpringDashpot::from(s.wall);
  return e;
}

}  // namespace

void Engine::init(const Scene& scene, const Derived& derived, const std::vector<DiskSpec>& disks,
                  int threads, double start_time) {
  params = params_of(scene, derived);
  wall_sums.clear();
  wall_sums.on = scene.measure.wall_forces;
  drive = Drive::of(scene, derived);
  double r_max = 0.0;
  for (const auto& d : disks) {
    p.push_back(d.x, d.z, d.vx, d.vz, d.omega, d.diameter,
                disk_mass(scene.particles.density, d.diameter), d.tracer ? kTracer : 0);
    r_max = std::max(r_max, 0.5 * d.diameter);
  }
  const std::size_t n = p.size();
  uniform = UniformDisk::of(p);
  // The grid covers the box over its whole stroke.
  const double a = std::fabs(drive.amplitude);
  cells.configure(-0.5 * drive.width, 0.5 * drive.width, -0.5 * drive.height - a - 1.0,
                  0.5 * drive.height + a + 1.0, 2.0 * r_max + params.skin);
  springs.reserve(4 * n, 4 * n + 16);
  split.reserve(n);
  pair.d.reserve(4 * n);
  pair.m_eff.reserve(4 * n);
  pair.r_a.reserve(4 * n);
  pair.r_c.reserve(4 * n);
  mirrors.resize(n);
  // A band's list holds about 2.9 pairs per disk (hexagonal packing: 3); room for 3.5
  // before a rebuild would have to grow a batch.
  batches.assign(static_cast<std::size_t>(threads), ContactBatch{});
  for (auto& batch : batches) {
    batch.reserve(7 * n / (2 * static_cast<std::size_t>(split.bands)) + 64);
    batch.near_wall.assign(n + 1, 0);
  }
  rebuild(true, springs.clock);
  rebuilds = 0;
  // Forces at the start time for the first half kick; the springs are not advanced by it.
  const Fault f = evaluate_forces(start_time, false);
  if (f.any()) throw_fault(f, 0, start_time, params.max_overlap);
}

void Engine::rebuild(bool resort, SpringClock c) {
  const std::size_t n = p.size();
  if (params.friction) springs.harvest(list, p.id, c);
  if (resort) {
    cells.build(p.x.data(), p.z.data(), n);
    p.permute(cells.order(), scratch_d, scratch_i, scratch_u8);
    mirrors.fill(p, 0, n, params.predict ? 0.5 * params.dt : 0.0);
    rebuilds_since_resort = 0;
  }
  list.build(p.x.data(), p.z.data(), p.radius.data(), n, params.skin, cells);
  springs.attach(list, p.id, c, params.friction);
  std::copy(p.x.begin(), p.x.end(), p.x0.begin());
  std::copy(p.z.begin(), p.z.end(), p.z0.begin());
  split_bands();
  ++rebuilds;
  ++rebuilds_since_resort;
}

void Engine::split_bands() {
  split.build(list, p, pair, scratch_i);
  for (auto& batch : batches) batch.resize(split.max_band_pairs);
}

Fault Engine::evaluate_forces(double time, bool commit) {
  Fault fault;
  double unused = 0.0;
  const BoxState box = drive.at(time);
  mirrors.fill(p, 0, p.size());
  mark_near_walls(*this, 0, split.bands, time);
  with_features(params.friction, commit, false, Kicks::kForcesOnly, [&](auto f, auto i) {
    using F = decltype(f);
    pair_pass<F>(*this, 0, split.bands, springs.clock, batches[0], fault);
    disk_pass<F, decltype(i)>(*this, 0, split.bands, box, box, batches[0].near_wall.data(), fault,
                              unused, commit && wall_sums.on);
  });
  if (params.friction && commit) springs.clock.advance();
  return fault;
}

std::size_t Engine::bytes() const noexcept {
  std::size_t batch_bytes = 0;
  for (const auto& batch : batches) batch_bytes += sizeof(ContactBatch) + batch.bytes();
  return p.bytes() + cells.bytes() + list.bytes() + springs.bytes() +
         (pair.d.capacity() + pair.m_eff.capacity() + pair.r_a.capacity() + pair.r_c.capacity()) *
             sizeof(double) +
         mirrors.bytes() + split.bytes() + batch_bytes;
}

}  // namespace vibrodem
