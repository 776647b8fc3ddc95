#include "tasks/task_pack.h"

#include <numbers>
#include <set>
#include <sstream>
#include <system_error>

#include "bench/stage_cache.h"
#include "gist/bundle/map_bundle.h"
#include "gist/common/json_reader.h"
#include "gist/common/strings.h"
#include "gist/io/atomic_file.h"
#include "gist/io/bounded_read.h"
#include "gist/scenes/queries.h"

namespace gist::harness::tasks {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr int kStagesFormatVersion = 1;

// Mirrors `from` into `to` (files as hard links, copies across file
// systems), leaving out the top-level entries `skip` and gist's output
// markers.
Status LinkTree(const fs::path& from,
                const fs::path& to,
                const std::set<std::string>& skip) {
  std::error_code ec;
  fs::create_directories(to, ec);
  if (ec)
    return IoError(to.string() + ": cannot create folder: " + ec.message());
  for (auto it = fs::recursive_directory_iterator(from, ec);
       !ec && it != fs::recursive_directory_iterator();
       it.increment(ec)) {
    const fs::path rel = fs::relative(it->path(), from, ec);
    if (ec) break;
    if (it.depth() == 0 && skip.count(rel.string())) {
      it.disable_recursion_pending();
      continue;
    }
    if (rel.filename() == std::string(io::kOutputMarker)) continue;
    const fs::path dst = to / rel;
    if (it->is_directory(ec)) {
      fs::create_directories(dst, ec);
    } else if (it->is_regular_file(ec)) {
      fs::create_hard_link(it->path(), dst, ec);
      if (ec) {
        ec.clear();
        fs::copy_file(it->path(), dst, ec);
      }
    }
    if (ec) {
      return IoError(dst.string() + ": cannot link or copy " +
                     it->path().string() + ": " + ec.message());
    }
  }
  if (ec) return IoError(from.string() + ": cannot read: " + ec.message());
  return Ok();
}

json PointJson(const Eigen::Vector2d& p) { return json::array({p.x(), p.y()}); }

// WriteFileAtomic into a sub-folder it creates.
Status WriteInto(const fs::path& path, const std::string& text) {
  std::error_code ec;
  fs::create_directories(path.parent_path(), ec);
  if (ec) {
    return IoError(path.parent_path().string() +
                   ": cannot create folder: " + ec.message());
  }
  return io::WriteFileAtomic(path, text);
}

// The second walk's frames without their poses: frames.csv keeps the
// timestamp and the intrinsics of odometry.csv ("timestamp, frame, x, y, z,
// qx, qy, qz, qw[, fx, fy, cx, cy, ...]") and drops the pose.
Status WriteWalkFrames(const fs::path& capture, const fs::path& dir) {
  GIST_ASSIGN_OR_RETURN(
      const std::string text,
      io::ReadFileBounded(
          capture / "odometry.csv", uint64_t{256} << 20, "odometry CSV"));
  std::istringstream in(text);
  std::string line, out;
  bool header = true;
  while (std::getline(in, line)) {
    if (Trim(line).empty()) continue;
    const std::vector<std::string_view> f = SplitFields(line);
    if (f.size() < 9) {
      return ParseError((capture / "odometry.csv").string() +
                        ": a line of fewer than 9 fields");
    }
    if (header) {
      out += f.size() >= 13 ? "timestamp,frame,fx,fy,cx,cy\n"
                            : "timestamp,frame\n";
      header = false;
      continue;
    }
    for (size_t k : {0, 1, 9, 10, 11, 12}) {
      if (k >= 9 && f.size() < 13) break;
      if (k > 0) out.push_back(',');
      out.append(f[k].begin(), f[k].end());
    }
    out.push_back('\n');
  }
  return io::WriteFileAtomic(dir / "frames.csv", out);
}

}  // namespace

std::string StoreId(const TaskTruth& truth) {
  return bench::StageHash({{"scene", scenes::SceneToText(truth.store.scene)},
                           {"purpose", "task pack"}});
}

Status WriteBenchStages(const fs::path& out,
                        const fs::path& store_dir,
                        const fs::path& capture_dir,
                        const fs::path& map_dir) {
  std::error_code ec;
  const json doc = {{"format_version", kStagesFormatVersion},
                    {"store", fs::absolute(store_dir, ec).string()},
                    {"capture", fs::absolute(capture_dir, ec).string()},
                    {"map", fs::absolute(map_dir, ec).string()}};
  return io::WriteFileAtomic(out / "stages.json", doc.dump(1) + "\n");
}

Result<BenchRun> OpenBenchRun(const fs::path& bench_out) {
  GIST_RETURN_IF_ERROR(io::CheckFolder(bench_out, "gist bench folder"));
  const fs::path file = bench_out / "stages.json";
  std::error_code ec;
  if (!fs::exists(file, ec)) {
    return FailedPrecondition(
        bench_out.string() +
        ": no stages.json (not the --out folder of a gist bench run that got "
        "past its map stage)");
  }
  GIST_ASSIGN_OR_RETURN(const json doc, ReadJsonFile(file.string()));
  BenchRun run;
  run.out = bench_out;
  int version = 0;
  std::string store, capture, map;
  JsonReader r(doc, file.string());
  r.Required("format_version", version);
  r.Required("store", store);
  r.Required("capture", capture);
  r.Required("map", map);
  GIST_RETURN_IF_ERROR(r.Finish());
  if (version != kStagesFormatVersion) {
    return ParseError(StrFormat("%s: format_version = %d: this gist reads %d",
                                file.string().c_str(),
                                version,
                                kStagesFormatVersion));
  }
  run.store_dir = store;
  run.capture_dir = capture;
  run.map_dir = map;
  for (const auto& [dir, what] :
       {std::pair{run.capture_dir, "the bench's capture"},
        std::pair{run.map_dir, "the bench's map"}}) {
    if (!fs::is_directory(dir, ec)) {
      return FailedPrecondition(file.string() + ": " + what + " " +
                                dir.string() +
                                " is gone (stage cache removed?); run gist "
                                "bench again");
    }
  }
  if (!fs::exists(run.capture_dir / "ground_truth" / "scene.json", ec)) {
    return FailedPrecondition(run.capture_dir.string() +
                              ": no ground_truth/scene.json: not a simulated "
                              "capture, nothing to score against");
  }
  const fs::path map_json = run.map_dir / "map.json";
  GIST_ASSIGN_OR_RETURN(const json m, ReadJsonFile(map_json.string()));
  if (!m.contains("parameters")) {
    return ParseError(map_json.string() + ": no \"parameters\"");
  }
  GIST_ASSIGN_OR_RETURN(
      const bundle::MapParameters params,
      bundle::MapParametersFromJson(m["parameters"],
                                    map_json.string() + ": parameters"));
  run.route = params.route;
  return run;
}

Status ExportTaskPack(const BenchRun& run,
                      const TaskTruth& truth,
                      const fs::path& dir) {
  const scenes::Scene& scene = truth.store.scene;
  GIST_RETURN_IF_ERROR(
      LinkTree(run.capture_dir, dir / "capture", {"ground_truth"}));
  GIST_ASSIGN_OR_RETURN(const TaskIds ids, IdsOf(truth));
  json tasks = json::object();
  tasks["mapping"] = {
      {"description",
       "Build the store's occupancy grid and navigation graph from the "
       "capture"},
      {"inputs", {"capture/"}},
      {"submit", {"occupancy.yaml", "graph.geojson"}}};
  tasks["products"] = {
      {"description",
       "Map the products on the shelves: each entry a label and a floor "
       "position"},
      {"inputs", {"capture/"}},
      {"submit", {"products.json"}}};
  if (!ids.queries.empty()) {
    const std::string kind = scene.spec.value("kind", std::string("grocery"));
    GIST_ASSIGN_OR_RETURN(const scenes::QuerySet set,
                          scenes::EmbeddedQuerySet(kind));
    json queries = json::array();
    for (const auto& q : set.queries)
      queries.push_back({{"id", q.id}, {"text", q.text}});
    GIST_RETURN_IF_ERROR(
        WriteInto(dir / "search" / "queries.json", queries.dump(1) + "\n"));
    tasks["search"] = {
        {"description",
         "Answer each query with ranked targets (a product or a zone) and "
         "their positions"},
        {"inputs", {"capture/", "search/queries.json"}},
        {"queries", static_cast<int>(ids.queries.size())},
        {"submit", {"search.json", "products.json (for 'mapped')"}}};
  }
  if (truth.walk_frames > 0) {
    // No poses: not the odometry (which starts at the walk's true pose in
    // a simulated capture), not the IMU.
    const fs::path walk = run.map_dir / "drift_walk" / "capture";
    GIST_RETURN_IF_ERROR(LinkTree(walk,
                                  dir / "localization" / "walk",
                                  {"ground_truth", "odometry.csv", "imu.csv"}));
    GIST_RETURN_IF_ERROR(WriteWalkFrames(walk, dir / "localization" / "walk"));
    tasks["localization"] = {
        {"description",
         "Localize each frame of the second walk (taken after the store's "
         "inventory drifted) against your map of the first, one frame at a "
         "time (the frames carry no pose): up to k ranked poses per frame"},
        {"inputs", {"capture/", "localization/walk/"}},
        {"frames", truth.walk_frames},
        {"submit", {"localization.csv"}}};
  }
  if (!scene.scenarios.empty()) {
    const FloorTransform map_from_world = truth.world_from_map.Inverse();
    json scenarios = json::array();
    for (const auto& sc : scene.scenarios) {
      const double yaw_deg = (scene.entrance.yaw_rad + map_from_world.yaw_rad) *
                             180.0 / std::numbers::pi;
      scenarios.push_back(
          {{"id", sc.id},
           {"target", sc.target},
           {"start",
            {{"position_m",
              PointJson(map_from_world.Apply(scene.entrance.p_m))},
             {"yaw_deg", yaw_deg}}}});
    }
    GIST_RETURN_IF_ERROR(WriteInto(dir / "instructions" / "scenarios.json",
                                   scenarios.dump(1) + "\n"));
    tasks["instructions"] = {
        {"description",
         "Write route instructions a shopper can follow from the start to the "
         "target product"},
        {"inputs", {"capture/", "instructions/scenarios.json"}},
        {"scenarios", static_cast<int>(scene.scenarios.size())},
        {"submit", {"instructions.json"}}};
  }
  const json doc = {
      {"format_version", kTaskPackFormatVersion},
      {"store",
       {{"preset", scene.preset},
        {"id", StoreId(truth)},
        {"kind", scene.spec.value("kind", std::string("grocery"))}}},
      {"frame",
       "map frame: metres on the floor, x = capture world x, y = -(capture "
       "world z), the frame of capture/odometry.csv"},
      {"submission_format_version", kSubmissionFormatVersion},
      {"tasks", std::move(tasks)},
      {"score",
       "gist score PACK --truth BENCH_OUT --submission DIR (README: "
       "Benchmarking another system)"}};
  return io::WriteFileAtomic(dir / "tasks.json", doc.dump(1) + "\n");
}

Result<TaskPack> ReadTaskPack(const fs::path& dir) {
  GIST_RETURN_IF_ERROR(io::CheckFolder(dir, "task pack"));
  TaskPack pack;
  pack.dir = dir;
  const std::string file = (dir / "tasks.json").string();
  GIST_ASSIGN_OR_RETURN(pack.doc, ReadJsonFile(file));
  const json& d = pack.doc;
  if (!d.is_object() ||
      d.value("format_version", 0) != kTaskPackFormatVersion ||
      !d.contains("store") || !d["store"].is_object() || !d.contains("tasks") ||
      !d["tasks"].is_object()) {
    return ParseError(StrFormat(
        "%s: not a task pack of format %d (expected format_version, store, "
        "tasks)",
        file.c_str(),
        kTaskPackFormatVersion));
  }
  pack.preset = d["store"].value("preset", std::string());
  pack.store_id = d["store"].value("id", std::string());
  const json& tasks = d["tasks"];
  if (tasks.contains("search")) {
    const std::string qfile = (dir / "search" / "queries.json").string();
    GIST_ASSIGN_OR_RETURN(const json queries, ReadJsonFile(qfile));
    if (!queries.is_array()) return ParseError(qfile + ": must be an array");
    for (const auto& q : queries) {
      if (!q.is_object() || !q.contains("id") || !q["id"].is_string())
        return ParseError(qfile + ": an entry without a string \"id\"");
      pack.ids.queries.push_back(q["id"].get<std::string>());
    }
  }
  if (tasks.contains("localization"))
    pack.ids.walk_frames = tasks["localization"].value("frames", 0);
  if (tasks.contains("instructions")) {
    const std::string sfile =
        (dir / "instructions" / "scenarios.json").string();
    GIST_ASSIGN_OR_RETURN(const json scenarios, ReadJsonFile(sfile));
    if (!scenarios.is_array()) return ParseError(sfile + ": must be an array");
    for (const auto& s : scenarios) {
      if (!s.is_object() || !s.contains("id") || !s["id"].is_string() ||
          !s.contains("target") || !s["target"].is_string()) {
        return ParseError(sfile +
                          ": an entry without a string \"id\" and \"target\"");
      }
      pack.ids.scenarios.push_back(s["id"].get<std::string>());
      pack.scenario_targets.push_back(s["target"].get<std::string>());
    }
  }
  return pack;
}

Status CheckPackMatches(const TaskPack& pack, const TaskTruth& truth) {
  const scenes::Scene& scene = truth.store.scene;
  GIST_ASSIGN_OR_RETURN(const TaskIds ids, IdsOf(truth));
  if (pack.preset != scene.preset || pack.store_id != StoreId(truth) ||
      pack.ids.queries != ids.queries || pack.ids.scenarios != ids.scenarios ||
      pack.ids.walk_frames != ids.walk_frames) {
    return FailedPrecondition(StrFormat(
        "%s: the pack was exported from another store (%s, id %s) than the "
        "truth's (%s seed %llu, id %s), or its tasks differ: export the pack "
        "from this bench folder",
        (pack.dir / "tasks.json").string().c_str(),
        pack.preset.c_str(),
        pack.store_id.c_str(),
        scene.preset.c_str(),
        static_cast<unsigned long long>(scene.seed),
        StoreId(truth).c_str()));
  }
  return Ok();
}

}  // namespace gist::harness::tasks
