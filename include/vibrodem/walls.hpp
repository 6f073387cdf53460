// Box and Drive: positions and velocities of the four walls at time t (docs/model.md "Box and
// drive").
#pragma once

#include <cmath>

#include "vibrodem/scene.hpp"

namespace vibrodem {

enum Wall : int { kLeft = 0, kRight = 1, kBottom = 2, kLid = 3 };

// sin x and cos x. glibc's sincos shares one argument reduction and gives the bits of its sin
// and cos (checked on 2e7 arguments, and the same trajectories); GCC 12 did not merge the two
// calls here itself. perf, BM_StepPhases N = 200: sin + cos 1.37 % of the step, sincos 1.08 %.
inline void sin_cos(double x, double& s, double& c) noexcept {
#if defined(__GLIBC__)
  ::sincos(x, &s, &c);
#else
  s = std::sin(x);
  c = std::cos(x);
#endif
}

// State of the box at one instant: side walls at -width/2 and +width/2. The
// bottom is driven; when the whole cell shakes (move_side_walls) the side walls
// and the lid (at z_bottom + height) move with it, otherwise they stay fixed
// and the lid sits at +height/2.
struct BoxState {
  double x_left, x_right, z_bottom, z_lid;
  double vz_bottom;  // velocity of the bottom
  double vz_sides;   // velocity of the side walls (vz_bottom or 0)
  double vz_lid;     // velocity of the lid (vz_bottom or 0)
};

// Distance from a disk's edge to the nearest wall of box b (not positive: it touches one).
// The minima are selects by value (b < a ? b : a, what std::min chooses): in a vectorised
// loop GCC turns std::min's reference result into selected addresses and hardware gathers.
// A NaN coordinate makes the gap NaN or leaves it to the other axis; callers test !(gap > 0).
inline double wall_gap(const BoxState& b, double x, double z, double radius) noexcept {
  const auto min_value = [](double u, double v) { return v < u ? v : u; };
  return min_value(min_value(x - b.x_left, b.x_right - x), min_value(z - b.z_bottom, b.z_lid - z)) -
         radius;
}

// z_b(t) = -Lz/2 + A(t) sin(omega t + phi), with A(t) = A min(1, t / T_ramp).
struct Drive {
  double width = 20, height = 100;
  double amplitude = 0, omega = 1, phase = 0, ramp_time = 0;
  bool move_side_walls = true;

  // The drive of a scene (amplitude from derive(), the ramp in periods of the drive).
  static Drive of(const Scene& scene, const Derived& derived) noexcept {
    Drive d;
    d.width = scene.box.width;
    d.height = scene.box.height;
    d.amplitude = derived.amplitude;
    d.omega = scene.drive.omega;
    d.phase = scene.drive.phase;
    d.ramp_time = scene.drive.ramp_periods * derived.period;
    d.move_side_walls = scene.drive.move_side_walls;
    return d;
  }

  BoxState at(double t) const noexcept {
    // A static box (amplitude 0) needs no sine.
    const bool still = amplitude == 0;
    double s = 0.0, c = 0.0;
    if (!still) sin_cos(omega * t + phase, s, c);
    double a = amplitude, da = 0;
    if (ramp_time > 0 && t < ramp_time) {
      a = amplitude * (t / ramp_time);
      da = amplitude / ramp_time;
    }
    BoxState b;
    b.x_left = -0.5 * width;
    b.x_right = 0.5 * width;
    b.z_bottom = -0.5 * height + a * s;
    b.vz_bottom = da * s + a * omega * c;
    b.z_lid = move_side_walls ? b.z_bottom + height : 0.5 * height;
    b.vz_sides = move_side_walls ? b.vz_bottom : 0.0;
    b.vz_lid = b.vz_sides;
    return b;
  }
};

}  // namespace vibrodem
