#include "gist/map/structure_axis.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "gist/common/random.h"

namespace gist::map {
namespace {

constexpr double kDeg = std::numbers::pi / 180;

// A shop corner as a scan sees it: two shelf faces at a right angle and a
// gondola end, 1 cm of range noise, thinned to about 5 cm spacing, turned
// by `angle` in the scan's frame; plus `clutter` of uniform points.
std::vector<Eigen::Vector2f> ShopScan(double angle,
                                      double clutter,
                                      uint64_t seed) {
  Rng rng(seed);
  std::vector<Eigen::Vector2d> local;
  for (double s = 0; s < 3.0; s += 0.05) local.emplace_back(s, 0.0);    // face
  for (double s = 0; s < 2.0; s += 0.05) local.emplace_back(0.0, s);    // face
  for (double s = 1.0; s < 1.9; s += 0.05) local.emplace_back(s, 1.2);  // end
  const int extra =
      static_cast<int>(clutter * static_cast<double>(local.size()));
  for (int i = 0; i < extra; ++i)
    local.emplace_back(rng.Uniform(-1, 3), rng.Uniform(-1, 2));
  const Eigen::Rotation2Dd r(angle);
  std::vector<Eigen::Vector2f> out;
  for (const Eigen::Vector2d& p : local) {
    const Eigen::Vector2d noise(0.01 * rng.Normal(), 0.01 * rng.Normal());
    out.push_back((r * p + noise + Eigen::Vector2d(4, -2)).cast<float>());
  }
  return out;
}

TEST(DominantAxis, FindsTheDirectionOfARectilinearScan) {
  for (double deg : {0.0, 17.3, -31.0, 44.5}) {
    const StructureAxis a = DominantAxis(ShopScan(deg * kDeg, 0.0, 1), {});
    ASSERT_TRUE(a.found) << deg;
    EXPECT_NEAR(WrapQuarterTurn(a.angle_rad - deg * kDeg), 0.0, 0.3 * kDeg)
        << deg << "° found as " << a.angle_rad / kDeg << "°";
    EXPECT_GE(a.angle_rad, -std::numbers::pi / 4);
    EXPECT_LT(a.angle_rad, std::numbers::pi / 4);
    EXPECT_GT(a.support, 0.8);
  }
}

TEST(DominantAxis, ToleratesClutter) {
  const StructureAxis a = DominantAxis(ShopScan(12 * kDeg, 0.4, 2), {});
  ASSERT_TRUE(a.found);
  EXPECT_NEAR(a.angle_rad, 12 * kDeg, 0.5 * kDeg);
}

TEST(DominantAxis, FindsNothingInScatterOrInTooFewPoints) {
  Rng rng(3);
  std::vector<Eigen::Vector2f> scatter;
  for (int i = 0; i < 300; ++i)
    scatter.emplace_back(rng.Uniform(0, 3), rng.Uniform(0, 3));
  EXPECT_FALSE(DominantAxis(scatter, {}).found);
  EXPECT_FALSE(DominantAxis({}, {}).found);
  std::vector<Eigen::Vector2f> short_wall;
  for (int i = 0; i < 10; ++i) short_wall.emplace_back(0.05f * i, 0.0f);
  EXPECT_FALSE(DominantAxis(short_wall, {}).found);  // below min_lines
}

TEST(DominantAxis, TwoEqualDirectionsAreNotOneAxis) {
  // Faces at 0° and at 30° in equal measure: neither holds half the lines
  // within the peak window.
  std::vector<Eigen::Vector2f> pts;
  const Eigen::Rotation2Dd r(30 * kDeg);
  for (double s = 0; s < 3.0; s += 0.05) {
    pts.emplace_back(static_cast<float>(s), 0.0f);
    const Eigen::Vector2d q = r * Eigen::Vector2d(s, 0) + Eigen::Vector2d(0, 2);
    pts.push_back(q.cast<float>());
  }
  const StructureAxis a = DominantAxis(pts, {});
  EXPECT_FALSE(a.found);
  EXPECT_LT(a.support, 0.6);
}

TEST(StructureAxisOptions, ValidatesRanges) {
  StructureAxisOptions o;
  EXPECT_TRUE(o.Validate().has_value());
  o.min_support = 1.5;
  EXPECT_FALSE(o.Validate().has_value());
}

TEST(WrapQuarterTurn, WrapsToAQuarterTurn) {
  EXPECT_NEAR(WrapQuarterTurn(50 * kDeg), -40 * kDeg, 1e-12);
  EXPECT_NEAR(WrapQuarterTurn(-46 * kDeg), 44 * kDeg, 1e-12);
  EXPECT_NEAR(WrapQuarterTurn(180 * kDeg), 0, 1e-12);
}

}  // namespace
}  // namespace gist::map
