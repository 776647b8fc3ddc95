#include "gist/localize/localizer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "gist/common/random.h"
#include "gist/localize/particle_filter.h"
#include "gist/localize/pose_map.h"
#include "gist/localize/text_encoder.h"
#include "gist/map/occupancy_grid.h"
#include "gist/semantic/product_map.h"

namespace gist::localize {
namespace {

// Hand-made maps: a walled room whose walls carry products with distinct
// brands (the same helpers as the other localize test file).

// A width × height room (metres, 0.05 m cells): one-cell occupied walls
// around free space.
inline map::OccupancyGrid Room(double width_m, double height_m) {
  const double res = 0.05;
  const int w = static_cast<int>(width_m / res + 0.5);
  const int h = static_cast<int>(height_m / res + 0.5);
  map::OccupancyGrid g(w, h, res, Eigen::Vector2d::Zero(), map::Cell::kFree);
  for (int c = 0; c < w; ++c) {
    g.set(c, 0, map::Cell::kOccupied);
    g.set(c, h - 1, map::Cell::kOccupied);
  }
  for (int r = 0; r < h; ++r) {
    g.set(0, r, map::Cell::kOccupied);
    g.set(w - 1, r, map::Cell::kOccupied);
  }
  return g;
}

inline semantic::Product MakeProduct(int id,
                                     const std::string& brand,
                                     const std::string& category,
                                     Eigen::Vector2d p_m,
                                     bool sharp = true) {
  semantic::Product p;
  p.id = id;
  p.label.name = brand + " " + category;
  p.label.brand = brand;
  p.label.category = category;
  p.position_m = p_m;
  p.sharp = sharp;
  return p;
}

// A 12 × 3 m corridor whose north wall (y ≈ 2.95) carries one product per
// metre, brand "brandN" (N = 0..11, distinct words) of category "cat N".
inline std::vector<semantic::Product> CorridorProducts() {
  static const char* kBrands[] = {"alpha",
                                  "bravo",
                                  "charlie",
                                  "delta",
                                  "echo",
                                  "foxtrot",
                                  "golf",
                                  "hotel",
                                  "india",
                                  "juliet",
                                  "kilo",
                                  "lima"};
  static const char* kCats[] = {"rice",
                                "flour",
                                "salt",
                                "sugar",
                                "tea",
                                "coffee",
                                "lentils",
                                "spices",
                                "oil",
                                "ghee",
                                "snacks",
                                "pickles"};
  std::vector<semantic::Product> out;
  for (int i = 0; i < 12; ++i) {
    out.push_back(MakeProduct(i, kBrands[i], kCats[i], {i + 0.5, 2.95}));
  }
  return out;
}

double Cosine(const std::vector<float>& a, const std::vector<float>& b) {
  double s = 0;
  for (size_t i = 0; i < a.size(); ++i) s += a[i] * b[i];
  return s;
}

std::vector<float> Enc(const TextEncoder& e, const std::string& text) {
  std::vector<float> v(e.dim());
  e.Encode(text, v);
  return v;
}

TEST(HashedTfIdfEncoder, UnitNormDeterministicZeroForNothing) {
  HashedTfIdfEncoder e;
  EXPECT_EQ(e.dim(), 768);
  const auto a = Enc(e, "tata salt, amul butter");
  EXPECT_NEAR(Cosine(a, a), 1.0, 1e-6);
  EXPECT_EQ(a, Enc(e, "tata salt, amul butter"));
  const auto z = Enc(e, "  ,;  ");
  EXPECT_EQ(Cosine(z, z), 0.0);
  // Case and punctuation do not matter; word order within a document only
  // through its features (a bag of words and n-grams).
  EXPECT_EQ(Enc(e, "TATA Salt"), Enc(e, "tata-salt"));
  EXPECT_EQ(Enc(e, "salt tata"), Enc(e, "tata salt"));
}

TEST(HashedTfIdfEncoder, SharedWordsAndStemsScoreHigher) {
  HashedTfIdfEncoder e;
  const auto q = Enc(e, "laxmi lentils");
  // The same brand and a plural of the category beat an unrelated label.
  EXPECT_GT(Cosine(q, Enc(e, "laxmi lentil")), 0.6);
  EXPECT_GT(Cosine(q, Enc(e, "laxmi lentil")),
            Cosine(q, Enc(e, "amul butter")) + 0.4);
  // Character n-grams catch a near spelling with no word in common.
  EXPECT_GT(Cosine(Enc(e, "basmati"), Enc(e, "basmatti")), 0.4);
}

TEST(HashedTfIdfEncoder, IdfFromTheCorpusDownweightsCommonWords) {
  HashedTfIdfEncoder e;
  const std::vector<std::string> corpus = {
      "rice alpha", "rice bravo", "rice charlie", "rice delta", "rice echo"};
  ASSERT_TRUE(e.Fit(corpus));
  EXPECT_EQ(e.documents(), 5);
  const auto q = Enc(e, "rice alpha");
  // Sharing the rare word "alpha" beats sharing the ubiquitous "rice".
  EXPECT_GT(Cosine(q, Enc(e, "alpha")), Cosine(q, Enc(e, "rice")));
  HashedTfIdfEncoder unfitted;
  const auto u = Enc(unfitted, "rice alpha");
  EXPECT_NEAR(Cosine(u, Enc(unfitted, "alpha")),
              Cosine(u, Enc(unfitted, "rice")),
              0.15);  // only word-length differences without IDF
}

TEST(HashedTfIdfEncoder, StateRoundTripAndGarbage) {
  HashedTfIdfEncoder a;
  ASSERT_TRUE(a.Fit({"alpha rice", "bravo rice", "charlie salt"}));
  HashedTfIdfEncoder b;
  ASSERT_TRUE(b.LoadState(a.SaveState()));
  EXPECT_EQ(Enc(a, "rice alpha bravo"), Enc(b, "rice alpha bravo"));
  EXPECT_FALSE(b.LoadState("xyz"));
  std::string s = a.SaveState();
  s.pop_back();
  auto bad = b.LoadState(s);
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().code, ErrorCode::kParse);
}

TEST(HashedTfIdfOptions, JsonRoundTripUnknownKeysDefaults) {
  HashedTfIdfOptions o;
  EXPECT_TRUE(o.Validate());
  o.max_ngram = 4;
  auto back = HashedTfIdfOptionsFromJson(ToJson(o), "encoder");
  ASSERT_TRUE(back);
  EXPECT_EQ(ToJson(*back), ToJson(o));
  auto unknown = HashedTfIdfOptionsFromJson({{"dims", 3}}, "encoder");
  ASSERT_FALSE(unknown);
  EXPECT_NE(unknown.error().message.find("encoder.dims"), std::string::npos);
  auto bad = HashedTfIdfOptionsFromJson({{"min_ngram", 4}, {"max_ngram", 3}},
                                        "encoder");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("encoder.max_ngram"), std::string::npos);
}

TEST(TopKRows, MatchesASortAndIsThreadCountIndependent) {
  Rng rng(7);
  const int rows = 3000, dim = 77;  // dim not a multiple of the 32 lanes
  std::vector<float> m(static_cast<size_t>(rows) * dim), q(dim);
  for (float& v : m) v = static_cast<float>(rng.Uniform(-1, 1));
  for (float& v : q) v = static_cast<float>(rng.Uniform(-1, 1));
  std::vector<float> scores(rows);
  DotScores(m.data(), rows, dim, q.data(), scores.data());
  for (int r = 0; r < rows; r += 97) {
    double ref = 0;
    for (int i = 0; i < dim; ++i) ref += double(m[r * dim + i]) * q[i];
    EXPECT_NEAR(scores[r], ref, 1e-4);
  }
  std::vector<int> order(rows);
  for (int i = 0; i < rows; ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return scores[a] > scores[b];
  });
  const auto one = TopKRows(m.data(), rows, dim, q.data(), 5, 1);
  // Large enough for the threaded path: the same matrix tiled 8 times.
  ASSERT_EQ(one.size(), 5u);
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(one[i].first, order[i]);
    EXPECT_EQ(one[i].second, scores[order[i]]);
  }
  std::vector<float> big;
  for (int t = 0; t < 8; ++t) big.insert(big.end(), m.begin(), m.end());
  const auto b1 = TopKRows(big.data(), rows * 8, dim, q.data(), 7, 1);
  const auto b2 = TopKRows(big.data(), rows * 8, dim, q.data(), 7, 2);
  EXPECT_EQ(b1, b2);
  // Ties go to the lower row: the best row's 8 copies come first.
  EXPECT_EQ(b1[0].first, order[0]);
  EXPECT_EQ(b1[1].first, order[0] + rows);
}

class Corridor : public ::testing::Test {
 protected:
  void SetUp() override {
    grid_ = Room(12, 3);
    products_ = CorridorProducts();
    auto pm = BuildPoseMap(grid_, products_, encoder_, LocalizerOptions{});
    ASSERT_TRUE(pm) << pm.error().message;
    map_ = *std::move(pm);
    raster_ = BuildProductRaster(grid_, products_, LocalizerOptions{});
  }
  // The labels a camera at (p, heading) would report: the products the
  // pose map's rays reach from there.
  std::vector<semantic::ProductLabel> Seen(Eigen::Vector2d p, double heading) {
    std::vector<semantic::ProductLabel> out;
    for (uint32_t id :
         VisibleProducts(grid_, raster_, p, heading, LocalizerOptions{}))
      out.push_back(products_[id].label);
    return out;
  }
  map::OccupancyGrid grid_;
  std::vector<semantic::Product> products_;
  HashedTfIdfEncoder encoder_;
  PoseMap map_;
  ProductRaster raster_;
};

TEST_F(Corridor, QueryFindsThePoseThatSeesTheSameProducts) {
  Localizer loc(map_, encoder_);
  const double north = std::numbers::pi / 2;
  for (double x : {2.3, 5.6, 9.1}) {
    const Eigen::Vector2d truth(x, 1.4);
    const QueryResult q = loc.Query(Seen(truth, north + 0.1), 5);
    ASSERT_EQ(q.status, QueryStatus::kOk) << x;
    ASSERT_EQ(q.top.size(), 5u);
    // The best poses see exactly the query's products (cosine 1). Several
    // do: a pose far down the corridor looking along it grazes the same
    // shelf stretch (semantic aliasing), so the truth is among the top 5
    // rather than necessarily first.
    EXPECT_GT(q.top[0].score, 0.999) << q.text;
    double best_m = 1e9;
    int best_bin = -1;
    for (const Hypothesis& h : q.top) {
      if ((h.p_m - truth).norm() < best_m) {
        best_m = (h.p_m - truth).norm();
        best_bin = map_.poses[h.pose].heading_bin;
      }
    }
    EXPECT_LT(best_m, 1.0) << q.text;  // two lattice cells
    EXPECT_EQ(best_bin, 2) << q.text;
    for (size_t i = 1; i < q.top.size(); ++i)
      EXPECT_GE(q.top[i - 1].score, q.top[i].score);
  }
}

TEST_F(Corridor, NoLabelsIsANamedOutcome) {
  Localizer loc(map_, encoder_);
  const QueryResult q = loc.Query({}, 5);
  EXPECT_EQ(q.status, QueryStatus::kNoLabels);
  EXPECT_TRUE(q.top.empty());
  EXPECT_EQ(QueryStatusName(q.status), "no_labels");
}

// A walk east along the corridor, looking at the north wall: the filter
// starts uniform and locks on within a few metres; the same seed gives the
// same estimates.
TEST_F(Corridor, ParticleFilterConvergesOnAWalkAndIsDeterministic) {
  Localizer loc(map_, encoder_);
  std::vector<Pose2d> truth, odometry;
  std::vector<std::vector<float>> queries;
  const double north = std::numbers::pi / 2;
  for (int i = 0; i <= 90; ++i) {
    const Pose2d t{{1.0 + 0.1 * i, 1.2}, north + 0.2 * std::sin(0.3 * i)};
    truth.push_back(t);
    // Odometry in its own frame: shifted and rotated, as a VIO frame is.
    const double c = std::cos(0.7), s = std::sin(0.7);
    odometry.push_back({{c * t.p_m.x() - s * t.p_m.y() + 3.0,
                         s * t.p_m.x() + c * t.p_m.y() - 1.0},
                        t.heading_rad + 0.7});
    queries.push_back(loc.Query(Seen(t.p_m, t.heading_rad), 5).embedding);
  }
  ParticleFilterOptions o;
  o.init_uniform = true;
  auto steps = RunParticleFilter(loc, odometry, queries, o);
  ASSERT_TRUE(steps) << steps.error().message;
  ASSERT_EQ(steps->size(), truth.size());
  int first_converged = -1;
  for (size_t i = 0; i < steps->size(); ++i) {
    const double err = ((*steps)[i].estimate.p_m - truth[i].p_m).norm();
    if (first_converged < 0 && err < 1.0 && (*steps)[i].converged)
      first_converged = static_cast<int>(i);
  }
  EXPECT_GE(first_converged, 0);
  EXPECT_LT(first_converged, 40);
  const ParticleStep& last = steps->back();
  EXPECT_LT((last.estimate.p_m - truth.back().p_m).norm(), 0.6);
  EXPECT_TRUE(last.converged);
  auto again = RunParticleFilter(loc, odometry, queries, o);
  ASSERT_TRUE(again);
  for (size_t i = 0; i < steps->size(); ++i) {
    EXPECT_EQ((*again)[i].estimate.p_m, (*steps)[i].estimate.p_m);
    EXPECT_EQ((*again)[i].spread_m, (*steps)[i].spread_m);
  }
  // Seeded from the first frame's top-k instead: converged from the start.
  ParticleFilterOptions seeded;
  auto s2 = RunParticleFilter(loc, odometry, queries, seeded);
  ASSERT_TRUE(s2);
  EXPECT_LT((s2->back().estimate.p_m - truth.back().p_m).norm(), 0.6);
}

TEST_F(Corridor, ParticleFilterRejectsMismatchedInputs) {
  Localizer loc(map_, encoder_);
  auto r = RunParticleFilter(loc, {Pose2d{}}, {}, ParticleFilterOptions{});
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("1 odometry poses but 0 queries"),
            std::string::npos);
  ParticleFilterOptions bad;
  bad.particles = 1;
  auto r2 = RunParticleFilter(loc, {}, {}, bad);
  ASSERT_FALSE(r2);
  EXPECT_NE(r2.error().message.find("particles = 1"), std::string::npos);
  auto j = ParticleFilterOptionsFromJson({{"particle", 3}}, "pf");
  ASSERT_FALSE(j);
  EXPECT_NE(j.error().message.find("pf.particle"), std::string::npos);
  auto rt =
      ParticleFilterOptionsFromJson(ToJson(ParticleFilterOptions{}), "pf");
  ASSERT_TRUE(rt);
  EXPECT_EQ(ToJson(*rt), ToJson(ParticleFilterOptions{}));
}

TEST(OdometryDelta, ComposesBackToTheTarget) {
  const Pose2d a{{1, 2}, 0.5}, b{{1.3, 2.4}, 0.9};
  const Eigen::Vector3d d = OdometryDelta(a, b);
  const double c = std::cos(a.heading_rad), s = std::sin(a.heading_rad);
  EXPECT_NEAR(a.p_m.x() + c * d.x() - s * d.y(), b.p_m.x(), 1e-12);
  EXPECT_NEAR(a.p_m.y() + s * d.x() + c * d.y(), b.p_m.y(), 1e-12);
  EXPECT_NEAR(d.z(), 0.4, 1e-12);
}

}  // namespace
}  // namespace gist::localize
