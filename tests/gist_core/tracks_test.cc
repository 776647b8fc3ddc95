#include "gist/semantic/tracks.h"

#include <gtest/gtest.h>

#include "gist/semantic/labeler.h"

namespace gist::semantic {
namespace {

using Eigen::Vector2d;

// A located record of a face segment [x0, x1] on the wall y = 2 (map frame),
// seen frontally from below.
DetectionRecord FaceView(int frame,
                         int detection,
                         double x0,
                         double x1,
                         double height_m,
                         double sharpness = 200) {
  DetectionRecord r;
  r.frame = frame;
  r.detection = detection;
  r.box = cv::Rect2d(100 + 200 * x0, 300, 200 * (x1 - x0), 80);
  r.crop_box = cv::Rect(r.box);
  r.sharpness = sharpness;
  r.located = true;
  r.left_m = {x0, 2};
  r.right_m = {x1, 2};
  r.centre_m = {0.5 * (x0 + x1), 2};
  r.height_m = height_m;
  r.depth_m = 2;
  r.appearance = {1, 0, 0};
  return r;
}

TEST(TrackOptions, DefaultsValidateJsonRoundTripsAndUnknownKeysFail) {
  EXPECT_TRUE(TrackOptions{}.Validate());
  TrackOptions o;
  o.min_overlap = 0.5;
  o.max_labeler_calls = 40;
  o.relabel_doubtful_answers = false;
  auto back = TrackOptionsFromJson(ToJson(o), "semantic.tracks");
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(ToJson(*back), ToJson(o));
  auto unknown =
      TrackOptionsFromJson({{"min_overlapp", 0.5}}, "semantic.tracks");
  ASSERT_FALSE(unknown);
  EXPECT_NE(unknown.error().message.find("min_overlapp"), std::string::npos);
  auto bad = TrackOptionsFromJson({{"min_overlap", 2}}, "semantic.tracks");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("semantic.tracks.min_overlap"),
            std::string::npos);
  TrackOptions zero;
  zero.link_radius_m = 0;
  ASSERT_FALSE(zero.Validate());
  EXPECT_NE(zero.Validate().error().message.find("tracks.link_radius_m"),
            std::string::npos);
}

TEST(BuildTracks, TwoNeighboursSeenInThreeFramesAreTwoTracks) {
  // Products on [0, 0.3] and [0.32, 0.6] of one level, each seen in frames
  // 0, 1, 2 with a few centimetres of jitter; a third on the level above.
  std::vector<DetectionRecord> records;
  for (int f = 0; f < 3; ++f) {
    const double j = 0.01 * f;
    records.push_back(FaceView(f, 0, 0.0 + j, 0.3 + j, 1.0));
    records.push_back(FaceView(f, 1, 0.32 - j, 0.6 - j, 1.0));
    records.push_back(FaceView(f, 2, 0.0, 0.3, 1.3));
  }
  auto tracks = BuildTracks(records, TrackOptions{});
  ASSERT_TRUE(tracks) << tracks.error().message;
  ASSERT_EQ(tracks->tracks.size(), 3u);
  EXPECT_EQ(tracks->tracks[0].views, (std::vector<int>{0, 3, 6}));
  EXPECT_EQ(tracks->tracks[1].views, (std::vector<int>{1, 4, 7}));
  EXPECT_EQ(tracks->tracks[2].views, (std::vector<int>{2, 5, 8}));
  EXPECT_NEAR(tracks->tracks[2].height_m, 1.3, 1e-12);
  EXPECT_NEAR(tracks->tracks[0].position_m.x(), 0.16, 1e-12);
}

TEST(BuildTracks, SameFrameOtherLookOrNoDepthNeverJoin) {
  std::vector<DetectionRecord> records = {FaceView(0, 0, 0, 0.3, 1.0),
                                          FaceView(0, 1, 0, 0.3, 1.0),
                                          FaceView(1, 0, 0, 0.3, 1.0),
                                          FaceView(2, 0, 0, 0.3, 1.0)};
  records[2].appearance = {0, 1, 0};  // looks different
  records[3].located = false;         // no depth
  auto tracks = BuildTracks(records, TrackOptions{});
  ASSERT_TRUE(tracks);
  EXPECT_EQ(tracks->tracks.size(), 3u);
  EXPECT_EQ(tracks->unlocated, 1);
  TrackOptions bad;
  bad.min_overlap = -1;
  EXPECT_FALSE(BuildTracks(records, bad));
}

TEST(SelectTrackViews, BestViewSecondWhereDoubtfulBlurredListedBudgetKept) {
  // Track 0: a sharp frontal whole view (frame 1) beats a truncated one and
  // a blurry one. Track 1: its best view is blurry-ish (doubtful) → a second
  // view from another frame. Track 2: every view blurred → unlabelled.
  std::vector<DetectionRecord> records = {FaceView(0, 0, 0.0, 0.3, 1.0, 300),
                                          FaceView(0, 1, 1.0, 1.3, 1.0, 40),
                                          FaceView(0, 2, 2.0, 2.3, 1.0, 5),
                                          FaceView(1, 0, 0.0, 0.3, 1.0, 900),
                                          FaceView(1, 1, 1.0, 1.3, 1.0, 30),
                                          FaceView(2, 0, 0.0, 0.3, 1.0, 20),
                                          FaceView(2, 1, 2.0, 2.3, 1.0, 8)};
  records[0].touches_border = true;
  auto tracks = BuildTracks(records, TrackOptions{});
  ASSERT_TRUE(tracks);
  ASSERT_EQ(tracks->tracks.size(), 3u);
  const TrackSelection all =
      SelectTrackViews(records, *tracks, TrackOptions{}, 25);
  ASSERT_EQ(all.views.size(), 3u);
  EXPECT_EQ(all.views[0].record, 3);  // track 0's, the best score first
  EXPECT_EQ(all.views[1].record, 1);  // track 1's best (sharpness 40)
  EXPECT_TRUE(all.views[2].second);   // track 1's second, frame 1
  EXPECT_EQ(all.views[2].record, 4);
  EXPECT_EQ(all.doubtful, 1);
  ASSERT_EQ(all.unlabelled.size(), 1u);
  EXPECT_EQ(all.unlabelled[0].track, 2);
  EXPECT_EQ(all.unlabelled[0].reason, UnlabelledReason::kBlurred);
  // A budget of one call of two cells keeps the first views only.
  TrackOptions budget;
  budget.max_labeler_calls = 1;
  const TrackSelection kept = SelectTrackViews(records, *tracks, budget, 2);
  ASSERT_EQ(kept.views.size(), 2u);
  EXPECT_FALSE(kept.views[1].second);
  // One cell: track 1 goes to "budget".
  const TrackSelection one = SelectTrackViews(records, *tracks, budget, 1);
  ASSERT_EQ(one.views.size(), 1u);
  ASSERT_EQ(one.unlabelled.size(), 2u);
  EXPECT_EQ(one.unlabelled[0].track, 1);
  EXPECT_EQ(one.unlabelled[0].reason, UnlabelledReason::kBudget);
}

TEST(ViewScore, SharperFrontalAndWholerIsHigher) {
  const TrackOptions o;
  DetectionRecord a = FaceView(0, 0, 0, 0.3, 1.0, 200);
  DetectionRecord blurred = a, oblique = a, cut = a;
  blurred.sharpness = 20;
  oblique.frontality = 0.3;
  cut.touches_border = true;
  const double area = a.box.area();
  EXPECT_NEAR(ViewScore(a, area, o), 200.0 / 260.0, 1e-12);
  EXPECT_LT(ViewScore(blurred, area, o), ViewScore(a, area, o));
  EXPECT_LT(ViewScore(oblique, area, o), ViewScore(a, area, o));
  EXPECT_NEAR(ViewScore(cut, area, o), 0.5 * ViewScore(a, area, o), 1e-12);
  EXPECT_NEAR(ViewScore(a, 2 * area, o), 0.5 * ViewScore(a, area, o), 1e-12);
}

TEST(DoubtfulAnswerViews, OnlyTracksWithOnlyPartialAnswersGetAnotherView) {
  std::vector<DetectionRecord> records = {FaceView(0, 0, 0.0, 0.3, 1.0, 300),
                                          FaceView(0, 1, 1.0, 1.3, 1.0, 300),
                                          FaceView(1, 0, 0.0, 0.3, 1.0, 200),
                                          FaceView(1, 1, 1.0, 1.3, 1.0, 200),
                                          FaceView(2, 0, 0.0, 0.3, 1.0, 100)};
  auto tracks = BuildTracks(records, TrackOptions{});
  ASSERT_TRUE(tracks);
  ASSERT_EQ(tracks->tracks.size(), 2u);
  ProductLabel complete;
  complete.name = "Laxmi Chana Dal";
  complete.brand = "Laxmi";
  ProductLabel partial;
  partial.category = "dal";
  EXPECT_TRUE(DoubtfulAnswer(partial));
  EXPECT_FALSE(DoubtfulAnswer(complete));
  ProductLabel blurry = complete;
  blurry.blurry = true;
  EXPECT_TRUE(DoubtfulAnswer(blurry));
  // Track 0 answered partially from frame 0, track 1 completely.
  const std::vector<TrackView> labelled = {{0, 0, false}, {1, 1, false}};
  const auto again = DoubtfulAnswerViews(
      records, *tracks, labelled, {partial, complete}, TrackOptions{}, 10);
  ASSERT_EQ(again.size(), 1u);
  EXPECT_EQ(again[0].track, 0);
  EXPECT_EQ(again[0].record, 2);  // frame 1 beats frame 2 (sharper)
  EXPECT_TRUE(DoubtfulAnswerViews(
                  records, *tracks, labelled, {partial, complete}, {}, 0)
                  .empty());
}

}  // namespace
}  // namespace gist::semantic
