// The sweep's cost model (driver/cost_model.hpp): interpolation of the calibration table in N
// and Gamma by regime, the fixed costs, and list scheduling.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "vibrodem/driver/cost_model.hpp"

namespace vibrodem {
namespace {

// A model with round numbers: crystal 10 ns at N = 100 and 20 ns at N = 1000 (resting Gamma 0.5),
// 5 / 10 ns (bouncing, Gamma 1.5 and 2.5 the same), 4 / 8 ns (convecting Gamma 4); random beds
// twice as slow as crystals when bouncing; pours of 1 s (N = 100) and 4 s (N = 200).
const char* kModel = R"({
  "machine": {"cpu": "test", "cores": 2, "load_average_before": "0", "load_average_after": "0"},
  "date": "2000-01-01",
  "reference": {"dt": 0.001},
  "regimes": {"bouncing_from_gamma": 1.0, "convecting_from_gamma": 3.0},
  "ns_per_particle_step": [
    {"init": "crystal", "N": 100, "gamma": 0.5, "ns_per_particle_step": 10},
    {"init": "crystal", "N": 1000, "gamma": 0.5, "ns_per_particle_step": 20},
    {"init": "crystal", "N": 100, "gamma": 1.5, "ns_per_particle_step": 5},
    {"init": "crystal", "N": 1000, "gamma": 1.5, "ns_per_particle_step": 10},
    {"init": "crystal", "N": 100, "gamma": 2.5, "ns_per_particle_step": 7},
    {"init": "crystal", "N": 1000, "gamma": 2.5, "ns_per_particle_step": 14},
    {"init": "crystal", "N": 100, "gamma": 4.0, "ns_per_particle_step": 4},
    {"init": "crystal", "N": 1000, "gamma": 4.0, "ns_per_particle_step": 8},
    {"init": "random", "N": 100, "gamma": 1.5, "ns_per_particle_step": 10}
  ],
  "pour_seconds": [{"N": 100, "seconds": 1.0}, {"N": 200, "seconds": 4.0}],
  "startup_seconds": 0.5,
  "side_by_side": {"jobs": 2, "factor": 1.25},
  "threads": {"threads": 2, "speedup": 1.5},
  "observers_off_factor": 0.8
})";

CostQuery query(int n, double gamma, bool random = false) {
  CostQuery q;
  q.particles = n;
  q.gamma = gamma;
  q.random = random;
  q.steps = 1000000;
  q.dt = 0.001;
  return q;
}

TEST(CostModel, ParsesAndClassifiesRegimes) {
  const CostModel m = CostModel::parse(kModel, "test");
  EXPECT_EQ(m.table.size(), 9u);
  EXPECT_EQ(m.regime(0.99), CostRegime::kResting);
  EXPECT_EQ(m.regime(1.0), CostRegime::kBouncing);
  EXPECT_EQ(m.regime(2.9), CostRegime::kBouncing);
  EXPECT_EQ(m.regime(3.0), CostRegime::kConvecting);
  EXPECT_THROW(CostModel::parse("{}", "empty"), CostModelError);
  EXPECT_THROW(CostModel::parse("not json", "bad"), CostModelError);
}

TEST(CostModel, InterpolatesInLogNAndClampsOutside) {
  const CostModel m = CostModel::parse(kModel, "test");
  EXPECT_NEAR(predicted_ns_per_particle_step(m, query(100, 0.5)), 10.0, 1e-9);
  EXPECT_NEAR(predicted_ns_per_particle_step(m, query(1000, 0.5)), 20.0, 1e-9);
  // sqrt(100 * 1000): halfway in log N.
  EXPECT_NEAR(predicted_ns_per_particle_step(m, query(316, 0.5)), 15.0, 0.02);
  EXPECT_NEAR(predicted_ns_per_particle_step(m, query(50, 0.5)), 10.0, 1e-9);
  EXPECT_NEAR(predicted_ns_per_particle_step(m, query(5000, 0.5)), 20.0, 1e-9);
}

TEST(CostModel, InterpolatesInGammaOnlyWithinARegime) {
  const CostModel m = CostModel::parse(kModel, "test");
  // Between the two bouncing Gammas: linear.
  EXPECT_NEAR(predicted_ns_per_particle_step(m, query(100, 2.0)), 6.0, 1e-9);
  // Resting below the measured bouncing Gammas: the resting row, not a blend with bouncing.
  EXPECT_NEAR(predicted_ns_per_particle_step(m, query(100, 0.9)), 10.0, 1e-9);
  EXPECT_NEAR(predicted_ns_per_particle_step(m, query(100, 1.1)), 5.0, 1e-9);
  // Just below the convecting boundary: the last bouncing value; above it: convecting.
  EXPECT_NEAR(predicted_ns_per_particle_step(m, query(100, 2.99)), 7.0, 1e-9);
  EXPECT_NEAR(predicted_ns_per_particle_step(m, query(100, 3.0)), 4.0, 1e-9);
  EXPECT_NEAR(predicted_ns_per_particle_step(m, query(100, 9.0)), 4.0, 1e-9);
}

TEST(CostModel, RandomFactorThreadsJobsObservers) {
  const CostModel m = CostModel::parse(kModel, "test");
  EXPECT_NEAR(predicted_ns_per_particle_step(m, query(1000, 1.5, true)), 20.0,
              1e-9);  // x2 measured at N=100
  CostQuery q = query(100, 1.5);
  q.threads = 2;
  EXPECT_NEAR(predicted_ns_per_particle_step(m, q), 5.0 / 1.5, 1e-9);
  q.threads = 1;
  q.side_by_side = 2;
  EXPECT_NEAR(predicted_ns_per_particle_step(m, q), 5.0 * 1.25, 1e-9);
  q.cores = 1;  // two jobs on one core: each at most half the speed on top
  EXPECT_NEAR(predicted_ns_per_particle_step(m, q), 5.0 * 1.25 * 2, 1e-9);
  q = query(100, 1.5);
  q.observers = false;
  EXPECT_NEAR(predicted_ns_per_particle_step(m, q), 4.0, 1e-9);
}

TEST(CostModel, SecondsAddStartupAndPour) {
  const CostModel m = CostModel::parse(kModel, "test");
  // 100 disks x 1e6 steps x 5 ns = 0.5 s, plus 0.5 s start-up.
  EXPECT_NEAR(predicted_seconds(m, query(100, 1.5)), 1.0, 1e-9);
  // Random: + the pour (1 s at N = 100) and twice the time loop.
  EXPECT_NEAR(predicted_seconds(m, query(100, 1.5, true)), 0.5 + 1.0 + 1.0, 1e-9);
  // A pour at twice the reference dt takes half the steps.
  CostQuery q = query(100, 1.5, true);
  q.dt = 0.002;
  EXPECT_NEAR(predicted_seconds(m, q), 0.5 + 0.5 + 1.0, 1e-9);
  // Beyond the measured pours: the last two's power law (N^2 here).
  q = query(400, 1.5, true);
  q.steps = 0;
  EXPECT_NEAR(predicted_seconds(m, q), 0.5 + 16.0, 1e-6);
}

TEST(CostModel, MonotoneInN) {
  for (const CostModel& m : {CostModel::parse(kModel, "test"), compiled_cost_model()}) {
    for (double gamma : {0.5, 0.8, 1.5, 2.5, 3.5, 5.0})
      for (bool random : {false, true}) {
        double last = 0.0;
        for (int n = 50; n <= 10000; n = n * 5 / 4 + 1) {
          const double s = predicted_seconds(m, query(n, gamma, random));
          EXPECT_GT(s, last) << m.source << " N=" << n << " Gamma=" << gamma
                             << " random=" << random;
          last = s;
        }
      }
  }
}

TEST(CostModel, CompiledInModelIsUsable) {
  const CostModel m = compiled_cost_model();
  EXPECT_NE(m.source.find("compiled-in"), std::string::npos);
  EXPECT_FALSE(m.date.empty());
  EXPECT_GT(m.reference_dt, 0.0);
  // Every regime has a plausible speed: 1 to 1000 ns per particle-step.
  for (double gamma : {0.8, 1.5, 3.5}) {
    const double ns = predicted_ns_per_particle_step(m, query(400, gamma));
    EXPECT_GT(ns, 1.0);
    EXPECT_LT(ns, 1000.0);
  }
}

TEST(ListSchedule, MakespanOnKnownInputs) {
  EXPECT_DOUBLE_EQ(list_schedule_makespan({}, 2), 0.0);
  EXPECT_DOUBLE_EQ(list_schedule_makespan({5, 3, 2}, 1), 10.0);
  // Largest first on 2 workers: {5} and {3, 2} -> 5.
  EXPECT_DOUBLE_EQ(list_schedule_makespan({5, 3, 2}, 2), 5.0);
  // {4, 3, 3, 2, 2} on 2: 4 | 3, 3 -> the second (3 < 4): 6, 2 -> the first: 6, 2 -> 8. List
  // scheduling, not the optimum ({4, 3} | {3, 2, 2} = 7).
  EXPECT_DOUBLE_EQ(list_schedule_makespan({4, 3, 3, 2, 2}, 2), 8.0);
  // More workers than jobs: the longest job.
  EXPECT_DOUBLE_EQ(list_schedule_makespan({1, 7, 2}, 8), 7.0);
  // Workers already busy (running points): the new job goes to the one free first.
  EXPECT_DOUBLE_EQ(list_schedule_makespan({3}, 2, {10.0, 1.0}), 10.0);
  EXPECT_DOUBLE_EQ(list_schedule_makespan({30}, 2, {10.0, 1.0}), 31.0);
}

TEST(FormatDuration, Units) {
  EXPECT_EQ(format_duration(12.34), "12.3 s");
  EXPECT_EQ(format_duration(185), "3 min 5 s");
  EXPECT_EQ(format_duration(4920), "1 h 22 min");
}

}  // namespace
}  // namespace vibrodem
