// The task graders (harness/src/tasks/grading.h) and the submission files
// (tasks/submission.h) on a generated ci-small store.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <numbers>

#include "common/cached_store.h"
#include "gist/metrics/occupancy_metrics.h"
#include "gist/scenes/queries.h"
#include "tasks/grading.h"
#include "tasks/submission.h"

namespace gist::harness::tasks {
namespace {

namespace fs = std::filesystem;

TaskTruth MakeTruth() {
  TaskTruth t;
  t.store = test_support::CachedStore("ci-small");
  t.walk_scene = t.store.scene;
  // Three frames of a walk, each looking at a stocked placement from 1 m.
  for (int i = 0; i < 3; ++i) {
    const auto& pl = t.store.scene.placements[i * 50];
    localize::Pose2d p;
    p.p_m = pl.position_m.head<2>() + Eigen::Vector2d(0, -1.0);
    p.heading_rad = std::numbers::pi / 2;
    t.walk_poses.push_back(p);
  }
  t.walk_frames = static_cast<int>(t.walk_poses.size());
  return t;
}

std::vector<SubmittedProduct> TrueProducts(const TaskTruth& t) {
  std::vector<SubmittedProduct> out;
  for (const auto& pl : t.store.scene.placements) {
    const scenes::Sku* sku = t.store.catalogue.Find(pl.sku_id);
    out.push_back({sku->name, "", "", pl.position_m.head<2>(), true});
  }
  return out;
}

TEST(FloorTransform, InverseUndoesApply) {
  const FloorTransform t{.yaw_rad = 0.7, .t_m = {3.0, -2.0}};
  const Eigen::Vector2d p(1.5, 4.25);
  EXPECT_LT((t.Inverse().Apply(t.Apply(p)) - p).norm(), 1e-12);
  EXPECT_FALSE(t.identity());
  EXPECT_TRUE(FloorTransform{}.identity());
}

TEST(TaskGrading, ProductsNeedTheRightLabelWithinTheRadius) {
  const TaskTruth truth = MakeTruth();
  Submission s;
  s.name = "truth";
  s.products = TrueProducts(truth);
  auto g = GradeSubmission(s, truth);
  ASSERT_TRUE(g.has_value()) << g.error().message;
  EXPECT_EQ((*g)["products"]["placement_recall"], 1.0);
  EXPECT_EQ((*g)["products"]["label_precision"], 1.0);
  EXPECT_EQ((*g)["products"]["position_error_median_m"], 0.0);

  // The right label 1.5 m away, and a wrong label in the right place: a
  // lenient nearest-entry rule would count both, these count neither.
  Submission bad;
  bad.name = "bad";
  const auto& pl = truth.store.scene.placements[0];
  const std::string name = truth.store.catalogue.Find(pl.sku_id)->name;
  bad.products = std::vector<SubmittedProduct>{
      {name, "", "", pl.position_m.head<2>() + Eigen::Vector2d(1.5, 0), true},
      {"Nothing Like It 500 g", "", "", pl.position_m.head<2>(), true}};
  g = GradeSubmission(bad, truth);
  ASSERT_TRUE(g.has_value()) << g.error().message;
  EXPECT_EQ((*g)["products"]["placements_found"], 0);
  EXPECT_EQ((*g)["products"]["label_precision"], 0.0);
  EXPECT_TRUE((*g)["products"]["position_error_median_m"].is_null());
}

TEST(TaskGrading, ASubmissionInAnotherFrameScoresAsInTheTruths) {
  TaskTruth truth = MakeTruth();
  Submission world;
  world.name = "world";
  world.occupancy = truth.store.occupancy;
  world.products = TrueProducts(truth);
  auto& poses = world.localization.emplace();
  for (int f = 0; f < truth.walk_frames; ++f)
    poses[f] = {{truth.walk_poses[f].p_m, truth.walk_poses[f].heading_rad}};
  auto in_world = GradeSubmission(world, truth);
  ASSERT_TRUE(in_world.has_value()) << in_world.error().message;

  // The same answers in a frame turned by 90° and moved: the grader moves
  // them back by world_from_map.
  truth.world_from_map = {.yaw_rad = std::numbers::pi / 2, .t_m = {2.0, -1.0}};
  const FloorTransform to_map = truth.world_from_map.Inverse();
  Submission moved = world;
  moved.occupancy = MoveGrid(truth.store.occupancy, to_map);
  for (auto& p : *moved.products) p.position_m = to_map.Apply(p.position_m);
  for (auto& [f, list] : *moved.localization) {
    for (auto& p : list) {
      p.p_m = to_map.Apply(p.p_m);
      p.yaw_rad -= std::numbers::pi / 2;
    }
  }
  auto in_map = GradeSubmission(moved, truth);
  ASSERT_TRUE(in_map.has_value()) << in_map.error().message;
  EXPECT_GT((*in_map)["mapping"]["occupancy"]["occupied"]["iou"].get<double>(),
            0.98);
  EXPECT_EQ((*in_map)["products"]["placement_recall"],
            (*in_world)["products"]["placement_recall"]);
  EXPECT_NEAR((*in_map)["localization"]["top1_m"].get<double>(), 0.0, 1e-9);
  EXPECT_EQ((*in_map)["localization"]["recall"]["top1_within_1m"]["rate"], 1.0);
  // Unmoved, the turned answers are wrong.
  truth.world_from_map = {};
  auto unaligned = GradeSubmission(moved, truth);
  ASSERT_TRUE(unaligned.has_value());
  EXPECT_LT((*unaligned)["products"]["placement_recall"].get<double>(), 0.1);
}

TEST(TaskGrading, AFrameWithoutAnAnswerIsAMiss) {
  const TaskTruth truth = MakeTruth();
  Submission s;
  s.name = "one";
  auto& poses = s.localization.emplace();
  poses[0] = {{truth.walk_poses[0].p_m, truth.walk_poses[0].heading_rad}};
  auto g = GradeSubmission(s, truth);
  ASSERT_TRUE(g.has_value()) << g.error().message;
  const auto& loc = (*g)["localization"];
  const int scored = loc["scored_frames"];
  ASSERT_GT(scored, 1);
  EXPECT_EQ(loc["no_labels"].get<int>(), scored - 1);
  EXPECT_DOUBLE_EQ(loc["recall"]["top1_within_5m"]["rate"].get<double>(),
                   1.0 / scored);
  EXPECT_EQ(std::vector<std::string>((*g)["missing"]),
            (std::vector<std::string>{
                "mapping", "products", "search", "instructions"}));
}

TEST(Submission, WritesWhatItReadsBack) {
  const TaskTruth truth = MakeTruth();
  auto set = scenes::EmbeddedQuerySet("grocery");
  ASSERT_TRUE(set.has_value());
  TaskIds ids{.queries = {set->queries[0].id, set->queries[1].id},
              .walk_frames = truth.walk_frames,
              .scenarios = {"s01"}};
  Submission s;
  s.name = "round trip";
  s.description = "every part";
  s.occupancy = truth.store.occupancy;
  s.products = std::vector<SubmittedProduct>{
      {"Laxmi Chana Dal", "Laxmi", "Pulses", {1.0 / 3.0, 2.5}, false}};
  s.search = std::vector<SubmittedAnswer>{
      {.query = ids.queries[0],
       .targets = {{TargetKind::kZone, "Frozen", {0.1, 0.2}}},
       .route_m = 7.25}};
  s.localization.emplace()[2] = {{{0.125, 1.0 / 7.0}, 0.3}, {{4, 5}, -2.0}};
  s.instructions = std::map<std::string, std::string>{{"s01", "Walk ahead."}};
  const fs::path dir = fs::temp_directory_path() /
                       ("gist_tasks_round_trip_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  ASSERT_TRUE(WriteSubmission(s, dir).has_value());
  auto back = ReadSubmission(dir, ids);
  fs::remove_all(dir);
  ASSERT_TRUE(back.has_value()) << back.error().message;
  EXPECT_EQ(back->name, "round trip");
  ASSERT_TRUE(back->products && back->products->size() == 1);
  EXPECT_EQ((*back->products)[0].position_m.x(), 1.0 / 3.0);
  EXPECT_FALSE((*back->products)[0].sharp);
  ASSERT_TRUE(back->search && back->search->size() == 2);  // the pack's order
  EXPECT_EQ((*back->search)[0].route_m, 7.25);
  EXPECT_TRUE((*back->search)[1].targets.empty());  // unanswered
  const auto& poses = back->localization->at(2);
  ASSERT_EQ(poses.size(), 2u);
  EXPECT_EQ(poses[0].p_m.y(), 1.0 / 7.0);
  EXPECT_NEAR(poses[1].yaw_rad, -2.0, 1e-12);
  EXPECT_EQ(back->instructions->at("s01"), "Walk ahead.");
  EXPECT_EQ(metrics::ScoreOccupancy(*back->occupancy, truth.store.occupancy)
                .occupied.iou,
            1.0);
}

}  // namespace
}  // namespace gist::harness::tasks
