// The start-up trap (docs/lammps.md), as physics: crystal A spanning the box exactly, static
// frictional side walls, the plate starting from its lowest point (drive.phase = -pi/2, as in
// the LAMMPS comparison), Gamma = 2, 400 disks. The locked crystal is squeezed and breaks: the
// bed's centre of mass shoots up at 8.5 sqrt(g sigma) (the plate's peak speed is 2) at t ~ 1.8.
// With particles.wall_gap = 0.05 the start is an ordinary one (peak 2.13 measured with the
// classic onset and no ramp before the defaults followed examples/default.toml; 2.28 now).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "vibrodem/initial_state.hpp"
#include "vibrodem/scene.hpp"
#include "vibrodem/simulation.hpp"

namespace vibrodem {
namespace {

double peak_centre_of_mass_speed(const std::vector<std::string>& overrides) {
  const Scene s = parse_scene(
      "[drive]\ngamma = 2.0\nphase = -1.5707963267948966\nmove_side_walls = false\nramp_periods = "
      "0\n"
      // The unperturbed crystal of the LAMMPS comparison: with the default jitter (1e-3) the
      // gap crystal's start peaks at 3.6 instead of 2.3, the start-up amplifying any difference.
      "[particles]\ncount = 400\njitter = 0\n[time]\nduration = 3.0\n",
      "trap.toml", overrides);
  Simulation sim(s, make_initial_disks(s, 1), 1);
  double peak = 0.0;
  while (sim.time() < 3.0) {
    sim.advance(500);
    const Particles& p = sim.particles();
    double vz = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) vz += p.vz[i];
    peak = std::max(peak, vz / static_cast<double>(p.size()));
  }
  return peak;
}

TEST(StartupTrap, LockedCrystalBreaksAndTheGapAvoidsIt) {
  // The classic onset (contact.onset = "step", LAMMPS's rule, as in the comparison).
  const double locked =
      peak_centre_of_mass_speed({"particles.allow_locked_crystal=true", "contact.onset='step'"});
  const double gap = peak_centre_of_mass_speed({"particles.wall_gap=0.05", "contact.onset='step'"});
  std::printf(
      "  peak centre-of-mass vz in 0 < t < 3, step onset: locked %.2f, wall_gap 0.05: %.2f\n",
      locked, gap);
  EXPECT_GT(locked, 6.0);
  EXPECT_LT(gap, 3.0);
  // The default onset ("touch"): measured 7.05 locked and 3.07 with the gap (Release); the
  // gap at least halves the peak.
  const double locked_t = peak_centre_of_mass_speed({"particles.allow_locked_crystal=true"});
  const double gap_t = peak_centre_of_mass_speed({"particles.wall_gap=0.05"});
  std::printf("  touch onset: locked %.2f, wall_gap 0.05: %.2f\n", locked_t, gap_t);
  EXPECT_GT(locked_t, 6.0);
  EXPECT_LT(gap_t, 0.5 * locked_t);
}

}  // namespace
}  // namespace vibrodem
