#include "gist/metrics/instruction_metrics.h"

#include <gtest/gtest.h>

namespace gist::metrics {
namespace {

FollowOutcome SuccessOutcome(int successes, int trials) {
  FollowOutcome o;
  o.trials = trials;
  o.successes = successes;
  o.success = static_cast<double>(successes) / trials;
  return o;
}

TEST(BootstrapSuccess, BracketsTheMeanAndNarrowsWithMoreRoutes) {
  std::vector<FollowOutcome> few = {SuccessOutcome(90, 100),
                                    SuccessOutcome(20, 100),
                                    SuccessOutcome(60, 100)};
  const Interval a = BootstrapSuccess(few, 1000, 1);
  const double mean = (0.9 + 0.2 + 0.6) / 3;
  EXPECT_LT(a.lo, mean);
  EXPECT_GT(a.hi, mean);
  EXPECT_GE(a.lo, 0.0);
  EXPECT_LE(a.hi, 1.0);
  std::vector<FollowOutcome> many;
  for (int k = 0; k < 10; ++k) many.insert(many.end(), few.begin(), few.end());
  const Interval b = BootstrapSuccess(many, 1000, 1);
  EXPECT_LT(b.hi - b.lo, a.hi - a.lo);
  // Deterministic in the seed.
  const Interval c = BootstrapSuccess(few, 1000, 1);
  EXPECT_DOUBLE_EQ(a.lo, c.lo);
  EXPECT_DOUBLE_EQ(a.hi, c.hi);
  // All-or-nothing routes that always agree have no spread.
  const Interval d = BootstrapSuccess(
      {SuccessOutcome(10, 10), SuccessOutcome(10, 10)}, 200, 1);
  EXPECT_DOUBLE_EQ(d.lo, 1.0);
  EXPECT_DOUBLE_EQ(d.hi, 1.0);
  // Trials add spread on their own: one route at 50 %.
  const Interval e = BootstrapSuccess({SuccessOutcome(50, 100)}, 1000, 2);
  EXPECT_LT(e.lo, 0.45);
  EXPECT_GT(e.hi, 0.55);
  EXPECT_DOUBLE_EQ(BootstrapSuccess({}, 100, 1).hi, 0.0);
}

TEST(BootstrapMean, BracketsTheMean) {
  const Interval i = BootstrapMean({1, 2, 3, 4, 5}, 2000, 3);
  EXPECT_LT(i.lo, 3.0);
  EXPECT_GT(i.hi, 3.0);
  EXPECT_GE(i.lo, 1.0);
  EXPECT_LE(i.hi, 5.0);
}

TEST(Spearman, RanksWithTiesAndRefusesConstants) {
  EXPECT_NEAR(*Spearman({1, 2, 3, 4}, {10, 20, 30, 40}), 1.0, 1e-12);
  EXPECT_NEAR(*Spearman({1, 2, 3, 4}, {4, 3, 2, 1}), -1.0, 1e-12);
  // Ties take the average rank: the Pearson correlation of the ranks
  // (1.5, 1.5, 3) and (1, 2, 3) is 0.75 / sqrt(1.5 · 2) = 0.866025404.
  EXPECT_NEAR(*Spearman({1, 1, 2}, {1, 2, 3}), 0.866025404, 1e-9);
  EXPECT_FALSE(Spearman({1, 1, 1}, {1, 2, 3}));
  EXPECT_FALSE(Spearman({1, 2}, {1, 2}));
}

}  // namespace
}  // namespace gist::metrics
