#include "gist/semantic/zones.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "gist/common/random.h"

namespace gist::semantic {
namespace {

namespace fs = std::filesystem;
using Eigen::Vector2d;
using map::Cell;
using map::OccupancyGrid;

fs::path TempDir(const std::string& name) {
  fs::path p = fs::temp_directory_path() /
               ("gist_zones_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

OccupancyGrid FreeGrid(int w, int h, double res = 0.1) {
  return OccupancyGrid(w, h, res, Vector2d(0, 0), Cell::kFree);
}

ZoneOptions SingleThread() {
  ZoneOptions o;
  o.threads = 1;
  return o;
}

bool SameMat(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() &&
         cv::countNonZero(a != b) == 0;
}

// A store-like grid: shelves (occupied bars) with aisles between, voters of
// random zones along the shelf faces.
struct Store {
  OccupancyGrid grid;
  std::vector<std::string> ids;
  std::vector<ZoneVoter> voters;
};
Store RandomStore(uint64_t seed) {
  Store s{OccupancyGrid(120, 90, 0.05, Vector2d(-1.0, 2.0), Cell::kFree),
          {"a", "b", "c", "d", "e"},
          {}};
  for (int bar = 0; bar < 5; ++bar) {
    const double x0 = -1.0 + 0.6 + bar * 1.1;
    s.grid.FillBox({x0, 2.8}, {x0 + 0.4, 5.8}, Cell::kOccupied);
  }
  s.grid.FillBox({-1.0, 6.2}, {5.0, 6.6}, Cell::kUnknown);
  Rng rng(seed);
  for (int i = 0; i < 80; ++i) {
    s.voters.push_back({Vector2d(rng.Uniform(-1.0, 5.0), rng.Uniform(2.0, 6.5)),
                        static_cast<int>(rng.UniformInt(0, 4))});
  }
  return s;
}

TEST(BuildZoneMap, TwoVoterClustersSplitTheFloorDownTheMiddle) {
  // 4 m × 2 m; zone "left" voters at x = 0.5, their mirrors ("right") at
  // x = 3.5. Every voter of the left is nearer than its mirror to a cell left
  // of x = 2 (the boundary between columns 19 and 20), so the split is exact.
  const OccupancyGrid grid = FreeGrid(40, 20);
  std::vector<ZoneVoter> voters;
  for (double y : {0.2, 0.7, 1.1, 1.6, 1.9}) {
    voters.push_back({Vector2d(0.5, y), 0});
    voters.push_back({Vector2d(3.5, y), 1});
  }
  auto zones = BuildZoneMap(grid, {"left", "right"}, voters, SingleThread());
  ASSERT_TRUE(zones.has_value()) << zones.error().message;
  ASSERT_EQ(zones->labels.type(), CV_16SC1);
  ASSERT_EQ(zones->labels.cols, 40);
  ASSERT_EQ(zones->labels.rows, 20);
  for (int r = 0; r < 20; ++r)
    for (int c = 0; c < 40; ++c)
      ASSERT_EQ(zones->labels.at<int16_t>(r, c), c < 20 ? 0 : 1)
          << "cell " << c << ", " << r;
  EXPECT_EQ(zones->zones[0].cells, 400);
  EXPECT_EQ(zones->zones[1].cells, 400);
  EXPECT_NEAR(zones->zones[0].area_m2, 4.0, 1e-9);
  EXPECT_EQ(zones->zones[0].voters, 5);
  EXPECT_EQ(zones->zones[0].clusters.size(), 1u);
  EXPECT_EQ(zones->ZoneAt(grid, {1.0, 1.0}), 0);
  EXPECT_EQ(zones->ZoneAt(grid, {3.0, 1.0}), 1);
  EXPECT_EQ(zones->ZoneAt(grid, {-1.0, 1.0}), -1);  // off the grid
  ASSERT_NE(zones->Find("right"), nullptr);
  EXPECT_EQ(zones->Find("right")->id, "right");
  EXPECT_EQ(zones->Find("nowhere"), nullptr);
}

TEST(BuildZoneMap, OnlyFreeCellsGetAZone) {
  OccupancyGrid grid = FreeGrid(10, 10);
  grid.FillBox({0.0, 0.0}, {0.3, 1.0}, Cell::kOccupied);
  grid.FillBox({0.7, 0.0}, {1.0, 1.0}, Cell::kUnknown);
  auto zones =
      BuildZoneMap(grid, {"z"}, {{Vector2d(0.5, 0.5), 0}}, SingleThread());
  ASSERT_TRUE(zones.has_value());
  for (int r = 0; r < 10; ++r)
    for (int c = 0; c < 10; ++c)
      EXPECT_EQ(zones->labels.at<int16_t>(r, c),
                grid.at(c, r) == Cell::kFree ? 0 : -1);
}

// The centre cell (1, 1) of a 3×3 grid at 0.1 m sits at (0.15, 0.15): one
// "near" voter 0.3 m away, four "far" voters 0.5 m away.
Result<ZoneMap> NearVersusFar(const ZoneOptions& o) {
  const Vector2d c(0.15, 0.15);
  std::vector<ZoneVoter> voters = {{c + Vector2d(0.3, 0), 0}};
  for (const Vector2d& d : {Vector2d(0, 0.5),
                            Vector2d(0, -0.5),
                            Vector2d(-0.5, 0),
                            Vector2d(0.3, 0.4)})
    voters.push_back({c + d, 1});
  return BuildZoneMap(FreeGrid(3, 3), {"near", "far"}, voters, o);
}

TEST(BuildZoneMap, KAndThePowerDecideBetweenNearAndMany) {
  ZoneOptions o = SingleThread();
  // k = 5, power 2: near 1/0.09 = 11.1 < far 4/0.25 = 16.
  auto paper = NearVersusFar(o);
  ASSERT_TRUE(paper.has_value());
  EXPECT_EQ(paper->labels.at<int16_t>(1, 1), 1);
  // k = 1: only the nearest votes.
  o.k = 1;
  EXPECT_EQ(NearVersusFar(o)->labels.at<int16_t>(1, 1), 0);
  // k = 5, power 8: near 1/0.3^8 = 15242 > far 4/0.5^8 = 1024.
  o.k = 5;
  o.power = 8;
  EXPECT_EQ(NearVersusFar(o)->labels.at<int16_t>(1, 1), 0);
  // power 0: a plain majority, 4 to 1.
  o.power = 0;
  EXPECT_EQ(NearVersusFar(o)->labels.at<int16_t>(1, 1), 1);
}

TEST(BuildZoneMap, EqualWeightsGoToTheLowerZoneIndex) {
  // 1 m cells: cell (1, 1) at (1.5, 1.5), one voter of each zone exactly 1 m
  // away on either side (exact in binary): equal weights, so the lower index
  // wins whatever the voter order.
  for (bool swap : {false, true}) {
    std::vector<ZoneVoter> voters = {{Vector2d(2.5, 1.5), swap ? 0 : 1},
                                     {Vector2d(0.5, 1.5), swap ? 1 : 0}};
    auto zones =
        BuildZoneMap(FreeGrid(3, 3, 1.0), {"a", "b"}, voters, SingleThread());
    ASSERT_TRUE(zones.has_value());
    EXPECT_EQ(zones->labels.at<int16_t>(1, 1), 0) << "swap " << swap;
  }
}

TEST(BuildZoneMap, CellsBeyondMaxDistanceGetNoZone) {
  const OccupancyGrid grid = FreeGrid(60, 10);
  const Vector2d voter(0.3, 0.5);
  ZoneOptions o = SingleThread();
  o.max_distance_m = 2.0;
  auto zones = BuildZoneMap(grid, {"z"}, {{voter, 0}}, o);
  ASSERT_TRUE(zones.has_value());
  int reached = 0;
  for (int r = 0; r < grid.height(); ++r) {
    for (int c = 0; c < grid.width(); ++c) {
      const double d = (grid.CenterOf(c, r) - voter).norm();
      if (std::abs(d - 2.0) < 1e-9) continue;  // on the bound: either way
      EXPECT_EQ(zones->labels.at<int16_t>(r, c), d < 2.0 ? 0 : -1)
          << "cell " << c << ", " << r << " at " << d << " m";
      reached += d < 2.0;
    }
  }
  EXPECT_GT(reached, 0);
  EXPECT_EQ(zones->zones[0].cells, cv::countNonZero(zones->labels == 0));
}

TEST(BuildZoneMap, NoVotersLeavesEveryCellWithoutAZone) {
  auto zones = BuildZoneMap(FreeGrid(5, 4), {"z"}, {}, SingleThread());
  ASSERT_TRUE(zones.has_value());
  EXPECT_EQ(cv::countNonZero(zones->labels != -1), 0);
  EXPECT_EQ(zones->zones[0].cells, 0);
  EXPECT_FALSE(zones->zones[0].has_fallback);
  EXPECT_TRUE(zones->zones[0].clusters.empty());
}

TEST(BuildZoneMap, DeterministicAndIndependentOfTheThreadCount) {
  const Store s = RandomStore(3);
  auto reference = BuildZoneMap(s.grid, s.ids, s.voters, SingleThread());
  ASSERT_TRUE(reference.has_value());
  // Every zone got cells (or the test would not exercise much).
  for (const auto& z : reference->zones) EXPECT_GT(z.cells, 0) << z.id;
  for (int threads : {1, 2, 3, 7, 0}) {
    ZoneOptions o;
    o.threads = threads;
    auto again = BuildZoneMap(s.grid, s.ids, s.voters, o);
    ASSERT_TRUE(again.has_value());
    EXPECT_TRUE(SameMat(again->labels, reference->labels))
        << threads << " threads";
    EXPECT_EQ(ToJson(*again), ToJson(*reference)) << threads << " threads";
  }
}

// The definition, cell by cell: brute-force k nearest within max_distance_m
// by (distance², index), weights summed in that order, ties to the lower
// zone. BuildZoneMap (tiles, candidate sets, threads) must equal it exactly.
cv::Mat ReferenceLabels(const OccupancyGrid& grid,
                        int num_zones,
                        const std::vector<ZoneVoter>& voters,
                        const ZoneOptions& o) {
  cv::Mat labels(grid.height(), grid.width(), CV_16SC1, cv::Scalar(-1));
  for (int r = 0; r < grid.height(); ++r) {
    for (int c = 0; c < grid.width(); ++c) {
      if (grid.at(c, r) != Cell::kFree) continue;
      const Vector2d q = grid.CenterOf(c, r);
      std::vector<std::pair<double, int>> all;
      for (size_t i = 0; i < voters.size(); ++i) {
        const double dx = voters[i].p_m.x() - q.x(),
                     dy = voters[i].p_m.y() - q.y();
        const double d = dx * dx + dy * dy;
        if (d <= o.max_distance_m * o.max_distance_m)
          all.push_back({d, static_cast<int>(i)});
      }
      if (all.empty()) continue;
      std::sort(all.begin(), all.end());
      all.resize(std::min<size_t>(all.size(), static_cast<size_t>(o.k)));
      std::vector<double> w(static_cast<size_t>(num_zones), 0.0);
      for (const auto& [d, i] : all) {
        const double d_sq = std::max(d, o.min_distance_m * o.min_distance_m);
        w[voters[i].zone] +=
            o.power == 2.0 ? 1.0 / d_sq : std::pow(d_sq, -0.5 * o.power);
      }
      int best = 0;
      for (int z = 1; z < num_zones; ++z)
        if (w[z] > w[best]) best = z;
      labels.at<int16_t>(r, c) = static_cast<int16_t>(best);
    }
  }
  return labels;
}

TEST(BuildZoneMap, EqualsTheBruteForceDefinition) {
  for (uint64_t seed : {1, 2, 3}) {
    const Store s = RandomStore(seed);
    for (int k : {1, 5, 9}) {
      for (double max_d : {0.4, 1.5, 8.0}) {
        ZoneOptions o;
        o.k = k;
        o.max_distance_m = max_d;
        o.power = k == 9 ? 1.0 : 2.0;
        o.threads = 2;
        auto zones = BuildZoneMap(s.grid, s.ids, s.voters, o);
        ASSERT_TRUE(zones.has_value());
        const cv::Mat want = ReferenceLabels(s.grid, 5, s.voters, o);
        EXPECT_EQ(cv::countNonZero(zones->labels != want), 0)
            << "seed " << seed << " k " << k << " max " << max_d;
      }
    }
  }
}

TEST(BuildZoneMap, FallbackLiesOnAFreeCellOfTheLargestCluster) {
  const Store s = RandomStore(11);
  auto zones = BuildZoneMap(s.grid, s.ids, s.voters, SingleThread());
  ASSERT_TRUE(zones.has_value());
  for (int z = 0; z < static_cast<int>(zones->zones.size()); ++z) {
    const ZoneSummary& summary = zones->zones[z];
    SCOPED_TRACE(summary.id);
    ASSERT_TRUE(summary.has_fallback);
    const Eigen::Vector2i cell = s.grid.CellOf(summary.fallback_m);
    ASSERT_TRUE(s.grid.Contains(cell.x(), cell.y()));
    EXPECT_EQ(s.grid.at(cell.x(), cell.y()), Cell::kFree);
    EXPECT_EQ(zones->ZoneAt(s.grid, summary.fallback_m), z);
    // Independent check: the 8-connected component of the zone holding the
    // fallback has the largest cluster's size, which is the largest.
    cv::Mat component;
    cv::connectedComponents(zones->labels == z, component, 8, CV_32S);
    const int id = component.at<int>(cell.y(), cell.x());
    ASSERT_GT(id, 0);
    EXPECT_EQ(cv::countNonZero(component == id), summary.clusters[0].cells);
    int total = 0;
    for (size_t i = 0; i < summary.clusters.size(); ++i) {
      total += summary.clusters[i].cells;
      if (i > 0) {
        EXPECT_LE(summary.clusters[i].cells, summary.clusters[i - 1].cells);
      }
    }
    EXPECT_EQ(total, summary.cells);
  }
}

TEST(BuildZoneMap, MedianOutsideACShapedClusterSnapsToItsNearestCell) {
  // 30×30 free, the block of columns 10–29 × rows 10–19 occupied: a "C".
  // Column histogram: cols 0–9 hold 30 cells, cols 10–29 hold 20 (700 in
  // all); the lower median (rank 349) falls in column 12. Rows 0–9 and 20–29
  // hold 30, rows 10–19 hold 10: rank 349 falls in row 14. Cell (12, 14) is
  // occupied; the nearest C cell is (9, 14), 3 cells away (vs (12, 9) at 5).
  OccupancyGrid grid = FreeGrid(30, 30);
  for (int r = 10; r < 20; ++r)
    for (int c = 10; c < 30; ++c) grid.set(c, r, Cell::kOccupied);
  auto zones =
      BuildZoneMap(grid, {"c"}, {{Vector2d(1.5, 1.5), 0}}, SingleThread());
  ASSERT_TRUE(zones.has_value());
  const ZoneSummary& z = zones->zones[0];
  ASSERT_EQ(z.clusters.size(), 1u);
  EXPECT_EQ(z.cells, 700);
  EXPECT_NEAR((z.clusters[0].median_m - grid.CenterOf(12, 14)).norm(), 0, 1e-9);
  EXPECT_NEAR((z.clusters[0].target_m - grid.CenterOf(9, 14)).norm(), 0, 1e-9);
  EXPECT_NEAR((z.fallback_m - grid.CenterOf(9, 14)).norm(), 0, 1e-9);
}

TEST(BuildZoneMap, SeparatedRegionsAreClustersLargestFirst) {
  // A wall at column 5 splits the zone into 5 columns (left) and 14 (right).
  OccupancyGrid grid = FreeGrid(20, 10);
  for (int r = 0; r < 10; ++r) grid.set(5, r, Cell::kOccupied);
  auto zones =
      BuildZoneMap(grid, {"z"}, {{Vector2d(0.2, 0.5), 0}}, SingleThread());
  ASSERT_TRUE(zones.has_value());
  const ZoneSummary& z = zones->zones[0];
  ASSERT_EQ(z.clusters.size(), 2u);
  EXPECT_EQ(z.clusters[0].cells, 140);
  EXPECT_EQ(z.clusters[1].cells, 50);
  EXPECT_GT(z.fallback_m.x(), 0.6);  // in the right part
}

TEST(BuildZoneMap, RejectsBadVotersAndIds) {
  const OccupancyGrid grid = FreeGrid(4, 4);
  auto out_of_range = BuildZoneMap(
      grid, {"a"}, {{Vector2d(0, 0), 0}, {Vector2d(0, 0), 1}}, SingleThread());
  ASSERT_FALSE(out_of_range.has_value());
  EXPECT_EQ(out_of_range.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(out_of_range.error().message.find("voters[1]"), std::string::npos)
      << out_of_range.error().message;
  auto nan = BuildZoneMap(
      grid, {"a"}, {{Vector2d(std::nan(""), 0), 0}}, SingleThread());
  ASSERT_FALSE(nan.has_value());
  EXPECT_NE(nan.error().message.find("voters[0]"), std::string::npos);
  auto dup = BuildZoneMap(grid, {"a", "a"}, {}, SingleThread());
  ASSERT_FALSE(dup.has_value());
  EXPECT_NE(dup.error().message.find("duplicate zone id 'a'"),
            std::string::npos);
  ZoneOptions bad;
  bad.k = 0;
  auto k = BuildZoneMap(grid, {"a"}, {}, bad);
  ASSERT_FALSE(k.has_value());
  EXPECT_NE(k.error().message.find("ZoneOptions.k = 0"), std::string::npos)
      << k.error().message;
}

TEST(ZoneOptions, DefaultsValidateAndRoundTrip) {
  const ZoneOptions defaults;
  EXPECT_TRUE(defaults.Validate().has_value());
  auto back = ZoneOptionsFromJson(ToJson(defaults), "zones");
  ASSERT_TRUE(back.has_value()) << back.error().message;
  EXPECT_EQ(ToJson(*back), ToJson(defaults));
  EXPECT_EQ(back->k, 5);
  EXPECT_EQ(back->power, 2.0);
  ZoneOptions changed;
  changed.k = 7;
  changed.power = 1.5;
  changed.min_distance_m = 0.2;
  changed.max_distance_m = 3;
  changed.threads = 2;
  auto changed_back = ZoneOptionsFromJson(ToJson(changed), "zones");
  ASSERT_TRUE(changed_back.has_value());
  EXPECT_EQ(ToJson(*changed_back), ToJson(changed));
}

TEST(ZoneOptions, StrictJson) {
  auto unknown = ZoneOptionsFromJson({{"kk", 5}}, "zones");
  ASSERT_FALSE(unknown.has_value());
  EXPECT_NE(unknown.error().message.find("zones.kk"), std::string::npos)
      << unknown.error().message;
  auto type = ZoneOptionsFromJson({{"k", 2.5}}, "zones");
  ASSERT_FALSE(type.has_value());
  EXPECT_NE(type.error().message.find("zones.k"), std::string::npos);
  for (const auto& [key, value] :
       std::vector<std::pair<std::string, nlohmann::json>>{
           {"k", 65},
           {"power", -1},
           {"min_distance_m", 0},
           {"max_distance_m", 101},
           {"threads", -1}}) {
    auto range = ZoneOptionsFromJson({{key, value}}, "zones");
    ASSERT_FALSE(range.has_value()) << key;
    EXPECT_NE(range.error().message.find("zones." + key + " = "),
              std::string::npos)
        << range.error().message;
  }
  ZoneOptions bad;
  bad.max_distance_m = 0;
  ASSERT_FALSE(bad.Validate().has_value());
  EXPECT_NE(bad.Validate().error().message.find("ZoneOptions.max_distance_m"),
            std::string::npos);
}

TEST(ZoneMapJson, RoundTripsThroughJsonAndPng) {
  const Store s = RandomStore(5);
  auto zones = BuildZoneMap(s.grid, s.ids, s.voters, SingleThread());
  ASSERT_TRUE(zones.has_value());
  const fs::path dir = TempDir("roundtrip");
  const fs::path png = dir / "zones_index.png";
  ASSERT_TRUE(WriteZoneIndexPng(*zones, png).has_value());
  // On disk: 16-bit, top row first, index + 1.
  const cv::Mat raw = cv::imread(png.string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(raw.type(), CV_16UC1);
  for (int r = 0; r < raw.rows; ++r)
    for (int c = 0; c < raw.cols; ++c)
      ASSERT_EQ(raw.at<uint16_t>(raw.rows - 1 - r, c),
                zones->labels.at<int16_t>(r, c) + 1);
  auto labels = ReadZoneIndexPng(png, 5);
  ASSERT_TRUE(labels.has_value()) << labels.error().message;
  EXPECT_TRUE(SameMat(*labels, zones->labels));
  // Through text, as map.json would carry it.
  const nlohmann::json j = nlohmann::json::parse(ToJson(*zones).dump());
  auto back = ZoneMapFromJson(j, *labels, "map.json:zones");
  ASSERT_TRUE(back.has_value()) << back.error().message;
  EXPECT_EQ(back->zone_ids, zones->zone_ids);
  EXPECT_EQ(ToJson(*back), ToJson(*zones));
  EXPECT_TRUE(SameMat(back->labels, zones->labels));
  EXPECT_EQ(back->zones[2].fallback_m, zones->zones[2].fallback_m);
  fs::remove_all(dir);
}

TEST(ZoneMapJson, ReportsInconsistentInputSpecifically) {
  const Store s = RandomStore(5);
  auto zones = BuildZoneMap(s.grid, s.ids, s.voters, SingleThread());
  ASSERT_TRUE(zones.has_value());
  const nlohmann::json j = ToJson(*zones);
  // Wrong raster size.
  auto size = ZoneMapFromJson(j, zones->labels.colRange(0, 10), "zj");
  ASSERT_FALSE(size.has_value());
  EXPECT_EQ(size.error().code, ErrorCode::kParse);
  EXPECT_NE(size.error().message.find("zj: the zone raster is 10x90"),
            std::string::npos)
      << size.error().message;
  // A count that disagrees with the raster.
  nlohmann::json count = j;
  count["zones"][1]["cells"] = 1;
  auto c = ZoneMapFromJson(count, zones->labels, "zj");
  ASSERT_FALSE(c.has_value());
  EXPECT_NE(c.error().message.find("zj.zones[1].cells = 1"), std::string::npos)
      << c.error().message;
  // An unknown key.
  nlohmann::json extra = j;
  extra["zones"][0]["colour"] = "red";
  auto e = ZoneMapFromJson(extra, zones->labels, "zj");
  ASSERT_FALSE(e.has_value());
  EXPECT_NE(e.error().message.find("zj.zones[0].colour"), std::string::npos)
      << e.error().message;
  // A raster value past the zones.
  cv::Mat wild = zones->labels.clone();
  wild.at<int16_t>(0, 0) = 9;
  auto w = ZoneMapFromJson(j, wild, "zj");
  ASSERT_FALSE(w.has_value());
  EXPECT_NE(w.error().message.find("zone 9"), std::string::npos);
}

TEST(ZoneIndexPng, ReadErrorsAreSpecific) {
  const fs::path dir = TempDir("png_errors");
  auto missing = ReadZoneIndexPng(dir / "nope.png", 3);
  ASSERT_FALSE(missing.has_value());
  EXPECT_EQ(missing.error().code, ErrorCode::kNotFound);
  cv::imwrite((dir / "colour.png").string(),
              cv::Mat(4, 4, CV_8UC3, cv::Scalar(1, 2, 3)));
  auto colour = ReadZoneIndexPng(dir / "colour.png", 3);
  ASSERT_FALSE(colour.has_value());
  EXPECT_NE(colour.error().message.find("single-channel"), std::string::npos);
  cv::Mat high(4, 4, CV_16UC1, cv::Scalar(0));
  high.at<uint16_t>(0, 2) = 4;  // image (x 2, y 0): grid row 3
  cv::imwrite((dir / "high.png").string(), high);
  auto h = ReadZoneIndexPng(dir / "high.png", 3);
  ASSERT_FALSE(h.has_value());
  EXPECT_EQ(h.error().code, ErrorCode::kParse);
  EXPECT_NE(h.error().message.find("pixel (2, 0) = 4 but there are 3 zones"),
            std::string::npos)
      << h.error().message;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace gist::semantic
