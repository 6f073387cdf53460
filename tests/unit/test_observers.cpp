// Observers fed constructed trajectories with known answers, and one short driven run with all of them on.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "vibrodem/observers/local_order.hpp"
#include "vibrodem/observers/neighbor_search.hpp"
#include "vibrodem/observers/observer_set.hpp"
#include "vibrodem/observers/phase_schedule.hpp"
#include "vibrodem/observers/slip_observer.hpp"
#include "vibrodem/observers/temperature_observer.hpp"
#include "vibrodem/observers/tracer_observer.hpp"
#include "vibrodem/particles.hpp"
#include "vibrodem/driver/run.hpp"
#include "vibrodem/scene.hpp"

namespace vibrodem {
namespace {

constexpr double kPi = 3.14159265358979323846;
const double kRowHeight = std::sqrt(3.0) / 2.0;

// Unit disks (diameter 1, mass 1) at the given centres, at rest.
Snapshot disks(const std::vector<std::pair<double, double>>& centres, double box_width = 0.0) {
  Snapshot s;
  s.box_width = box_width;
  for (const auto& [x, z] : centres) {
    s.x.push_back(x);
    s.z.push_back(z);
    s.vx.push_back(0.0);
    s.vz.push_back(0.0);
    s.omega.push_back(0.0);
    s.radius.push_back(0.5);
    s.mass.push_back(1.0);
    s.flags.push_back(0);
  }
  return s;
}

// Hexagonal lattice of touching unit disks, close-packed rows horizontal: row r at
// z = 0.5 + r sqrt(3)/2, x = -4.75 + i + (r odd ? 0.5 : 0), i < columns. With
// columns = 10 in a box of width 10 every row covers all ten unit columns.
std::vector<std::pair<double, double>> hex_lattice(int columns, int rows) {
  std::vector<std::pair<double, double>> c;
  for (int r = 0; r < rows; ++r)
    for (int i = 0; i < columns; ++i)
      c.emplace_back(-4.75 + i + (r % 2 ? 0.5 : 0.0), 0.5 + r * kRowHeight);
  return c;
}

std::vector<std::pair<double, double>> square_lattice(int columns, int rows) {
  std::vector<std::pair<double, double>> c;
  for (int r = 0; r < rows; ++r)
    for (int i = 0; i < columns; ++i) c.emplace_back(-0.5 * columns + 0.5 + i, 0.5 + r);
  return c;
}

// --- PhaseSchedule ----------------------------------------------------------

TEST(PhaseSchedule, PhaseZeroIsWhereTheDriveSineArgumentIsZero) {
  const double omega = 2.0, phi = 0.5 * kPi, dt = 1e-4;
  const PhaseSchedule sch(omega, phi, dt, 8, 0.0);
  ASSERT_TRUE(sch.valid());
  const double period = 2 * kPi / omega;
  EXPECT_NEAR(sch.period(), period, 1e-15);
  // omega t + phi = 2 pi at the first phase 0: t = (2 pi - pi/2) / omega.
  EXPECT_NEAR(sch.time_of(0, 0), 1.5 * kPi / omega, 1e-12);
  for (int k = 0; k < 8; ++k) {
    const double arg = omega * sch.time_of(3, k) + phi;
    EXPECT_NEAR(std::remainder(arg - 2 * kPi * k / 8.0, 2 * kPi), 0.0, 1e-12) << k;
    EXPECT_EQ(sch.step_of(3, k), std::llround(sch.time_of(3, k) / dt));
  }
  EXPECT_NEAR(sch.time_of(1, 4) - sch.time_of(0, 0), 1.5 * period, 1e-12);
}

TEST(PhaseSchedule, StartsAtTheFirstPhaseZeroAfterTheTransient) {
  const double period = 2 * kPi;
  EXPECT_NEAR(PhaseSchedule(1.0, 0.0, 1e-3, 4, 0.0).time_of(0, 0), 0.0, 1e-15);
  EXPECT_NEAR(PhaseSchedule(1.0, 0.0, 1e-3, 4, 2.0).time_of(0, 0), 2 * period, 1e-12);
  EXPECT_NEAR(PhaseSchedule(1.0, 0.0, 1e-3, 4, 1.25).time_of(0, 0), 2 * period, 1e-12);
  // Start phase pi/2: phase 0 falls at 3/4 period, 1 3/4, ...
  EXPECT_NEAR(PhaseSchedule(1.0, 0.5 * kPi, 1e-3, 4, 1.0).time_of(0, 0), 1.75 * period, 1e-12);
  EXPECT_FALSE(PhaseSchedule(0.0, 0.0, 1e-3, 4, 0.0).valid());
}

// --- NeighborSearch and the free surface ------------------------------------

TEST(NeighborSearch, MatchesBruteForce) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> ux(-5.0, 5.0), uz(0.0, 12.0);
  std::vector<std::pair<double, double>> c;
  for (int i = 0; i < 300; ++i) c.emplace_back(ux(rng), uz(rng));
  const Snapshot s = disks(c, 10.0);
  NeighborSearch search;
  for (double cutoff : {0.6, 1.2, 2.5}) {
    search.build(s, cutoff);
    for (std::size_t i = 0; i < s.size(); ++i) {
      std::vector<int> expected, got;
      for (std::size_t j = 0; j < s.size(); ++j)
        if (j != i && std::hypot(s.x[i] - s.x[j], s.z[i] - s.z[j]) < cutoff)
          expected.push_back(static_cast<int>(j));
      for (std::int32_t e = search.start()[i]; e < search.start()[i + 1]; ++e)
        got.push_back(search.list()[static_cast<std::size_t>(e)]);
      std::sort(got.begin(), got.end());
      ASSERT_EQ(got, expected) << "disk " << i << " cutoff " << cutoff;
    }
  }
}

TEST(FreeSurface, IsTheTopRowOfALatticeAndIgnoresAFewFlyingDisks) {
  std::vector<double> scratch;
  auto c = hex_lattice(10, 30);
  EXPECT_NEAR(free_surface_height(disks(c, 10.0), 1.0, scratch), 0.5 + 29 * kRowHeight, 1e-12);
  c.emplace_back(0.3, 80.0);  // thrown far above the bed
  c.emplace_back(3.3, 60.0);
  EXPECT_NEAR(free_surface_height(disks(c, 10.0), 1.0, scratch), 0.5 + 29 * kRowHeight, 1e-12);
}

// --- Tracers ----------------------------------------------------------------

// Tracer disks at the given heights (x spread along the line), the plate at z_bottom.
Snapshot tracer_line(const std::vector<double>& heights, double z_bottom) {
  std::vector<std::pair<double, double>> c;
  for (std::size_t i = 0; i < heights.size(); ++i) c.emplace_back(-4.5 + i, heights[i]);
  c.emplace_back(0.0, z_bottom + 0.5);  // one non-tracer disk on the plate
  Snapshot s = disks(c, 10.0);
  for (std::size_t i = 0; i < heights.size(); ++i) s.flags[i] = kTracer;
  s.z_bottom = z_bottom;
  return s;
}

TEST(TracerObserver, ConvectionIsTheMeanVarianceOfTracerHeightsAtPhaseZero) {
  TracerObserver obs(4);
  // Cycle 0: heights 0..4, variance 2. Cycle 1: 0, 2, ..., 8, variance 8. s_c^2 = 5.
  // Other phases carry wildly different heights: they must not enter s_c.
  for (int cycle = 0; cycle < 2; ++cycle)
    for (int k = 0; k < 4; ++k) {
      const double scale = k == 0 ? (cycle == 0 ? 1.0 : 2.0) : 100.0;
      obs.sample(tracer_line({0 * scale, 1 * scale, 2 * scale, 3 * scale, 4 * scale}, -10.0), k, cycle);
    }
  EXPECT_EQ(obs.tracer_count(), 5u);
  EXPECT_EQ(obs.variance_cycles(), 2);
  EXPECT_NEAR(obs.s_c(), std::sqrt(5.0), 1e-12);
  EXPECT_TRUE(obs.convecting());  // sqrt 5 > sigma = 1
}

TEST(TracerObserver, FlatLineDoesNotConvect) {
  TracerObserver obs(1);
  for (int cycle = 0; cycle < 3; ++cycle) obs.sample(tracer_line({5, 5, 5, 5.5}, 0.0), 0, cycle);
  // Variance of {5, 5, 5, 5.5} = 3/64.
  EXPECT_NEAR(obs.s_c(), std::sqrt(3.0 / 64.0), 1e-12);
  EXPECT_FALSE(obs.convecting());
}

// A bed of 10 x 20 hex rows riding on the plate z_b = -20 + A sin(2 pi k / N_k),
// row 9 the tracers; lift[k] added to every disk at phase k.
Snapshot riding_bed(int k, int phases, double amplitude, double lift) {
  const double zb = -20.0 + amplitude * std::sin(2 * kPi * k / phases);
  auto c = hex_lattice(10, 20);
  for (auto& p : c) p.second += zb + lift;
  Snapshot s = disks(c, 10.0);
  for (std::size_t i = 90; i < 100; ++i) s.flags[i] = kTracer;
  s.z_bottom = zb;
  s.step = k;
  return s;
}

TEST(TracerObserver, ComovingBedHasNoBouncingAndNoSlip) {
  const int phases = 8;
  Scene scene;
  scene.measure.tracers = scene.measure.slip = true;
  scene.measure.phases_per_period = phases;
  scene.measure.surface_depth = 5.0;
  ObserverSet set(scene, 1e-3);
  for (int cycle = 0; cycle < 3; ++cycle)
    for (int k = 0; k < phases; ++k) set.sample(riding_bed(k, phases, 1.7, 0.0), k, cycle);
  const TracerObserver& tr = *set.tracers();
  EXPECT_EQ(tr.complete_cycles(), 3);
  EXPECT_LT(tr.s_b(), 1e-12);
  EXPECT_FALSE(tr.bouncing());
  EXPECT_LT(tr.s_c(), 1e-12);  // the tracers are one lattice row
  const SlipObserver& sl = *set.slip();
  EXPECT_EQ(sl.periods(), 2);
  EXPECT_EQ(sl.p_s(), 0.0);
  EXPECT_GT(sl.mean_bulk(), 0.0);
}

TEST(TracerObserver, BedLiftedOffThePlateBouncesByTheExpectedAmount) {
  const int phases = 8;
  const std::vector<double> lift = {0.0, 0.0, 0.1, 0.4, 0.6, 0.3, 0.0, 0.0};
  TracerObserver obs(phases);
  // Cycle 0 lifts by lift[k], cycle 1 by 2 lift[k], so s(k) = 1.5 lift[k] + const.
  for (int cycle = 0; cycle < 2; ++cycle)
    for (int k = 0; k < phases; ++k) {
      const double scale = cycle == 0 ? 1.0 : 2.0;
      obs.sample(riding_bed(k, phases, 2.0, scale * lift[static_cast<std::size_t>(k)]), k, cycle);
    }
  // An incomplete third cycle does not count.
  obs.sample(riding_bed(0, phases, 2.0, 5.0), 0, 2);
  double mean = 0.0;
  for (double h : lift) mean += 1.5 * h / phases;
  double var = 0.0;
  for (double h : lift) var += (1.5 * h - mean) * (1.5 * h - mean) / phases;
  EXPECT_EQ(obs.complete_cycles(), 2);
  EXPECT_NEAR(obs.s_b(), std::sqrt(var), 1e-12);
  EXPECT_GT(obs.s_b(), 1.0 / 30.0);
  EXPECT_TRUE(obs.bouncing());
  const auto profile = obs.profile();
  ASSERT_EQ(profile.size(), 8u);
  // Height of row 9 above the plate, plus the lift.
  const double rest = 0.5 + 9 * kRowHeight;
  for (int k = 0; k < phases; ++k)
    EXPECT_NEAR(profile[static_cast<std::size_t>(k)], rest + 1.5 * lift[static_cast<std::size_t>(k)], 1e-12);
}

// --- Temperature ------------------------------------------------------------

TEST(TemperatureObserver, IsTheFluctuationEnergyPerDiskAveragedOverSamples) {
  Snapshot s = disks({{0, 0}, {1, 0}, {2, 0}, {3, 0}});
  // Velocities about a drift (3, -1): fluctuations (+-1, 0) and (0, +-2).
  const double vx[] = {4, 2, 3, 3}, vz[] = {-1, -1, 1, -3};
  for (std::size_t i = 0; i < 4; ++i) {
    s.vx[i] = vx[i];
    s.vz[i] = vz[i];
  }
  // sum 1/2 |dv|^2 = 1/2 (1 + 1 + 4 + 4) = 5 over 4 disks.
  EXPECT_NEAR(TemperatureObserver::instantaneous(s), 1.25, 1e-14);
  TemperatureObserver obs(2.0);
  obs.sample(s, 0, 0);
  for (auto& v : s.vx) v *= 0.0;
  for (auto& v : s.vz) v = 7.0;  // rigid motion: no temperature
  obs.sample(s, 1, 0);
  EXPECT_EQ(obs.samples(), 2);
  EXPECT_NEAR(obs.t_g(), 0.625, 1e-14);
  EXPECT_NEAR(obs.t_g_star(), 0.625 / 2.0, 1e-14);  // m = sigma = 1, g = 2
  EXPECT_EQ(TemperatureObserver(0.0).reference_gravity(), 1.0);
}

TEST(TemperatureObserver, UsesTheMassWeightedCentreOfMassVelocity) {
  Snapshot s = disks({{0, 0}, {1, 0}});
  s.mass = {1.0, 3.0};
  s.vx = {4.0, 0.0};  // v_cm = 1: fluctuations 3 and -1
  EXPECT_NEAR(TemperatureObserver::instantaneous(s), 0.5 * (1.0 * 9.0 + 3.0 * 1.0) / 2.0, 1e-14);
}

// --- Local order ------------------------------------------------------------

TEST(LocalOrder, HexagonalLatticeHasPsi6OneAndSquareLatticePsi4One) {
  const LocalOrder hex = compute_local_order(disks(hex_lattice(10, 10), 10.0), 1.2, 0.7, 0.7);
  ASSERT_EQ(hex.size(), 100u);
  int interior = 0;
  for (std::size_t i = 0; i < hex.size(); ++i) {
    EXPECT_NEAR(hex.psi6[i], 1.0, 1e-12) << i;  // every bond of the lattice is a multiple of 60 deg
    EXPECT_EQ(hex.order_class[i], OrderClass::kHexagonal);
    if (hex.neighbors[i] == 6) {
      ++interior;
      EXPECT_NEAR(hex.psi4[i], 0.0, 1e-12) << i;
    }
  }
  EXPECT_EQ(interior, 8 * 8);  // rows 1..8, eight disks of each
  EXPECT_EQ(hex.hexagonal_fraction, 1.0);

  const LocalOrder sq = compute_local_order(disks(square_lattice(8, 8)), 1.2, 0.7, 0.7);
  for (std::size_t i = 0; i < sq.size(); ++i) {
    EXPECT_NEAR(sq.psi4[i], 1.0, 1e-12) << i;
    if (sq.neighbors[i] == 4) {
      EXPECT_NEAR(sq.psi6[i], 0.0, 1e-12) << i;
    }
    EXPECT_EQ(sq.order_class[i], OrderClass::kSquare) << i;
  }
  EXPECT_EQ(sq.square_fraction, 1.0);
  EXPECT_EQ(sq.hexagonal_fraction, 0.0);
}

TEST(LocalOrder, RotationInvariantAndDisorderedWhenIsolated) {
  auto c = hex_lattice(6, 6);
  const double a = 0.37;
  for (auto& p : c) p = {std::cos(a) * p.first - std::sin(a) * p.second, std::sin(a) * p.first + std::cos(a) * p.second};
  c.emplace_back(100.0, 100.0);  // no neighbour
  const LocalOrder o = compute_local_order(disks(c), 1.2, 0.7, 0.7);
  for (std::size_t i = 0; i + 1 < o.size(); ++i) EXPECT_NEAR(o.psi6[i], 1.0, 1e-12);
  EXPECT_EQ(o.neighbors.back(), 0);
  EXPECT_EQ(o.psi6.back(), 0.0);
  EXPECT_EQ(o.order_class.back(), OrderClass::kDisordered);
  EXPECT_NEAR(o.disordered_fraction, 1.0 / 37.0, 1e-15);
}

// --- Slip -------------------------------------------------------------------

// Brute-force oracle of the slip rule: bulk disk i slipped when its displacement
// relative to >= min_neighbors of its t0 neighbours (centres within cutoff) exceeds thr.
std::vector<std::uint8_t> expected_slips(const Snapshot& s0, const Snapshot& s1,
                                         const std::vector<bool>& bulk, const SlipParams& p) {
  std::vector<std::uint8_t> out(s0.size(), 0);
  for (std::size_t i = 0; i < s0.size(); ++i) {
    if (!bulk[i]) continue;
    int moved = 0;
    for (std::size_t j = 0; j < s0.size(); ++j) {
      if (j == i || std::hypot(s0.x[i] - s0.x[j], s0.z[i] - s0.z[j]) >= p.cutoff) continue;
      const double dx = (s1.x[i] - s1.x[j]) - (s0.x[i] - s0.x[j]);
      const double dz = (s1.z[i] - s1.z[j]) - (s0.z[i] - s0.z[j]);
      if (std::hypot(dx, dz) > p.threshold) ++moved;
    }
    out[i] = moved >= p.min_neighbors;
  }
  return out;
}

TEST(SlipObserver, BulkExcludesTheDisksWithinSurfaceDepthOfTheMeasuredSurface) {
  // 30 hex rows: surface at row 29; bulk rows r with (29 - r) sqrt(3)/2 > 10: r <= 17.
  SlipParams p;
  p.surface_depth = 10.0;
  SlipObserver obs(p);
  auto c = hex_lattice(10, 30);
  c.emplace_back(0.2, 70.0);  // a disk thrown above the bed moves neither surface nor bulk
  obs.sample(disks(c, 10.0), 0, 0);
  int rows = 0;
  for (int r = 0; r < 30; ++r) rows += (29 - r) * kRowHeight > p.surface_depth;
  EXPECT_EQ(rows, 18);
  EXPECT_NEAR(obs.reference_surface(), 0.5 + 29 * kRowHeight, 1e-12);
  EXPECT_EQ(obs.reference_bulk(), static_cast<std::size_t>(10 * rows));
  // Phases other than 0 neither reference nor count.
  obs.sample(disks(c, 10.0), 3, 0);
  EXPECT_EQ(obs.periods(), 0);
}

TEST(SlipObserver, ShearOfTheUpperHalfSlipsExactlyTheRowsAtTheShearPlane) {
  SlipParams p;  // threshold 0.2, >= 2 neighbours, cutoff 1.2
  p.surface_depth = 10.0;
  const Snapshot s0 = disks(hex_lattice(10, 30), 10.0);
  Snapshot s1 = s0;
  for (std::size_t i = 0; i < s1.size(); ++i)
    if (i / 10 >= 9) s1.x[i] += 0.5;  // rows 9 and up slide by half a diameter
  SlipObserver obs(p);
  obs.sample(s0, 0, 0);
  obs.sample(s1, 0, 1);
  ASSERT_EQ(obs.periods(), 1);
  EXPECT_EQ(obs.last_bulk(), 180);

  std::vector<bool> bulk(s0.size());
  for (std::size_t i = 0; i < s0.size(); ++i) bulk[i] = i / 10 <= 17;
  const auto expected = expected_slips(s0, s1, bulk, p);
  EXPECT_EQ(obs.last_slipped(), expected);
  // By hand: rows 8 and 9 each have two bonds across the plane, except one end disk
  // per row that has a single one: 9 + 9 slips of 180.
  int count = 0;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    count += expected[i];
    if (expected[i]) {
      EXPECT_TRUE(i / 10 == 8 || i / 10 == 9) << i;
    }
  }
  EXPECT_EQ(count, 18);
  EXPECT_NEAR(obs.p_s(), 0.1, 1e-15);
}

TEST(SlipObserver, OneBondAcrossThePlaneIsNotASlip) {
  // In a square lattice a disk has one bond across a horizontal shear plane: no slip.
  SlipParams p;
  p.surface_depth = 3.0;
  const Snapshot s0 = disks(square_lattice(10, 20), 10.0);
  Snapshot s1 = s0;
  for (std::size_t i = 0; i < s1.size(); ++i)
    if (i / 10 >= 6) s1.x[i] += 0.5;
  SlipObserver obs(p);
  obs.sample(s0, 0, 0);
  obs.sample(s1, 0, 1);
  EXPECT_EQ(obs.last_bulk(), 160);  // rows with 19.5 - z > 3: rows 0..15
  EXPECT_EQ(obs.p_s(), 0.0);
}

TEST(SlipObserver, RandomDisplacementsMatchTheBruteForceRule) {
  SlipParams p;
  p.surface_depth = 4.0;
  std::mt19937_64 rng(11);
  std::normal_distribution<double> kick(0.0, 0.15);
  Snapshot s0 = disks(hex_lattice(10, 16), 10.0);
  for (std::size_t i = 0; i < s0.size(); ++i) {
    s0.x[i] += 0.05 * kick(rng);
    s0.z[i] += 0.05 * kick(rng);
  }
  SlipObserver obs(p);
  obs.sample(s0, 0, 0);
  std::vector<double> scratch;
  const double cut = free_surface_height(s0, 1.0, scratch) - p.surface_depth;
  std::vector<bool> bulk(s0.size());
  std::size_t nbulk = 0;
  for (std::size_t i = 0; i < s0.size(); ++i) {
    bulk[i] = s0.z[i] < cut;
    if (bulk[i]) ++nbulk;
  }
  Snapshot s1 = s0;
  for (std::size_t i = 0; i < s1.size(); ++i) {
    s1.x[i] += kick(rng) + 3.0;  // and a rigid shift of the whole bed, which does not count
    s1.z[i] += kick(rng) - 1.0;
  }
  obs.sample(s1, 0, 1);
  const auto expected = expected_slips(s0, s1, bulk, p);
  EXPECT_EQ(obs.last_slipped(), expected);
  int count = 0;
  for (auto e : expected) count += e;
  EXPECT_GT(count, 0);
  EXPECT_LT(count, static_cast<int>(nbulk));
  EXPECT_NEAR(obs.p_s(), static_cast<double>(count) / nbulk, 1e-15);
}

TEST(SlipObserver, StandardErrorOverPeriods) {
  SlipParams p;
  p.surface_depth = 10.0;
  const Snapshot s0 = disks(hex_lattice(10, 30), 10.0);
  Snapshot sheared = s0;
  for (std::size_t i = 0; i < sheared.size(); ++i)
    if (i / 10 >= 9) sheared.x[i] += 0.5;
  SlipObserver obs(p);
  obs.sample(s0, 0, 0);
  obs.sample(sheared, 0, 1);  // p_s = 0.1
  obs.sample(sheared, 0, 2);  // nothing moved: 0
  ASSERT_EQ(obs.periods(), 2);
  EXPECT_NEAR(obs.p_s(), 0.05, 1e-15);
  // Sample sd of {0.1, 0} is 0.1/sqrt 2; over sqrt 2: 0.05.
  EXPECT_NEAR(obs.p_s_stderr(), 0.05, 1e-15);
}

// --- ObserverSet ------------------------------------------------------------

TEST(ObserverSet, AllOffIsInactiveAndReportsNulls) {
  Scene scene;
  ObserverSet set(scene, 1e-3, 100000);
  EXPECT_FALSE(set.active());
  EXPECT_EQ(set.next_sample_step(), ObserverSet::kNever);
  nlohmann::ordered_json j;
  set.summary(j);
  for (const char* key : {"s_c", "s_b", "convecting", "bouncing", "T_g_star", "p_s", "p_s_stderr",
                          "slip_periods", "hexagonal_fraction"}) {
    ASSERT_TRUE(j["observables"].contains(key)) << key;
    EXPECT_TRUE(j["observables"][key].is_null()) << key;
  }
}

TEST(ObserverSet, ScheduleWalksThePhasesOfEachCycle) {
  Scene scene;
  scene.measure.temperature = true;
  scene.measure.phases_per_period = 4;
  scene.measure.transient_periods = 1.0;
  scene.drive.omega = 1.0;
  const double dt = 1e-3;
  ObserverSet set(scene, dt);
  ASSERT_TRUE(set.active());
  const Snapshot s = disks({{0, 0}, {1, 0}});
  std::vector<std::int64_t> steps;
  for (int n = 0; n < 6; ++n) {
    steps.push_back(set.next_sample_step());
    set.sample(s, set.next_phase(), set.next_cycle());
  }
  EXPECT_EQ(set.next_phase(), 2);
  EXPECT_EQ(set.next_cycle(), 1);
  const double p = 2 * kPi;
  for (int n = 0; n < 6; ++n) EXPECT_EQ(steps[static_cast<std::size_t>(n)], std::llround((p + n * p / 4) / dt)) << n;
}

// --- One short driven run ---------------------------------------------------

TEST(ObserverRun, DrivenBedWithAllObserversWritesEveryKey) {
  const std::string text = R"(
[box]
width = 10
height = 40
[drive]
gamma = 2.5
omega = 1.0
[particles]
count = 100
init = "crystal-a"
[time]
periods = 3.45
steps_per_contact = 10
[measure]
tracers = true
temperature = true
slip = true
order = true
phases_per_period = 8
transient_periods = 1
surface_depth = 3
)";
  const Scene scene = parse_scene(text, "observers_run.toml");
  const auto dir = std::filesystem::temp_directory_path();
  const std::string h5 = (dir / ("vibrodem_observers_" + std::to_string(::getpid()) + ".h5")).string();
  RunOptions opt;
  opt.quiet = true;
  opt.output = h5;
  const RunResult r = run_scene(scene, opt);
  ASSERT_TRUE(r.error.empty()) << r.error;
  const auto j = nlohmann::ordered_json::parse(r.summary_json);
  ASSERT_TRUE(j.contains("observables"));
  const auto& o = j["observables"];
  for (const char* key : {"s_c", "s_b", "convecting", "bouncing", "T_g_star", "p_s", "p_s_stderr",
                          "slip_periods", "hexagonal_fraction", "square_fraction",
                          "disordered_fraction", "bulk_disks", "tracer_count", "cycles"}) {
    ASSERT_TRUE(o.contains(key)) << key;
    EXPECT_FALSE(o[key].is_null()) << key;
  }
  // Measured cycles start at t = 2 pi (phase 0 after one transient period) and run to
  // 3.45 periods: phase 0 of cycles 0, 1, 2 and phases 1-3 of cycle 2; complete cycles 0
  // and 1; 2 slip periods.
  EXPECT_EQ(o["cycles"].get<int>(), 3);
  EXPECT_EQ(o["complete_cycles"].get<int>(), 2);
  EXPECT_EQ(o["slip_periods"].get<int>(), 2);
  EXPECT_EQ(o["samples"].get<int>(), 2 * 8 + 4);
  EXPECT_GT(o["tracer_count"].get<int>(), 0);
  EXPECT_GT(o["T_g_star"].get<double>(), 0.0);
  EXPECT_GE(o["p_s"].get<double>(), 0.0);
  EXPECT_LE(o["p_s"].get<double>(), 1.0);
  EXPECT_GT(o["bulk_disks"].get<double>(), 0.0);
  const double fractions = o["hexagonal_fraction"].get<double>() + o["square_fraction"].get<double>() +
                           o["disordered_fraction"].get<double>();
  EXPECT_NEAR(fractions, 1.0, 1e-12);
  std::printf("observables: %s\n", o.dump().c_str());
  if (std::filesystem::exists("/usr/bin/h5ls")) {
    FILE* pipe = ::popen(("/usr/bin/h5ls -r '" + h5 + "'").c_str(), "r");
    ASSERT_NE(pipe, nullptr);
    std::string listing;
    char buf[4096];
    std::size_t got;
    while ((got = std::fread(buf, 1, sizeof buf, pipe)) > 0) listing.append(buf, got);
    ::pclose(pipe);
    for (const char* name : {"/observables/tracers/variance", "/observables/tracers/profile",
                             "/observables/temperature/T_g_star", "/observables/slip/p_s",
                             "/observables/order/hexagonal_fraction", "/observables/summary/s_b"})
      EXPECT_NE(listing.find(name), std::string::npos) << name << "\n" << listing;
  }
  std::filesystem::remove(h5);
}

}  // namespace
}  // namespace vibrodem
