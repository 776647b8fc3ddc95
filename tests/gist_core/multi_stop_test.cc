#include "gist/routing/multi_stop.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <vector>

#include "gist/common/random.h"

namespace gist::routing {
namespace {

using Eigen::Vector2d;
using topology::Graph;
using topology::NodeKind;

// Brute force over every permutation: the reference for Held–Karp.
double BruteForce(const std::vector<std::vector<double>>& cost, bool back) {
  const int n = static_cast<int>(cost.size()) - 1;
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 1);
  double best = 1e300;
  do {
    double c = 0;
    int at = 0;
    for (int s : order) {
      c += cost[at][s];
      at = s;
    }
    if (back) c += cost[at][0];
    best = std::min(best, c);
  } while (std::next_permutation(order.begin(), order.end()));
  return best;
}

double OrderCost(const std::vector<std::vector<double>>& cost,
                 const std::vector<int>& order,
                 bool back) {
  double c = 0;
  int at = 0;
  for (int s : order) {
    c += cost[at][s];
    at = s;
  }
  if (back && !order.empty()) c += cost[at][0];
  return c;
}

// Euclidean distances between random points (symmetric), or random
// asymmetric costs.
std::vector<std::vector<double>> RandomCosts(Rng& rng, int n, bool symmetric) {
  std::vector<Vector2d> p(n + 1);
  for (auto& q : p) q = {rng.Uniform(0, 30), rng.Uniform(0, 20)};
  std::vector<std::vector<double>> c(n + 1, std::vector<double>(n + 1, 0));
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j)
      if (i != j)
        c[i][j] = symmetric ? (p[i] - p[j]).norm() : rng.Uniform(1, 50);
  return c;
}

bool IsPermutation(const std::vector<int>& order, int n) {
  std::vector<int> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  std::vector<int> expected(n);
  std::iota(expected.begin(), expected.end(), 1);
  return sorted == expected;
}

TEST(SolveVisitOrder, HeldKarpMatchesBruteForceOnRandomInstances) {
  Rng rng(7);
  for (int trial = 0; trial < 60; ++trial) {
    const int n = 1 + trial % 8;
    const bool symmetric = trial % 2 == 0;
    const bool back = trial % 3 == 0;
    const auto cost = RandomCosts(rng, n, symmetric);
    const VisitOrder v = SolveVisitOrder(cost, 12, 100, back);
    EXPECT_TRUE(v.exact);
    ASSERT_TRUE(IsPermutation(v.order, n)) << "trial " << trial;
    // Tolerance: sums of up to 9 doubles of magnitude ≤ 50.
    EXPECT_NEAR(v.cost, BruteForce(cost, back), 1e-9) << "trial " << trial;
    EXPECT_NEAR(OrderCost(cost, v.order, back), v.cost, 1e-9);
  }
}

TEST(SolveVisitOrder,
     HeuristicAboveTheExactLimitIsAValidOrderNoWorseThanGreedy) {
  Rng rng(11);
  for (int trial = 0; trial < 10; ++trial) {
    const int n = 20 + trial;
    const auto cost = RandomCosts(rng, n, true);
    const VisitOrder v = SolveVisitOrder(cost, 12, 100, false);
    EXPECT_FALSE(v.exact);
    ASSERT_TRUE(IsPermutation(v.order, n));
    EXPECT_NEAR(OrderCost(cost, v.order, false), v.cost, 1e-9);
    // Nearest neighbour alone, for comparison: 2-opt only improves it.
    const VisitOrder nn = SolveVisitOrder(cost, 0, 0, false);
    EXPECT_LE(v.cost, nn.cost + 1e-9);
  }
  // On small instances the heuristic is close to optimal (not a guarantee
  // in general; on these 8-stop Euclidean instances within 25 %).
  for (int trial = 0; trial < 10; ++trial) {
    const auto cost = RandomCosts(rng, 8, true);
    const VisitOrder h = SolveVisitOrder(cost, 0, 100, false);
    EXPECT_LE(h.cost, 1.25 * BruteForce(cost, false) + 1e-9);
  }
}

TEST(SolveVisitOrder, NoStops) {
  const VisitOrder v = SolveVisitOrder({{0.0}});
  EXPECT_TRUE(v.order.empty());
  EXPECT_EQ(v.cost, 0.0);
}

// A corridor along y = 0 from x = 0 to x = 20 (nodes every 5 m) in a free
// 22 × 6 m grid; targets stand 0.5 m off it.
struct Corridor {
  Graph graph;
  map::OccupancyGrid grid{220, 60, 0.1, {-1.0, -3.0}, map::Cell::kFree};
  Corridor() {
    for (int i = 0; i <= 4; ++i)
      graph.AddNode({5.0 * i, 0.0}, NodeKind::kJunction);
    for (int i = 0; i < 4; ++i) graph.AddEdge(i, i + 1);
  }
};

TEST(PlanMultiStop, VisitsTargetsAlongTheCorridorInOrder) {
  Corridor c;
  // Given out of order: 15, 5, 10 m along the corridor.
  const std::vector<Vector2d> targets = {{15, 0.5}, {5, 0.5}, {10, -0.5}};
  auto plan = PlanMultiStop(c.graph, c.grid, {0, 0}, targets);
  ASSERT_TRUE(plan.has_value()) << plan.error().message;
  ASSERT_TRUE(plan->ok()) << plan->message;
  EXPECT_TRUE(plan->exact);
  EXPECT_EQ(plan->order, (std::vector<int>{1, 2, 0}));
  // Walk: 5 + 5 + 5 m along the corridor (the legs end at the projections).
  EXPECT_NEAR(plan->length_m, 15.0, 1e-6);
  ASSERT_EQ(plan->legs.size(), 3u);
  double sum = 0;
  for (const auto& leg : plan->legs) {
    EXPECT_TRUE(leg.ok());
    sum += leg.length_m;
  }
  EXPECT_NEAR(sum, plan->length_m, 1e-9);
  // 3 from the start + 3 × 2 between targets.
  EXPECT_EQ(plan->routes_computed, 9);
  // Coming back doubles the walk.
  MultiStopOptions back;
  back.return_to_start = true;
  auto round = PlanMultiStop(c.graph, c.grid, {0, 0}, targets, back);
  ASSERT_TRUE(round.has_value());
  EXPECT_NEAR(round->length_m, 30.0, 1e-6);
  EXPECT_EQ(round->legs.size(), 4u);
}

TEST(PlanMultiStop, UnreachableTargetsAreListed) {
  Corridor c;
  // A second, disconnected corridor at y = 2.5.
  const int a = c.graph.AddNode({0, 2.5}, NodeKind::kEndpoint);
  const int b = c.graph.AddNode({5, 2.5}, NodeKind::kEndpoint);
  c.graph.AddEdge(a, b);
  auto plan = PlanMultiStop(c.graph, c.grid, {0, 0}, {{10, 0.3}, {3, 2.6}});
  ASSERT_TRUE(plan.has_value());
  EXPECT_EQ(plan->status, MultiStopStatus::kPartial);
  EXPECT_EQ(plan->order, std::vector<int>{0});
  EXPECT_EQ(plan->unreachable, std::vector<int>{1});
  auto none = PlanMultiStop(c.graph, c.grid, {0, 0}, {});
  ASSERT_TRUE(none.has_value());
  EXPECT_EQ(none->status, MultiStopStatus::kNoTargets);
  auto outside = PlanMultiStop(c.graph, c.grid, {-50, -50}, {{10, 0.3}});
  ASSERT_TRUE(outside.has_value());
  EXPECT_EQ(outside->status, MultiStopStatus::kNoRoute);
}

TEST(PlanMultiStop, InvalidOptionsAreErrorsNamingTheField) {
  Corridor c;
  MultiStopOptions o;
  o.exact_max_stops = 20;
  auto plan = PlanMultiStop(c.graph, c.grid, {0, 0}, {{5, 0.5}}, o);
  ASSERT_FALSE(plan.has_value());
  EXPECT_EQ(plan.error().message,
            "multi_stop.exact_max_stops = 20: must be in [0, 16]");
}

}  // namespace
}  // namespace gist::routing
