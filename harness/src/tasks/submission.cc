#include "tasks/submission.h"

#include <cmath>
#include <numbers>
#include <set>
#include <sstream>

#include "gist/common/json_reader.h"
#include "gist/common/strings.h"
#include "gist/io/atomic_file.h"
#include "gist/io/bounded_read.h"
#include "gist/topology/graph_io.h"

namespace gist::harness::tasks {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// A CSV of one row per frame and hypothesis: far below this for any walk.
constexpr uint64_t kMaxCsvBytes = uint64_t{64} << 20;
// Hypotheses per frame: the localizer's k is 5.
constexpr int kMaxRanks = 100;

bool Exists(const fs::path& p) {
  std::error_code ec;
  return fs::exists(fs::symlink_status(p, ec));
}

// [x, y], finite.
Result<Eigen::Vector2d> ReadPoint(const json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 2 || !j[0].is_number() ||
      !j[1].is_number()) {
    return ParseError(where + ": expected [x, y] in metres");
  }
  const Eigen::Vector2d p(j[0].get<double>(), j[1].get<double>());
  if (!p.allFinite()) return ParseError(where + ": not finite");
  return p;
}

// The document's format_version and its one array `key`.
Result<const json*> ReadArrayDoc(const json& doc,
                                 const std::string& file,
                                 const char* key) {
  JsonReader r(doc, file);
  int version = 0;
  r.Required("format_version", version);
  json array;
  r.Required(key, array);
  GIST_RETURN_IF_ERROR(r.Finish());
  if (version != kSubmissionFormatVersion) {
    return ParseError(StrFormat("%s: format_version = %d: this gist reads %d",
                                file.c_str(),
                                version,
                                kSubmissionFormatVersion));
  }
  if (!doc[key].is_array())
    return ParseError(file + "." + key + ": must be an array");
  return &doc[key];
}

Result<std::vector<SubmittedProduct>> ReadProducts(const fs::path& path) {
  const std::string file = path.string();
  GIST_ASSIGN_OR_RETURN(const json doc, ReadJsonFile(file));
  GIST_ASSIGN_OR_RETURN(const json* list, ReadArrayDoc(doc, file, "products"));
  std::vector<SubmittedProduct> out;
  for (size_t i = 0; i < list->size(); ++i) {
    const std::string where = StrFormat("%s: products[%zu]", file.c_str(), i);
    SubmittedProduct p;
    json position;
    JsonReader r((*list)[i], where);
    r.Required("label", p.label);
    r.Required("position_m", position);
    r.Optional("brand", p.brand);
    r.Optional("category", p.category);
    r.Optional("sharp", p.sharp);
    GIST_RETURN_IF_ERROR(r.Finish());
    if (p.label.empty()) return ParseError(where + ".label: empty");
    GIST_ASSIGN_OR_RETURN(p.position_m,
                          ReadPoint(position, where + ".position_m"));
    out.push_back(std::move(p));
  }
  return out;
}

Result<std::vector<SubmittedAnswer>> ReadSearch(const fs::path& path,
                                                const TaskIds& ids) {
  const std::string file = path.string();
  GIST_ASSIGN_OR_RETURN(const json doc, ReadJsonFile(file));
  GIST_ASSIGN_OR_RETURN(const json* list, ReadArrayDoc(doc, file, "answers"));
  std::map<std::string, SubmittedAnswer> by_id;
  const std::set<std::string> known(ids.queries.begin(), ids.queries.end());
  for (size_t i = 0; i < list->size(); ++i) {
    const std::string where = StrFormat("%s: answers[%zu]", file.c_str(), i);
    SubmittedAnswer a;
    json targets = json::array();
    double route_m = 0.0;
    JsonReader r((*list)[i], where);
    r.Required("query", a.query);
    r.Required("targets", targets);
    r.Optional("route_m", route_m);
    GIST_RETURN_IF_ERROR(r.Finish());
    if ((*list)[i].contains("route_m")) {
      if (route_m < 0) return ParseError(where + ".route_m: negative");
      a.route_m = route_m;
    }
    if (!known.count(a.query)) {
      return ParseError(where + ".query = \"" + a.query +
                        "\": the pack has no such query");
    }
    if (by_id.count(a.query)) {
      return ParseError(where + ".query = \"" + a.query + "\": answered twice");
    }
    if (!targets.is_array())
      return ParseError(where + ".targets: must be an array");
    for (size_t k = 0; k < targets.size(); ++k) {
      const std::string tw = StrFormat("%s.targets[%zu]", where.c_str(), k);
      SubmittedTarget t;
      std::string kind;
      json position;
      JsonReader tr(targets[k], tw);
      tr.Required("kind", kind);
      tr.Required("label", t.label);
      tr.Required("position_m", position);
      tr.Optional("brand", t.brand);
      tr.Optional("category", t.category);
      GIST_RETURN_IF_ERROR(tr.Finish());
      if (kind == "product") {
        t.kind = TargetKind::kProduct;
      } else if (kind == "zone") {
        t.kind = TargetKind::kZone;
      } else {
        return ParseError(tw + ".kind = \"" + kind +
                          "\": expected \"product\" or \"zone\"");
      }
      GIST_ASSIGN_OR_RETURN(t.position_m,
                            ReadPoint(position, tw + ".position_m"));
      a.targets.push_back(std::move(t));
    }
    by_id[a.query] = std::move(a);
  }
  // In the pack's order; an unanswered query is an answer with no target.
  std::vector<SubmittedAnswer> out;
  for (const std::string& id : ids.queries) {
    auto it = by_id.find(id);
    if (it != by_id.end()) {
      out.push_back(std::move(it->second));
    } else {
      out.push_back({.query = id});
    }
  }
  return out;
}

// One number of a CSV line, with the file, line and column in the error.
Result<double> CsvNumber(std::string_view cell,
                         const std::string& where,
                         const char* column) {
  const std::string t(Trim(cell));
  char* end = nullptr;
  const double v = std::strtod(t.c_str(), &end);
  if (t.empty() || end != t.c_str() + t.size()) {
    return ParseError(where + ": " + column + " = \"" + t + "\": not a number");
  }
  if (!std::isfinite(v))
    return ParseError(where + ": " + column + " = " + t + ": not finite");
  return v;
}

Result<std::map<int, std::vector<SubmittedPose>>> ReadLocalization(
    const fs::path& path, const TaskIds& ids) {
  const std::string file = path.string();
  GIST_ASSIGN_OR_RETURN(
      const std::string text,
      io::ReadFileBounded(path, kMaxCsvBytes, "localization CSV"));
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  bool header = false;
  std::map<int, std::map<int, SubmittedPose>> ranked;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (Trim(line).empty() || line[0] == '#') continue;
    const std::string where = StrFormat("%s:%d", file.c_str(), line_no);
    const std::vector<std::string_view> cells = SplitFields(line);
    if (!header) {
      if (Trim(line) != "frame,rank,x_m,y_m,yaw_deg") {
        return ParseError(where +
                          ": expected the header frame,rank,x_m,y_m,yaw_deg");
      }
      header = true;
      continue;
    }
    if (cells.size() != 5) {
      return ParseError(
          StrFormat("%s: %zu fields: expected 5 (frame,rank,x_m,y_m,yaw_deg)",
                    where.c_str(),
                    cells.size()));
    }
    GIST_ASSIGN_OR_RETURN(const double frame,
                          CsvNumber(cells[0], where, "frame"));
    GIST_ASSIGN_OR_RETURN(const double rank,
                          CsvNumber(cells[1], where, "rank"));
    GIST_ASSIGN_OR_RETURN(const double x, CsvNumber(cells[2], where, "x_m"));
    GIST_ASSIGN_OR_RETURN(const double y, CsvNumber(cells[3], where, "y_m"));
    GIST_ASSIGN_OR_RETURN(const double yaw,
                          CsvNumber(cells[4], where, "yaw_deg"));
    if (frame != std::floor(frame) || frame < 0 || frame >= ids.walk_frames) {
      return ParseError(
          StrFormat("%s: frame = %s: the pack's walk has frames 0..%d",
                    where.c_str(),
                    std::string(cells[0]).c_str(),
                    ids.walk_frames - 1));
    }
    if (rank != std::floor(rank) || rank < 1 || rank > kMaxRanks) {
      return ParseError(
          StrFormat("%s: rank = %s: must be an integer in [1, %d]",
                    where.c_str(),
                    std::string(cells[1]).c_str(),
                    kMaxRanks));
    }
    auto& of_frame = ranked[static_cast<int>(frame)];
    const int r = static_cast<int>(rank);
    if (of_frame.count(r)) {
      return ParseError(StrFormat("%s: frame %d rank %d: given twice",
                                  where.c_str(),
                                  static_cast<int>(frame),
                                  r));
    }
    of_frame[r] = {{x, y}, yaw * std::numbers::pi / 180.0};
  }
  if (!header) return ParseError(file + ": empty (no header line)");
  std::map<int, std::vector<SubmittedPose>> out;
  for (auto& [frame, poses] : ranked) {
    int expected = 1;
    for (auto& [r, pose] : poses) {
      if (r != expected) {
        return ParseError(
            StrFormat("%s: frame %d: rank %d is missing (ranks "
                      "run 1, 2, ... without gaps)",
                      file.c_str(),
                      frame,
                      expected));
      }
      ++expected;
      out[frame].push_back(pose);
    }
  }
  return out;
}

Result<std::map<std::string, std::string>> ReadInstructions(
    const fs::path& path, const TaskIds& ids) {
  const std::string file = path.string();
  GIST_ASSIGN_OR_RETURN(const json doc, ReadJsonFile(file));
  GIST_ASSIGN_OR_RETURN(const json* list,
                        ReadArrayDoc(doc, file, "instructions"));
  const std::set<std::string> known(ids.scenarios.begin(), ids.scenarios.end());
  std::map<std::string, std::string> out;
  for (size_t i = 0; i < list->size(); ++i) {
    const std::string where =
        StrFormat("%s: instructions[%zu]", file.c_str(), i);
    std::string scenario, text;
    JsonReader r((*list)[i], where);
    r.Required("scenario", scenario);
    r.Required("text", text);
    GIST_RETURN_IF_ERROR(r.Finish());
    if (!known.count(scenario)) {
      return ParseError(where + ".scenario = \"" + scenario +
                        "\": the pack has no such scenario");
    }
    if (out.count(scenario)) {
      return ParseError(where + ".scenario = \"" + scenario +
                        "\": given twice");
    }
    out[scenario] = std::move(text);
  }
  return out;
}

json Point(const Eigen::Vector2d& p) { return json::array({p.x(), p.y()}); }

// DIR/file as {"format_version", key: list}, the shape ReadArrayDoc reads.
Status WriteArrayDoc(const fs::path& path, const char* key, json list) {
  return io::WriteFileAtomic(
      path,
      json{{"format_version", kSubmissionFormatVersion}, {key, std::move(list)}}
              .dump(1) +
          "\n");
}

}  // namespace

Result<Submission> ReadSubmission(const fs::path& dir, const TaskIds& ids) {
  GIST_RETURN_IF_ERROR(io::CheckFolder(dir, "submission folder"));
  Submission s;
  {
    const std::string file = (dir / "submission.json").string();
    GIST_ASSIGN_OR_RETURN(const json doc, ReadJsonFile(file));
    JsonReader r(doc, file);
    int version = 0;
    r.Required("format_version", version);
    r.Required("name", s.name);
    r.Optional("description", s.description);
    GIST_RETURN_IF_ERROR(r.Finish());
    if (version != kSubmissionFormatVersion) {
      return ParseError(StrFormat("%s: format_version = %d: this gist reads %d",
                                  file.c_str(),
                                  version,
                                  kSubmissionFormatVersion));
    }
    if (Trim(s.name).empty()) return ParseError(file + ".name: empty");
  }
  if (Exists(dir / "occupancy.yaml")) {
    GIST_ASSIGN_OR_RETURN(s.occupancy, map::ReadRosMap(dir / "occupancy.yaml"));
  }
  if (Exists(dir / "graph.geojson")) {
    const std::string file = (dir / "graph.geojson").string();
    GIST_ASSIGN_OR_RETURN(const json doc, ReadJsonFile(file));
    GIST_ASSIGN_OR_RETURN(s.graph, topology::GraphFromGeoJson(doc, file));
  }
  if (Exists(dir / "products.json")) {
    GIST_ASSIGN_OR_RETURN(s.products, ReadProducts(dir / "products.json"));
  }
  if (Exists(dir / "search.json")) {
    GIST_ASSIGN_OR_RETURN(s.search, ReadSearch(dir / "search.json", ids));
  }
  if (Exists(dir / "localization.csv")) {
    GIST_ASSIGN_OR_RETURN(s.localization,
                          ReadLocalization(dir / "localization.csv", ids));
  }
  if (Exists(dir / "instructions.json")) {
    GIST_ASSIGN_OR_RETURN(s.instructions,
                          ReadInstructions(dir / "instructions.json", ids));
  }
  return s;
}

Status WriteSubmission(const Submission& s, const fs::path& dir) {
  json meta = {{"format_version", kSubmissionFormatVersion}, {"name", s.name}};
  if (!s.description.empty()) meta["description"] = s.description;
  GIST_RETURN_IF_ERROR(
      io::WriteFileAtomic(dir / "submission.json", meta.dump(1) + "\n"));
  if (s.occupancy)
    GIST_RETURN_IF_ERROR(map::WriteRosMap(*s.occupancy, dir, "occupancy"));
  if (s.graph) {
    GIST_RETURN_IF_ERROR(io::WriteFileAtomic(
        dir / "graph.geojson",
        topology::GraphToGeoJson(*s.graph, "map").dump(1) + "\n"));
  }
  if (s.products) {
    json list = json::array();
    for (const SubmittedProduct& p : *s.products) {
      json e = {{"label", p.label}, {"position_m", Point(p.position_m)}};
      if (!p.brand.empty()) e["brand"] = p.brand;
      if (!p.category.empty()) e["category"] = p.category;
      if (!p.sharp) e["sharp"] = false;
      list.push_back(std::move(e));
    }
    GIST_RETURN_IF_ERROR(
        WriteArrayDoc(dir / "products.json", "products", std::move(list)));
  }
  if (s.search) {
    json list = json::array();
    for (const SubmittedAnswer& a : *s.search) {
      json targets = json::array();
      for (const SubmittedTarget& t : a.targets) {
        json e = {{"kind", t.kind == TargetKind::kProduct ? "product" : "zone"},
                  {"label", t.label},
                  {"position_m", Point(t.position_m)}};
        if (!t.brand.empty()) e["brand"] = t.brand;
        if (!t.category.empty()) e["category"] = t.category;
        targets.push_back(std::move(e));
      }
      json e = {{"query", a.query}, {"targets", std::move(targets)}};
      if (a.route_m) e["route_m"] = *a.route_m;
      list.push_back(std::move(e));
    }
    GIST_RETURN_IF_ERROR(
        WriteArrayDoc(dir / "search.json", "answers", std::move(list)));
  }
  if (s.localization) {
    std::string csv = "frame,rank,x_m,y_m,yaw_deg\n";
    for (const auto& [frame, poses] : *s.localization) {
      for (size_t r = 0; r < poses.size(); ++r) {
        // %.17g: the numbers read back bit for bit.
        csv += StrFormat("%d,%zu,%.17g,%.17g,%.17g\n",
                         frame,
                         r + 1,
                         poses[r].p_m.x(),
                         poses[r].p_m.y(),
                         poses[r].yaw_rad * 180.0 / std::numbers::pi);
      }
    }
    GIST_RETURN_IF_ERROR(io::WriteFileAtomic(dir / "localization.csv", csv));
  }
  if (s.instructions) {
    json list = json::array();
    for (const auto& [id, text] : *s.instructions)
      list.push_back({{"scenario", id}, {"text", text}});
    GIST_RETURN_IF_ERROR(WriteArrayDoc(
        dir / "instructions.json", "instructions", std::move(list)));
  }
  return Ok();
}

}  // namespace gist::harness::tasks
