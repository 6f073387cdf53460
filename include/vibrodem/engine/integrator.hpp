// Integrators of the time step as static policies of the disk pass and the step region.
#pragma once

namespace vibrodem {

// The kick of velocity v by force f over time h, v + f/m h: the one formula of every kick
// (disk pass, opening and closing kicks of a batch), for doubles and Eigen arrays alike.
template <class V, class F, class M>
inline auto kicked(const V& v, const F& f, const M& inv_m, double h) {
  return v + f * inv_m * h;
}

// Velocity Verlet (kick-drift-kick): v += F dt/2m, x += v dt, F(x, v), v += F dt/2m.
// The damping and friction forces depend on velocity. With EngineParams::predict
// (contact.onset = "touch") they see v(t + dt/2) + dt/2 a(t), the velocity at the force's
// time predicted with the acceleration of the step before: the scheme stays explicit and is
// second order with damping too (tests/unit/test_integrators.cpp). Otherwise they see the
// half-step velocity v(t + dt/2), first order in the damping term. The tangential spring
// advances once per step, inside the force evaluation, with the same velocity. Within a batch
// of steps the closing half kick of one step and the opening half kick of the next run in
// the disk pass, as two separate additions: the same bits as stepping one at a time.
struct VelocityVerlet {
  static constexpr int kKicks = 2;  // kicks in a disk pass
  static constexpr bool kClosingKick = true;
  static double kick_time(double dt) noexcept { return 0.5 * dt; }
};

// Semi-implicit (symplectic) Euler: v += F(x, v) dt/m, x += v dt.
struct SemiImplicitEuler {
  static constexpr int kKicks = 1;
  static constexpr bool kClosingKick = false;
  static double kick_time(double dt) noexcept { return dt; }
};

// Forces only: the disk pass adds the cross shares and the walls and moves nothing (the
// start-up force evaluation, the Gear integrator's, the last step of a batch).
struct ForcesOnly {
  static constexpr int kKicks = 0;
  static constexpr bool kClosingKick = false;
  static double kick_time(double dt) noexcept { return 0.5 * dt; }
};

// Gear's predictor-corrector (time.integrator = "gear4") is not a policy of the disk pass:
// it moves the disks itself around a ForcesOnly evaluation (engine/gear.hpp).

}  // namespace vibrodem
