// A crystal bed in an undriven box stays at rest.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "test_support.hpp"
#include "vibrodem/initial_state.hpp"
#include "vibrodem/simulation.hpp"

namespace vibrodem {
namespace {

// Crystal A, 200 disks (10 rows), static box, gravity 1, paper's contact values, 20000
// steps (t = 0.89). The lattice only settles by the elastic compression under its own
// weight (overlaps ~ 10 m g / k_n = 1e-5 at the bottom; the lattice is built touching,
// so the compression wave moves disks at up to ~ g * 10 / w_n ~ 1e-2). Measured (Release):
// max |v| 1.03e-2 over the run, 4.0e-4 at the end, max |omega| 7.1e-3 (5.0e-4 at the end),
// max displacement 9.1e-5. Bounds: displacement < 1e-3 (the brief's), max |v| < 5e-2,
// at the end max |v| < 2e-3 and max |omega| < 5e-3.
TEST(BedAtRest, CrystalAInStaticBoxStaysPut) {
  Scene s;
  s.particles.init = InitKind::kCrystalA;
  s.particles.count = 200;
  validate_scene(s);
  Simulation sim(s, make_initial_disks(s, 1), 1);
  const Snapshot start = sim.snapshot();
  double max_v = 0.0, max_disp = 0.0, max_omega = 0.0;
  for (int chunk = 0; chunk < 200; ++chunk) {
    sim.advance(100);
    const Snapshot now = sim.snapshot();
    for (std::size_t i = 0; i < now.size(); ++i) {
      max_v = std::max(max_v, std::hypot(now.vx[i], now.vz[i]));
      max_omega = std::max(max_omega, std::fabs(now.omega[i]));
      max_disp = std::max(max_disp, std::hypot(now.x[i] - start.x[i], now.z[i] - start.z[i]));
    }
  }
  const Snapshot end = sim.snapshot();
  double end_v = 0.0, end_omega = 0.0;
  for (std::size_t i = 0; i < end.size(); ++i) {
    end_v = std::max(end_v, std::hypot(end.vx[i], end.vz[i]));
    end_omega = std::max(end_omega, std::fabs(end.omega[i]));
  }
  std::printf("  bed at rest: max |v| %.3e (end %.3e), max |omega| %.3e (end %.3e), max displacement %.3e\n", max_v,
              end_v, max_omega, end_omega, max_disp);
  EXPECT_EQ(sim.step_count(), 20000);
  EXPECT_LT(max_disp, 1e-3);
  EXPECT_LT(max_v, 5e-2);
  EXPECT_LT(end_v, 2e-3);
  EXPECT_LT(end_omega, 5e-3);
}

}  // namespace
}  // namespace vibrodem
