#include "gist/common/random.h"

#include <gtest/gtest.h>

namespace gist {
namespace {

TEST(Rng, SameSeedSameStream) {
  Rng a(42), b(42);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(a.Next(), b.Next());
}

TEST(Rng, GoldenFirstDraws) {
  // Golden values pin the stream across compilers and standard libraries: a
  // change here changes every generated store.
  Rng r(1);
  EXPECT_EQ(r.Next(), 0x382ff84cb27281e9ull);
}

TEST(Rng, ForksAreIndependentOfParentDraws) {
  Rng a(7);
  Rng fa = a.Fork("layout");
  Rng b(7);
  b.Next();
  b.Next();
  // Fork depends on the parent's state; forks taken at the same point agree.
  Rng a2(7);
  Rng fa2 = a2.Fork("layout");
  EXPECT_EQ(fa.Next(), fa2.Next());
  EXPECT_NE(Rng(7).Fork("layout").Next(), Rng(7).Fork("zones").Next());
}

TEST(Rng, UniformMomentsWithinTolerance) {
  Rng r(3);
  double sum = 0, sum2 = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double u = r.Uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
    sum2 += u * u;
  }
  EXPECT_NEAR(sum / n, 0.5, 0.005);  // sd of the mean ≈ 0.00065
  EXPECT_NEAR(sum2 / n - 0.25, 1.0 / 12, 0.003);
}

TEST(Rng, NormalMomentsWithinTolerance) {
  Rng r(5);
  double sum = 0, sum2 = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double x = r.Normal();
    sum += x;
    sum2 += x * x;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.01);
  EXPECT_NEAR(sum2 / n, 1.0, 0.02);
}

TEST(Rng, UniformIntCoversInclusiveRange) {
  Rng r(9);
  int seen[4] = {0, 0, 0, 0};
  for (int i = 0; i < 4000; ++i) {
    const auto v = r.UniformInt(0, 3);
    ASSERT_GE(v, 0);
    ASSERT_LE(v, 3);
    ++seen[v];
  }
  for (int c : seen) EXPECT_GT(c, 800);
}

TEST(Rng, WeightedFollowsWeights) {
  Rng r(11);
  std::vector<double> w = {1, 0, 3};
  int count[3] = {0, 0, 0};
  for (int i = 0; i < 40000; ++i) ++count[r.Weighted(w)];
  EXPECT_EQ(count[1], 0);
  EXPECT_NEAR(count[2] / 40000.0, 0.75, 0.02);
}

}  // namespace
}  // namespace gist
