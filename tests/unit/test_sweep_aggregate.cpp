// aggregate.csv's statistics (src/driver/sweep_aggregate.cpp) on numbers worked out by hand.
#include <gtest/gtest.h>

#include <cmath>

#include "vibrodem/driver/sweep_aggregate.hpp"

namespace vibrodem {
namespace {

SeedResult seed(bool ok, double s_c, std::optional<bool> convecting, std::optional<long long> slips,
                std::optional<long long> disk_periods) {
  SeedResult r;
  r.ok = ok;
  r.numbers["s_c"] = s_c;
  if (convecting) r.verdicts["convecting"] = *convecting;
  r.slips_total = slips;
  r.disk_periods = disk_periods;
  return r;
}

TEST(SweepAggregate, MeanSemFractionsAndPooledSlipOverOkSeeds) {
  // s_c 1, 2, 4 on the ok seeds: mean 7/3, sample variance ((4/3)^2 + (1/3)^2 + (5/3)^2) / 2 = 7/3,
  // sem sqrt(7/3) / sqrt(3) = sqrt(7) / 3. The failed seed's 100 and its slips are left out.
  const std::vector<SeedResult> seeds = {
      seed(true, 1.0, true, 3, 100), seed(true, 2.0, false, 1, 200),
      seed(false, 100.0, true, 50, 50), seed(true, 4.0, true, 0, 100)};
  const SeedAggregate a = aggregate_seeds(seeds, {"s_c", "missing"}, {"convecting"});
  EXPECT_EQ(a.n, 4u);
  EXPECT_EQ(a.n_ok, 3u);
  ASSERT_TRUE(a.mean.at("s_c") && a.sem.at("s_c"));
  EXPECT_DOUBLE_EQ(*a.mean.at("s_c"), 7.0 / 3.0);
  EXPECT_DOUBLE_EQ(*a.sem.at("s_c"), std::sqrt(7.0) / 3.0);
  EXPECT_FALSE(a.mean.at("missing"));
  EXPECT_FALSE(a.sem.at("missing"));
  ASSERT_TRUE(a.fraction.at("convecting"));
  EXPECT_DOUBLE_EQ(*a.fraction.at("convecting"), 2.0 / 3.0);
  ASSERT_TRUE(a.slips_total && a.disk_periods);
  EXPECT_EQ(*a.slips_total, 4);
  EXPECT_EQ(*a.disk_periods, 400);
  ASSERT_TRUE(a.p_pooled && a.p_pooled_err);
  EXPECT_DOUBLE_EQ(*a.p_pooled, 0.01);
  EXPECT_DOUBLE_EQ(*a.p_pooled_err, std::sqrt(0.01 * 0.99 / 400.0));
  EXPECT_FALSE(a.p_upper95);
}

TEST(SweepAggregate, OneSeedHasNoSemAndNoSlipGivesTheRuleOfThree) {
  const SeedAggregate a =
      aggregate_seeds({seed(true, 0.5, std::nullopt, 0, 1500)}, {"s_c"}, {"convecting"});
  EXPECT_DOUBLE_EQ(*a.mean.at("s_c"), 0.5);
  EXPECT_FALSE(a.sem.at("s_c"));              // n < 2
  EXPECT_FALSE(a.fraction.at("convecting"));  // no seed has a verdict
  EXPECT_DOUBLE_EQ(*a.p_pooled, 0.0);
  EXPECT_FALSE(a.p_pooled_err);  // a binomial error of 0 would claim certainty
  ASSERT_TRUE(a.p_upper95);
  EXPECT_DOUBLE_EQ(*a.p_upper95, 3.0 / 1500.0);
}

TEST(SweepAggregate, NoOkSeedsOrNoCountsLeaveTheColumnsEmpty) {
  const SeedAggregate none =
      aggregate_seeds({seed(false, 1.0, true, 1, 10)}, {"s_c"}, {"convecting"});
  EXPECT_EQ(none.n_ok, 0u);
  EXPECT_FALSE(none.mean.at("s_c"));
  EXPECT_FALSE(none.slips_total);
  EXPECT_FALSE(none.p_pooled);
  EXPECT_FALSE(none.p_upper95);
  const SeedAggregate no_bulk = aggregate_seeds({seed(true, 1.0, true, 0, 0)}, {}, {});
  EXPECT_FALSE(no_bulk.p_pooled);  // 0 disk-periods: nothing measured, no bound either
  EXPECT_FALSE(no_bulk.p_upper95);
}

TEST(SweepAggregate, SlipCountsFromTheObservablesOrReconstructed) {
  const auto direct = slip_counts(7.0, 900.0, 0.5, 10.0, 3.0);
  ASSERT_TRUE(direct);
  EXPECT_EQ(direct->slips_total, 7);
  EXPECT_EQ(direct->disk_periods, 900);
  EXPECT_FALSE(direct->reconstructed);
  // p_s = 0.0125 over a mean bulk of 39.9 disks and 5 periods: 199.5 -> 200 disk-periods, 2.49 -> 2
  // slips.
  const auto rebuilt = slip_counts(std::nullopt, std::nullopt, 0.0125, 39.9, 5.0);
  ASSERT_TRUE(rebuilt);
  EXPECT_EQ(rebuilt->disk_periods, 200);
  EXPECT_EQ(rebuilt->slips_total, 2);
  EXPECT_TRUE(rebuilt->reconstructed);
  EXPECT_FALSE(slip_counts(std::nullopt, std::nullopt, 0.1, std::nullopt, 5.0));
  EXPECT_FALSE(
      slip_counts(std::nullopt, std::nullopt, std::nullopt, 40.0, 5.0));  // bulk but no p_s
}

}  // namespace
}  // namespace vibrodem
