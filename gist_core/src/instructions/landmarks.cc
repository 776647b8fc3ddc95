#include "gist/instructions/landmarks.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include "gist/common/json_reader.h"
#include "gist/map/line_cells.h"

namespace gist::instructions {
namespace {

Status Range(
    std::string_view name, double v, double lo, double hi, bool open_lo) {
  if ((open_lo ? v > lo : v >= lo) && v <= hi) return Ok();
  std::ostringstream msg;
  msg << "landmarks." << name << " = " << v << ": must be in "
      << (open_lo ? "(" : "[") << lo << ", " << hi << "]";
  return InvalidArgument(msg.str());
}

}  // namespace

Status LandmarkOptions::Validate() const {
  GIST_RETURN_IF_ERROR(Range("radius_m", radius_m, 0.0, 20.0, true));
  return Range(
      "los_end_tolerance_m", los_end_tolerance_m, 0.0, 2.0, /*open_lo=*/false);
}

nlohmann::json ToJson(const LandmarkOptions& o) {
  return {{"radius_m", o.radius_m},
          {"los_end_tolerance_m", o.los_end_tolerance_m},
          {"sharp_only", o.sharp_only}};
}

Result<LandmarkOptions> LandmarkOptionsFromJson(const nlohmann::json& j,
                                                std::string_view source) {
  LandmarkOptions o;
  JsonReader r(j, std::string(source));
  r.Optional("radius_m", o.radius_m);
  r.Optional("los_end_tolerance_m", o.los_end_tolerance_m);
  r.Optional("sharp_only", o.sharp_only);
  GIST_RETURN_IF_ERROR(r.Finish());
  if (auto s = o.Validate(); !s)
    return InvalidArgument(std::string(source) + ": " + s.error().message);
  return o;
}

bool LineOfSight(const map::OccupancyGrid& grid,
                 const Eigen::Vector2d& from_m,
                 const Eigen::Vector2d& to_m,
                 double end_tolerance_m) {
  const Eigen::Vector2i a = grid.CellOf(from_m);
  const Eigen::Vector2i b = grid.CellOf(to_m);
  if (!grid.Contains(a.x(), a.y()) || !grid.Contains(b.x(), b.y()))
    return false;
  const double tol2 = end_tolerance_m * end_tolerance_m;
  return map::VisitLineCells(a, b, [&](int col, int row) {
    if (grid.at(col, row) != map::Cell::kOccupied) return true;
    return (grid.CenterOf(col, row) - to_m).squaredNorm() <= tol2;
  });
}

Result<std::vector<Landmark>> FindLandmarks(
    const routing::RouteResult& route,
    const map::OccupancyGrid& grid,
    const std::vector<semantic::Product>& products,
    const std::vector<std::string>& categories,
    const LandmarkOptions& options) {
  GIST_RETURN_IF_ERROR(options.Validate());
  if (categories.size() != products.size())
    return InvalidArgument("FindLandmarks: categories has " +
                           std::to_string(categories.size()) + " entries for " +
                           std::to_string(products.size()) + " products");
  // Best candidate per category: the nearest to its probe point.
  std::map<std::string, Landmark> best;
  const double r2 = options.radius_m * options.radius_m;
  for (size_t s = 0; s < route.segments.size(); ++s) {
    const routing::RouteSegment& seg = route.segments[s];
    const Eigen::Vector2d chord = seg.end_m - seg.start_m;
    const double len = chord.norm();
    if (len <= 1e-9) continue;
    const Eigen::Vector2d dir = chord / len;
    const Eigen::Vector2d mid = 0.5 * (seg.start_m + seg.end_m);
    for (size_t p = 0; p < products.size(); ++p) {
      const semantic::Product& prod = products[p];
      if (categories[p].empty() || (options.sharp_only && !prod.sharp))
        continue;
      const Eigen::Vector2d d = prod.position_m - mid;
      const double dist2 = d.squaredNorm();
      if (dist2 > r2) continue;
      auto it = best.find(categories[p]);
      if (it != best.end() &&
          it->second.distance_m * it->second.distance_m <= dist2)
        continue;
      if (!LineOfSight(grid, mid, prod.position_m, options.los_end_tolerance_m))
        continue;
      Landmark m;
      m.category = categories[p];
      m.product = static_cast<int>(p);
      m.segment = static_cast<int>(s);
      m.position_m = prod.position_m;
      m.distance_m = std::sqrt(dist2);
      m.along_m =
          std::clamp((prod.position_m - seg.start_m).dot(dir), 0.0, len);
      const double cross = dir.x() * d.y() - dir.y() * d.x();
      m.side = std::abs(cross) < 1e-9 ? routing::Side::kOn
               : cross > 0            ? routing::Side::kLeft
                                      : routing::Side::kRight;
      best[categories[p]] = m;
    }
  }
  std::vector<Landmark> out;
  out.reserve(best.size());
  for (auto& [cat, m] : best) out.push_back(std::move(m));
  std::sort(out.begin(), out.end(), [](const Landmark& a, const Landmark& b) {
    if (a.segment != b.segment) return a.segment < b.segment;
    if (a.along_m != b.along_m) return a.along_m < b.along_m;
    return a.category < b.category;
  });
  return out;
}

nlohmann::json ToJson(const Landmark& m) {
  return {{"category", m.category},
          {"product", m.product},
          {"segment", m.segment},
          {"position_m", {m.position_m.x(), m.position_m.y()}},
          {"distance_m", m.distance_m},
          {"along_m", m.along_m},
          {"side", std::string(routing::SideName(m.side))}};
}

}  // namespace gist::instructions
