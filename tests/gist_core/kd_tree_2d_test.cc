#include "gist/common/kd_tree_2d.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>

#include "gist/common/random.h"

namespace gist {
namespace {

using Eigen::Vector2d;

// The reference: every point, sorted by (squared distance, index), cut at k
// and at the bound.
std::vector<KdTree2d::Neighbor> BruteForce(const std::vector<Vector2d>& pts,
                                           const Vector2d& q,
                                           int k,
                                           double max_sq) {
  std::vector<KdTree2d::Neighbor> all;
  for (size_t i = 0; i < pts.size(); ++i) {
    const double d = (pts[i] - q).squaredNorm();
    if (d <= max_sq) all.push_back({static_cast<int>(i), d});
  }
  std::sort(all.begin(), all.end(), [](const auto& a, const auto& b) {
    return a.distance_sq < b.distance_sq ||
           (a.distance_sq == b.distance_sq && a.index < b.index);
  });
  if (all.size() > static_cast<size_t>(k)) all.resize(static_cast<size_t>(k));
  return all;
}

void ExpectSame(const std::vector<KdTree2d::Neighbor>& got,
                const std::vector<KdTree2d::Neighbor>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].index, want[i].index) << "rank " << i;
    // Both compute (p - q)·(p - q) in doubles the same way: exact equality.
    EXPECT_EQ(got[i].distance_sq, want[i].distance_sq) << "rank " << i;
  }
}

TEST(KdTree2d, KnnEqualsBruteForceOnRandomPoints) {
  Rng rng(7);
  for (int n : {1, 2, 7, 8, 9, 100, 600, 2000}) {
    std::vector<Vector2d> pts;
    for (int i = 0; i < n; ++i)
      pts.emplace_back(rng.Uniform(0.0, 20.0), rng.Uniform(-5.0, 12.0));
    for (int leaf : {1, 4, 8, 32}) {
      const KdTree2d tree(pts, leaf);
      ASSERT_EQ(tree.size(), n);
      for (int trial = 0; trial < 200; ++trial) {
        const Vector2d q(rng.Uniform(-3.0, 23.0), rng.Uniform(-8.0, 15.0));
        const int k = 1 + trial % 9;
        const double max_sq = trial % 3 == 0
                                  ? std::numeric_limits<double>::infinity()
                                  : rng.Uniform(0.0, 16.0);
        SCOPED_TRACE(testing::Message() << "n " << n << " leaf " << leaf
                                        << " k " << k << " max² " << max_sq);
        ExpectSame(tree.Knn(q, k, max_sq), BruteForce(pts, q, k, max_sq));
      }
    }
  }
}

TEST(KdTree2d, RadiusEqualsBruteForce) {
  Rng rng(9);
  std::vector<Vector2d> pts;
  for (int i = 0; i < 500; ++i)
    pts.emplace_back(rng.Uniform(0.0, 10.0), rng.Uniform(0.0, 10.0));
  const KdTree2d tree(pts, 6);
  for (int trial = 0; trial < 300; ++trial) {
    const Vector2d q(rng.Uniform(-1.0, 11.0), rng.Uniform(-1.0, 11.0));
    const double r_sq = rng.Uniform(0.0, 9.0);
    std::vector<int> want;
    for (int i = 0; i < 500; ++i)
      if ((pts[i] - q).squaredNorm() <= r_sq) want.push_back(i);
    std::vector<int> got = {-7};  // appended after what is there
    EXPECT_EQ(tree.Radius(q, r_sq, &got), static_cast<int>(want.size()));
    want.insert(want.begin(), -7);
    EXPECT_EQ(got, want);
  }
}

TEST(KdTree2d, TiesGoToTheLowerIndex) {
  // Points on a lattice with duplicates: many exactly equal distances.
  std::vector<Vector2d> pts;
  for (int rep = 0; rep < 3; ++rep)
    for (int x = 0; x < 6; ++x)
      for (int y = 0; y < 6; ++y) pts.emplace_back(x, y);
  const KdTree2d tree(pts, 2);
  for (int x = 0; x < 6; ++x) {
    for (int y = 0; y < 6; ++y) {
      for (const Vector2d& q : {Vector2d(x, y), Vector2d(x + 0.5, y + 0.5)}) {
        for (int k : {1, 3, 5, 13}) {
          ExpectSame(
              tree.Knn(q, k),
              BruteForce(pts, q, k, std::numeric_limits<double>::infinity()));
        }
      }
    }
  }
}

TEST(KdTree2d, EmptyTreeAndBoundFindNothing) {
  const KdTree2d empty(std::vector<Vector2d>{});
  EXPECT_EQ(empty.size(), 0);
  EXPECT_TRUE(empty.Knn(Vector2d(0, 0), 5).empty());
  const KdTree2d one({Vector2d(3, 4)});
  EXPECT_TRUE(one.Knn(Vector2d(0, 0), 1, 24.99).empty());
  ASSERT_EQ(one.Knn(Vector2d(0, 0), 1, 25.0).size(), 1u);  // bound inclusive
  EXPECT_EQ(one.Knn(Vector2d(0, 0), 5).size(), 1u);        // fewer than k
}

}  // namespace
}  // namespace gist
