#include "gist/map/occupancy_builder.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <vector>

#include "gist/capture/capture.h"

namespace gist::map {
namespace {
namespace fs = std::filesystem;

// A hand-made room, in the map frame (x, y on the floor, heights above the
// floor): walls around [0, 6] × [0, 4], a 2.5 m ceiling and one 1 m high box.
// World = (map x, floor + height, −map y), world +y up; the floor is at world
// y = kFloorY, as ARKit puts its origin where tracking started (near the
// phone, not on the floor).
constexpr double kFloorY = -1.30;
constexpr double kRoomX = 6.0, kRoomY = 4.0, kCeilingH = 2.5;
const Eigen::Vector3d kBoxLo(3.5, 1.5, 0.0);  // map x, y, height
const Eigen::Vector3d kBoxHi(4.5, 2.5, 1.0);
constexpr double kEyeHeightM = 1.35;
constexpr double kPitchDownDeg = 10.0;

Eigen::Vector3d WorldOf(double x, double y, double height) {
  return {x, kFloorY + height, -y};
}
Eigen::Vector3d MapOf(const Eigen::Vector3d& w) {
  return {w.x(), -w.z(), w.y() - kFloorY};
}

// Camera-to-world in the Stray convention (camera +x right, +y down, +z
// forward) for a phone at map (x, y), heading yaw (counter-clockwise from map
// +x), pitched down.
Eigen::Isometry3d Pose(double x, double y, double yaw_rad) {
  const double pitch = kPitchDownDeg * M_PI / 180.0;
  const Eigen::Vector3d forward(std::cos(pitch) * std::cos(yaw_rad),
                                -std::sin(pitch),
                                -std::cos(pitch) * std::sin(yaw_rad));
  const Eigen::Vector3d right =
      forward.cross(Eigen::Vector3d::UnitY()).normalized();
  const Eigen::Vector3d down = forward.cross(right);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = right;
  T.linear().col(1) = down;
  T.linear().col(2) = forward;
  T.translation() = WorldOf(x, y, kEyeHeightM);
  return T;
}

// Distance along a unit map-frame ray (x, y, height) to the room's surfaces:
// the inside of the room box and the outside of the obstacle box.
double CastRay(const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  double t_room = std::numeric_limits<double>::infinity();
  const Eigen::Vector3d room_hi(kRoomX, kRoomY, kCeilingH);
  for (int a = 0; a < 3; ++a) {  // exit of the room box
    if (d[a] > 0) t_room = std::min(t_room, (room_hi[a] - o[a]) / d[a]);
    if (d[a] < 0) t_room = std::min(t_room, (0.0 - o[a]) / d[a]);
  }
  double t_in = 0, t_out = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {  // slab test for the box
    if (d[a] == 0) {
      if (o[a] < kBoxLo[a] || o[a] > kBoxHi[a]) return t_room;
      continue;
    }
    double t0 = (kBoxLo[a] - o[a]) / d[a], t1 = (kBoxHi[a] - o[a]) / d[a];
    if (t0 > t1) std::swap(t0, t1);
    t_in = std::max(t_in, t0);
    t_out = std::min(t_out, t1);
  }
  return t_in <= t_out && t_in > 0 ? std::min(t_room, t_in) : t_room;
}

capture::Intrinsics RgbK() {
  capture::Intrinsics k;
  k.width = 960;
  k.height = 720;
  k.fx = k.fy = 0.5 * 960 / std::tan(30.0 * M_PI / 180.0);  // 60° wide
  k.cx = 480;
  k.cy = 360;
  return k;
}

// uint16 z-depth in mm, exact up to the mm rounding; 0 beyond 5 m.
cv::Mat RenderDepth(const Eigen::Isometry3d& world_T_camera) {
  const capture::Intrinsics k =
      RgbK().Scaled(capture::kDepthWidth, capture::kDepthHeight);
  cv::Mat depth(k.height, k.width, CV_16UC1);
  const Eigen::Vector3d o = MapOf(world_T_camera.translation());
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const Eigen::Vector3d ray_camera(
          (u + 0.5 - k.cx) / k.fx, (v + 0.5 - k.cy) / k.fy, 1.0);
      const Eigen::Vector3d w = world_T_camera.linear() * ray_camera;
      const Eigen::Vector3d d = Eigen::Vector3d(w.x(), -w.z(), w.y());
      const double t = CastRay(o, d.normalized());  // metres along the ray
      const double z = t / d.norm();                // along the optical axis
      depth.at<uint16_t>(v, u) =
          t > 5.0 ? 0 : static_cast<uint16_t>(std::lround(1000 * z));
    }
  }
  return depth;
}

fs::path TempDir(const std::string& name) {
  return fs::temp_directory_path() /
         ("gist_occupancy_test_" + name + "_" + std::to_string(::getpid()));
}

// Writes the room capture (no RGB, no confidence) from 8 stations × 8
// headings. The odometry drifts up by vertical_drift_m over the walk
// (linearly; depth is rendered from the true poses).
fs::path WriteRoomCapture(const std::string& name,
                          double vertical_drift_m = 0) {
  const fs::path dir = TempDir(name);
  fs::remove_all(dir);
  auto writer = capture::CaptureWriter::Create(dir, RgbK(), {});
  GIST_CHECK(writer.has_value(), "writer");
  const double stations[][2] = {{1.0, 1.0},
                                {1.0, 3.0},
                                {2.5, 1.0},
                                {2.5, 3.0},
                                {4.0, 0.8},
                                {4.0, 3.2},
                                {5.3, 1.0},
                                {5.3, 3.0}};
  std::vector<capture::Frame> frames;
  for (const auto& s : stations) {
    for (int h = 0; h < 8; ++h) {
      capture::Frame f;
      f.index = static_cast<int>(frames.size());
      f.id = capture::FrameId(f.index);
      f.timestamp_s = 0.1 * f.index;
      const Eigen::Isometry3d truth = Pose(s[0], s[1], h * M_PI / 4);
      f.world_T_camera = truth;
      f.world_T_camera.translation().y() += vertical_drift_m * f.index / 63.0;
      GIST_CHECK(
          writer->WriteFrame(f.index, cv::Mat(), RenderDepth(truth), cv::Mat())
              .has_value(),
          "write frame");
      frames.push_back(f);
    }
  }
  GIST_CHECK(writer->Finish(frames, {}).has_value(), "finish");
  return dir;
}

const capture::Capture& RoomCapture() {
  // Removes the capture folder when the test binary exits.
  static const struct Folder {
    fs::path path = WriteRoomCapture("room");
    ~Folder() { fs::remove_all(path); }
  } folder;
  static const capture::Capture capture = [] {
    auto c = capture::Capture::Open(folder.path);
    GIST_CHECK(c.has_value(), c.has_value() ? "" : c.error().message);
    return *std::move(c);
  }();
  return capture;
}

const OccupancyBuild& RoomBuild() {
  static const OccupancyBuild build = [] {
    auto b = BuildOccupancy(RoomCapture(), OccupancyOptions{});
    GIST_CHECK(b.has_value(), b.has_value() ? "" : b.error().message);
    return *std::move(b);
  }();
  return build;
}

// Share of the cells whose centre lies in [lo, hi] that satisfy `pred`.
template <typename Pred>
double ShareIn(const OccupancyGrid& g,
               Eigen::Vector2d lo,
               Eigen::Vector2d hi,
               Pred pred,
               int* count = nullptr) {
  int n = 0, yes = 0;
  for (int row = 0; row < g.height(); ++row) {
    for (int col = 0; col < g.width(); ++col) {
      const Eigen::Vector2d c = g.CenterOf(col, row);
      if (c.x() < lo.x() || c.y() < lo.y() || c.x() > hi.x() || c.y() > hi.y())
        continue;
      ++n;
      yes += pred(col, row) ? 1 : 0;
    }
  }
  if (count != nullptr) *count = n;
  return n == 0 ? 0.0 : static_cast<double>(yes) / n;
}

bool OccupiedNear(const OccupancyGrid& g, int col, int row) {
  for (int dr = -1; dr <= 1; ++dr) {
    for (int dc = -1; dc <= 1; ++dc) {
      if (g.Contains(col + dc, row + dr) &&
          g.at(col + dc, row + dr) == Cell::kOccupied)
        return true;
    }
  }
  return false;
}

TEST(OccupancyBuilder, EstimatesTheFloorHeight) {
  const OccupancyBuild& b = RoomBuild();
  // Exact depth up to mm rounding: the floor mode is within a few mm.
  EXPECT_NEAR(b.floor_height_m, kFloorY, 0.02);
  EXPECT_NEAR(b.camera_height_m, kEyeHeightM, 0.02);
  EXPECT_EQ(b.frames_total, 64);
  EXPECT_EQ(b.frames_used, 64);
  EXPECT_GT(b.points_floor, 0);
  EXPECT_GT(b.points_obstacle, 0);
  EXPECT_GT(b.points_above_slice, 0);  // the ceiling
  EXPECT_EQ(b.points_below_floor, 0);
  EXPECT_EQ(b.points_used() + b.pixels_no_return + b.pixels_low_confidence +
                b.pixels_out_of_range + b.points_below_floor,
            b.pixels_sampled);
}

TEST(OccupancyBuilder, GridIsOnTheResolutionLatticeWithAMargin) {
  const OccupancyGrid& g = RoomBuild().grid;
  EXPECT_DOUBLE_EQ(g.resolution_m(), 0.05);
  for (int a = 0; a < 2; ++a) {
    const double k = g.origin_m()[a] / 0.05;
    EXPECT_NEAR(k, std::round(k), 1e-9) << "axis " << a;
  }
  // Walls at 0 and 6 / 4 (hits at most a cell beyond), 0.5 m margin.
  EXPECT_NEAR(g.origin_m().x(), -0.55, 0.051);
  EXPECT_NEAR(g.origin_m().y(), -0.55, 0.051);
  EXPECT_NEAR(g.origin_m().x() + g.width() * 0.05, kRoomX + 0.55, 0.051);
  EXPECT_NEAR(g.origin_m().y() + g.height() * 0.05, kRoomY + 0.55, 0.051);
}

TEST(OccupancyBuilder, WallsAndObstacleAreOccupied) {
  const OccupancyGrid& g = RoomBuild().grid;
  auto near_wall = [&](int col, int row) { return OccupiedNear(g, col, row); };
  // Every cell along each wall line (within 4 cm of it, away from the
  // corners) has an occupied cell within one cell: the walls are closed.
  const double e = 0.04;
  EXPECT_EQ(ShareIn(g, {-e, 0.2}, {e, kRoomY - 0.2}, near_wall), 1.0);
  EXPECT_EQ(
      ShareIn(g, {kRoomX - e, 0.2}, {kRoomX + e, kRoomY - 0.2}, near_wall),
      1.0);
  EXPECT_EQ(ShareIn(g, {0.2, -e}, {kRoomX - 0.2, e}, near_wall), 1.0);
  EXPECT_EQ(
      ShareIn(g, {0.2, kRoomY - e}, {kRoomX - 0.2, kRoomY + e}, near_wall),
      1.0);
  // The box footprint (its outline and its top, seen from 0.35 m above) is
  // occupied.
  auto occupied = [&](int col, int row) {
    return g.at(col, row) == Cell::kOccupied;
  };
  const Eigen::Vector2d box_lo = kBoxLo.head<2>(), box_hi = kBoxHi.head<2>();
  EXPECT_GE(ShareIn(g, box_lo, box_hi, occupied), 0.95);
  EXPECT_EQ(ShareIn(g, box_lo, box_hi, near_wall), 1.0);
}

TEST(OccupancyBuilder, InteriorIsFreeAndOutsideUnknown) {
  const OccupancyGrid& g = RoomBuild().grid;
  // Interior: inside the walls and outside the box by more than a cell and a
  // half (hits spill at most into the adjacent cell).
  const double m = 0.075;
  int n = 0, free = 0, occupied = 0;
  for (int row = 0; row < g.height(); ++row) {
    for (int col = 0; col < g.width(); ++col) {
      const Eigen::Vector2d c = g.CenterOf(col, row);
      const bool in_room =
          c.x() > m && c.y() > m && c.x() < kRoomX - m && c.y() < kRoomY - m;
      const bool near_box = c.x() > kBoxLo.x() - m && c.y() > kBoxLo.y() - m &&
                            c.x() < kBoxHi.x() + m && c.y() < kBoxHi.y() + m;
      if (!in_room || near_box) continue;
      ++n;
      free += g.at(col, row) == Cell::kFree;
      occupied += g.at(col, row) == Cell::kOccupied;
    }
  }
  ASSERT_GT(n, 8000);
  EXPECT_EQ(occupied, 0);
  EXPECT_GE(static_cast<double>(free) / n, 0.99) << free << " / " << n;
  // Outside: more than a cell beyond the walls nothing is known (no ray
  // leaves the room).
  int outside = 0, known_outside = 0;
  for (int row = 0; row < g.height(); ++row) {
    for (int col = 0; col < g.width(); ++col) {
      const Eigen::Vector2d c = g.CenterOf(col, row);
      if (c.x() > -m && c.y() > -m && c.x() < kRoomX + m && c.y() < kRoomY + m)
        continue;
      ++outside;
      known_outside += g.at(col, row) != Cell::kUnknown;
    }
  }
  ASSERT_GT(outside, 1000);
  EXPECT_EQ(known_outside, 0);
}

// Vertical odometry drift of 0.3 m over the walk (three times the slice's
// lower bound): with one floor height the floor at the ends of the walk would
// be taken for obstacles; per-segment floors follow it.
TEST(OccupancyBuilder, FollowsVerticalDrift) {
  const fs::path dir = WriteRoomCapture("drift", 0.3);
  auto capture = capture::Capture::Open(dir);
  ASSERT_TRUE(capture.has_value()) << capture.error().message;
  OccupancyOptions o;
  o.floor_segment_frames = 16;  // two stations each
  auto b = BuildOccupancy(*capture, o);
  ASSERT_TRUE(b.has_value()) << b.error().message;
  EXPECT_EQ(b->floor_segments, 4);
  // Segment centres at frames 7.5 … 55.5, 0.3 · 48 / 63 m apart; within a
  // segment the floor spreads over 0.3 · 15 / 63 = 7 cm, so its mode lies
  // within half that of the centre's height.
  EXPECT_NEAR(b->floor_max_m - b->floor_min_m, 0.3 * 48 / 63, 0.07);
  EXPECT_NEAR(b->floor_min_m, kFloorY + 0.3 * 7.5 / 63, 0.036);
  EXPECT_NEAR(b->floor_max_m, kFloorY + 0.3 * 55.5 / 63, 0.036);
  const OccupancyGrid& g = b->grid;
  auto occupied = [&](int col, int row) {
    return g.at(col, row) == Cell::kOccupied;
  };
  auto free = [&](int col, int row) { return g.at(col, row) == Cell::kFree; };
  // The open floor between the stations and the box stays free.
  EXPECT_EQ(ShareIn(g, {0.3, 0.3}, {3.2, 3.7}, occupied), 0.0);
  EXPECT_GE(ShareIn(g, {0.3, 0.3}, {3.2, 3.7}, free), 0.99);
  EXPECT_GE(ShareIn(g, kBoxLo.head<2>(), kBoxHi.head<2>(), occupied), 0.9);
  // One floor for the whole walk: the floor seen at its ends is ±0.15 m off,
  // beyond the slice's 0.1 m, and turns into obstacles.
  o.floor_segment_frames = 64;
  auto single = BuildOccupancy(*capture, o);
  ASSERT_TRUE(single.has_value());
  EXPECT_EQ(single->floor_segments, 1);
  EXPECT_GT(ShareIn(single->grid,
                    {0.3, 0.3},
                    {3.2, 3.7},
                    [&](int c, int r) {
                      return single->grid.at(c, r) == Cell::kOccupied;
                    }),
            0.05);
  fs::remove_all(dir);
}

TEST(OccupancyBuilder, ResultIsIdenticalForAnyThreadCount) {
  OccupancyOptions one;
  one.threads = 1;
  OccupancyOptions two;
  two.threads = 2;
  OccupancyOptions five;
  five.threads = 5;
  auto a = BuildOccupancy(RoomCapture(), one);
  auto b = BuildOccupancy(RoomCapture(), two);
  auto c = BuildOccupancy(RoomCapture(), five);
  ASSERT_TRUE(a && b && c);
  EXPECT_EQ(a->grid.cells(), b->grid.cells());
  EXPECT_EQ(a->grid.cells(), c->grid.cells());
  EXPECT_EQ(a->grid.origin_m(), b->grid.origin_m());
  // Everything but the thread count itself is equal in the summaries.
  nlohmann::json ja = ToJson(*a), jb = ToJson(*b);
  ja["options"].erase("threads");
  jb["options"].erase("threads");
  EXPECT_EQ(ja.dump(), jb.dump());
  EXPECT_EQ(a->floor_height_m, b->floor_height_m);  // bit for bit
}

TEST(OccupancyBuilder, FrameStrideUsesFewerFrames) {
  OccupancyOptions o;
  o.frame_stride = 8;  // one heading per station
  auto b = BuildOccupancy(RoomCapture(), o);
  ASSERT_TRUE(b.has_value()) << b.error().message;
  EXPECT_EQ(b->frames_used, 8);
  EXPECT_LT(b->free_cells, RoomBuild().free_cells);
}

TEST(OccupancyBuilder, ReportsProgressInTwoSteps) {
  struct Recorder : Progress {
    std::vector<std::pair<std::string, int64_t>> steps;
    int64_t advanced = 0;
    void Begin(std::string_view label, int64_t total) override {
      steps.emplace_back(std::string(label), total);
    }
    void Advance(int64_t units) override { advanced += units; }
    void End() override {}
  } recorder;
  OccupancyOptions o;
  o.floor_sample_frames = 10;  // raised to 30, the minimum per floor segment
  ASSERT_TRUE(BuildOccupancy(RoomCapture(), o, recorder).has_value());
  ASSERT_EQ(recorder.steps.size(), 2u);
  EXPECT_EQ(recorder.steps[0],
            (std::pair<std::string, int64_t>{"occupancy floor", 30}));
  EXPECT_EQ(recorder.steps[1],
            (std::pair<std::string, int64_t>{"occupancy", 64}));
  EXPECT_EQ(recorder.advanced, 94);
}

TEST(OccupancyBuilder, BrokenDepthFrameIsAnErrorNamingTheFile) {
  const fs::path dir = WriteRoomCapture("broken");
  {
    std::ofstream out(dir / "depth" / "000005.png",
                      std::ios::binary | std::ios::trunc);
    out << "not a png";
  }
  auto capture = capture::Capture::Open(dir);
  ASSERT_TRUE(capture.has_value()) << capture.error().message;
  for (int threads : {1, 2}) {
    OccupancyOptions o;
    o.threads = threads;
    auto b = BuildOccupancy(*capture, o);
    ASSERT_FALSE(b.has_value());
    EXPECT_NE(b.error().message.find("000005.png"), std::string::npos)
        << b.error().message;
  }
  fs::remove_all(dir);
}

TEST(OccupancyBuilder, InvalidOptionsAreRejectedNamingTheField) {
  OccupancyOptions o;
  o.max_range_m = -1;
  auto b = BuildOccupancy(RoomCapture(), o);
  ASSERT_FALSE(b.has_value());
  EXPECT_EQ(b.error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(b.error().message,
            "occupancy.max_range_m = -1: must be in (0, 20]");
  o = {};
  o.slice_max_height_m = 0.05;
  ASSERT_FALSE(o.Validate().has_value());
  EXPECT_NE(o.Validate().error().message.find("occupancy.slice_max_height_m"),
            std::string::npos);
}

TEST(OccupancyOptions, DefaultsValidate) {
  EXPECT_TRUE(OccupancyOptions{}.Validate().has_value());
  EXPECT_EQ(OccupancyOptions{}.resolution_m, 0.05);  // the paper's map
}

TEST(OccupancyOptions, JsonRoundTrip) {
  OccupancyOptions o;
  o.resolution_m = 0.1;
  o.min_confidence = 2;
  o.pixel_stride = 4;
  o.slice_max_height_m = 1.8;
  o.occupied_min_hit_fraction = 0.35;
  o.threads = 1;
  auto back = OccupancyOptionsFromJson(ToJson(o), "occupancy");
  ASSERT_TRUE(back.has_value()) << back.error().message;
  EXPECT_EQ(ToJson(*back), ToJson(o));
  auto defaults =
      OccupancyOptionsFromJson(ToJson(OccupancyOptions{}), "occupancy");
  ASSERT_TRUE(defaults.has_value());
  EXPECT_EQ(ToJson(*defaults), ToJson(OccupancyOptions{}));
  // An empty object is the defaults.
  auto empty = OccupancyOptionsFromJson(nlohmann::json::object(), "o");
  ASSERT_TRUE(empty.has_value());
  EXPECT_EQ(ToJson(*empty), ToJson(OccupancyOptions{}));
}

TEST(OccupancyOptions, UnknownKeyIsRejected) {
  nlohmann::json j = ToJson(OccupancyOptions{});
  j["resolution"] = 0.05;
  auto o = OccupancyOptionsFromJson(j, "map.json: occupancy");
  ASSERT_FALSE(o.has_value());
  EXPECT_EQ(o.error().message, "map.json: occupancy.resolution: unknown key");
}

TEST(OccupancyOptions, BadValuesAreRejectedNamingTheField) {
  auto o = OccupancyOptionsFromJson({{"pixel_stride", 0}}, "occupancy");
  ASSERT_FALSE(o.has_value());
  EXPECT_EQ(o.error().message,
            "occupancy.pixel_stride = 0: must be in [1, 16]");
  o = OccupancyOptionsFromJson({{"min_confidence", 1.5}}, "occupancy");
  ASSERT_FALSE(o.has_value());
  EXPECT_EQ(o.error().message, "occupancy.min_confidence: must be an integer");
  o = OccupancyOptionsFromJson({{"resolution_m", 0.001}}, "occupancy");
  ASSERT_FALSE(o.has_value());
  EXPECT_EQ(o.error().message,
            "occupancy.resolution_m = 0.001: must be in [0.01, 1]");
  o = OccupancyOptionsFromJson(nlohmann::json::array(), "occupancy");
  ASSERT_FALSE(o.has_value());
}

}  // namespace
}  // namespace gist::map
