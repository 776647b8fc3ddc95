#include "gist/generators/capture_renderer.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <fstream>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <sstream>
#include <thread>

#include "gist/common/json_reader.h"
#include "gist/io/atomic_file.h"
#include "gist/io/bounded_read.h"
#include "gist/scenes/scene.h"

namespace gist::generators {
namespace {
namespace fs = std::filesystem;

// Ground-truth instance images are uint16: every possible instance id of the
// scene gets a compact index, in a fixed order (placements, fixtures, clutter,
// floor, wall, ceiling), written to instances.json.
class InstanceIndex {
 public:
  explicit InstanceIndex(const scenes::Scene& scene)
      : placements_(static_cast<uint32_t>(scene.placements.size())),
        fixtures_(static_cast<uint32_t>(scene.fixtures.size())),
        clutter_(static_cast<uint32_t>(scene.clutter.size())) {}

  uint32_t size() const { return 1 + placements_ + fixtures_ + clutter_ + 3; }

  uint16_t Compact(uint32_t id) const {
    uint32_t i = 0;
    if (id == 0) {
      i = 0;
    } else if (id <= placements_) {
      i = id;
    } else if (id >= kFixtureIdBase && id < kFixtureIdBase + fixtures_) {
      i = 1 + placements_ + (id - kFixtureIdBase);
    } else if (id >= kClutterIdBase && id < kClutterIdBase + clutter_) {
      i = 1 + placements_ + fixtures_ + (id - kClutterIdBase);
    } else if (id >= kFloorId && id <= kCeilingId) {
      i = 1 + placements_ + fixtures_ + clutter_ + (id - kFloorId);
    }
    return static_cast<uint16_t>(i);
  }

  nlohmann::json ToJson(const scenes::Scene& scene) const {
    nlohmann::json table = nlohmann::json::array();
    table.push_back({{"index", 0}, {"instance_id", 0}, {"kind", "none"}});
    for (uint32_t p = 0; p < placements_; ++p) {
      table.push_back({{"index", 1 + p},
                       {"instance_id", 1 + p},
                       {"kind", "product"},
                       {"placement", p},
                       {"sku_id", scene.placements[p].sku_id}});
    }
    for (uint32_t f = 0; f < fixtures_; ++f) {
      table.push_back({{"index", 1 + placements_ + f},
                       {"instance_id", kFixtureIdBase + f},
                       {"kind", "fixture"},
                       {"fixture_id", scene.fixtures[f].id}});
    }
    for (uint32_t c = 0; c < clutter_; ++c) {
      table.push_back({{"index", 1 + placements_ + fixtures_ + c},
                       {"instance_id", kClutterIdBase + c},
                       {"kind", "clutter"},
                       {"clutter_id", scene.clutter[c].id},
                       {"transient", scene.clutter[c].transient}});
    }
    const char* structure[] = {"floor", "wall", "ceiling"};
    for (uint32_t s = 0; s < 3; ++s) {
      table.push_back({{"index", 1 + placements_ + fixtures_ + clutter_ + s},
                       {"instance_id", kFloorId + s},
                       {"kind", structure[s]}});
    }
    return {{"format_version", 1},
            {"image_folder", "instances"},
            {"instances", table}};
  }

 private:
  uint32_t placements_, fixtures_, clutter_;
};

std::string PosesCsv(const std::vector<capture::Frame>& frames) {
  std::ostringstream os;
  os << "timestamp, frame, x, y, z, qx, qy, qz, qw\n";
  char line[256];
  for (const auto& f : frames) {
    const Eigen::Quaterniond q(f.world_T_camera.rotation());
    const Eigen::Vector3d t = f.world_T_camera.translation();
    std::snprintf(line,
                  sizeof line,
                  "%.6f, %s, %.9f, %.9f, %.9f, %.9f, %.9f, %.9f, %.9f\n",
                  f.timestamp_s,
                  f.id.c_str(),
                  t.x(),
                  t.y(),
                  t.z(),
                  q.x(),
                  q.y(),
                  q.z(),
                  q.w());
    os << line;
  }
  return os.str();
}

Result<std::string> ReadBytes(const fs::path& path) {
  return io::ReadFileBounded(path, uint64_t{1} << 30, "a store file");
}

cv::Scalar InstanceColor(uint32_t i) {
  if (i == 0) return {0, 0, 0};
  uint32_t h = i * 2654435761u;
  return {static_cast<double>(64 + (h & 0xBF)),
          static_cast<double>(64 + ((h >> 8) & 0xBF)),
          static_cast<double>(64 + ((h >> 16) & 0xBF))};
}

struct Sample {
  int frame = 0;
  cv::Mat rgb, depth_mm, instances;
};

cv::Mat ContactSheet(const std::vector<Sample>& samples) {
  const int cw = 320, ch = 240, label = 22;
  cv::Mat sheet(static_cast<int>(samples.size()) * (ch + label) + label,
                3 * cw + 20,
                CV_8UC3,
                cv::Scalar(255, 255, 255));
  const char* headers[] = {
      "RGB (960x720)", "depth 0-5 m (256x192)", "instance ids (ground truth)"};
  for (int c = 0; c < 3; ++c) {
    cv::putText(sheet,
                headers[c],
                {5 + c * (cw + 5), 16},
                cv::FONT_HERSHEY_SIMPLEX,
                0.5,
                cv::Scalar(0, 0, 0),
                1,
                cv::LINE_AA);
  }
  for (size_t r = 0; r < samples.size(); ++r) {
    const Sample& s = samples[r];
    const int y = label + static_cast<int>(r) * (ch + label);
    cv::Mat rgb, depth8, depth_color, inst(s.instances.size(), CV_8UC3);
    cv::resize(s.rgb, rgb, {cw, ch}, 0, 0, cv::INTER_AREA);
    s.depth_mm.convertTo(depth8, CV_8U, 255.0 / 5000.0);
    cv::applyColorMap(depth8, depth_color, cv::COLORMAP_TURBO);
    depth_color.setTo(cv::Scalar(0, 0, 0), s.depth_mm == 0);
    cv::resize(depth_color, depth_color, {cw, ch}, 0, 0, cv::INTER_NEAREST);
    for (int v = 0; v < s.instances.rows; ++v) {
      for (int u = 0; u < s.instances.cols; ++u) {
        const cv::Scalar c = InstanceColor(s.instances.at<uint16_t>(v, u));
        inst.at<cv::Vec3b>(v, u) = cv::Vec3b(static_cast<uchar>(c[0]),
                                             static_cast<uchar>(c[1]),
                                             static_cast<uchar>(c[2]));
      }
    }
    cv::resize(inst, inst, {cw, ch}, 0, 0, cv::INTER_NEAREST);
    rgb.copyTo(sheet(cv::Rect(5, y, cw, ch)));
    depth_color.copyTo(sheet(cv::Rect(10 + cw, y, cw, ch)));
    inst.copyTo(sheet(cv::Rect(15 + 2 * cw, y, cw, ch)));
    cv::putText(sheet,
                "frame " + capture::FrameId(s.frame),
                {5, y + ch + 16},
                cv::FONT_HERSHEY_SIMPLEX,
                0.45,
                cv::Scalar(0, 0, 0),
                1,
                cv::LINE_AA);
  }
  return sheet;
}

}  // namespace

Status RenderOptions::Validate() const {
  GIST_RETURN_IF_ERROR(trajectory.Validate());
  GIST_RETURN_IF_ERROR(lidar.Validate());
  GIST_RETURN_IF_ERROR(color.Validate());
  auto bad = [](const std::string& field, double v, const std::string& what) {
    std::ostringstream os;
    os << "render." << field << " = " << v << ": " << what;
    return InvalidArgument(os.str());
  };
  if (max_frames < 0) return bad("max_frames", max_frames, "must be >= 0");
  if (rgb_width < 16 || rgb_width > 8192)
    return bad("rgb_width", rgb_width, "must be in [16, 8192]");
  if (rgb_height < 12 || rgb_height > 8192) {
    return bad("rgb_height", rgb_height, "must be in [12, 8192]");
  }
  if (!(horizontal_fov_deg > 20 && horizontal_fov_deg < 120)) {
    return bad(
        "horizontal_fov_deg", horizontal_fov_deg, "must be in (20, 120)");
  }
  if (threads < 0 || threads > 256)
    return bad("threads", threads, "must be in [0, 256]");
  return Ok();
}

nlohmann::json ToJson(const RenderOptions& o) {
  return {{"trajectory", ToJson(o.trajectory)},
          {"lidar", ToJson(o.lidar)},
          {"color", ToJson(o.color)},
          {"max_frames", o.max_frames},
          {"rgb_width", o.rgb_width},
          {"rgb_height", o.rgb_height},
          {"horizontal_fov_deg", o.horizontal_fov_deg},
          {"threads", o.threads}};
}

Result<RenderOptions> RenderOptionsFromJson(const nlohmann::json& j,
                                            const std::string& path) {
  RenderOptions o;
  JsonReader r(j, path);
  r.Optional("max_frames", o.max_frames);
  r.Optional("rgb_width", o.rgb_width);
  r.Optional("rgb_height", o.rgb_height);
  r.Optional("horizontal_fov_deg", o.horizontal_fov_deg);
  r.Optional("threads", o.threads);
  const nlohmann::json& traj = r.Object("trajectory");
  const nlohmann::json& lidar = r.Object("lidar");
  const nlohmann::json& color = r.Object("color");
  GIST_RETURN_IF_ERROR(r.Finish());
  GIST_ASSIGN_OR_RETURN(
      o.trajectory, TrajectoryOptionsFromJson(traj, r.FieldPath("trajectory")));
  GIST_ASSIGN_OR_RETURN(o.lidar,
                        LidarOptionsFromJson(lidar, r.FieldPath("lidar")));
  GIST_ASSIGN_OR_RETURN(o.color,
                        ColorOptionsFromJson(color, r.FieldPath("color")));
  GIST_RETURN_IF_ERROR(o.Validate());
  return o;
}

capture::Intrinsics RgbIntrinsics(const RenderOptions& o) {
  capture::Intrinsics k;
  k.width = o.rgb_width;
  k.height = o.rgb_height;
  k.fx = k.fy =
      0.5 * o.rgb_width / std::tan(0.5 * o.horizontal_fov_deg * M_PI / 180.0);
  k.cx = 0.5 * o.rgb_width;
  k.cy = 0.5 * o.rgb_height;
  return k;
}

Result<RenderSummary> RenderCapture(const fs::path& scene_dir,
                                    const fs::path& out_dir,
                                    const RenderOptions& options,
                                    uint64_t seed,
                                    Progress& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  GIST_RETURN_IF_ERROR(options.Validate());
  const fs::path scene_path = scene_dir / "scene.json";
  const fs::path catalogue_path = scene_dir / "catalogue.json";
  GIST_ASSIGN_OR_RETURN(const scenes::Scene scene,
                        scenes::ReadScene(scene_path));
  GIST_ASSIGN_OR_RETURN(const scenes::Catalogue catalogue,
                        scenes::ReadCatalogue(catalogue_path));
  for (const auto& p : scene.placements) {
    if (catalogue.Find(p.sku_id) == nullptr) {
      return InvalidArgument(scene_path.string() + ": placement of '" +
                             p.sku_id + "' is not in " +
                             catalogue_path.string());
    }
  }
  GIST_ASSIGN_OR_RETURN(const AssetLibrary assets,
                        AssetLibrary::LoadEmbedded());
  GIST_ASSIGN_OR_RETURN(const SceneMesh mesh,
                        BuildSceneMesh(scene, catalogue, assets));
  GIST_ASSIGN_OR_RETURN(const Trajectory walk,
                        PlanScanWalk(scene, options.trajectory, seed));

  const InstanceIndex index(scene);
  if (index.size() > 65536) {
    return InvalidArgument(scene_path.string() + ": " +
                           std::to_string(index.size()) +
                           " instances do not fit the uint16 instance images");
  }
  const int every = options.trajectory.frame_every;
  int frames = static_cast<int>((walk.truth.size() + every - 1) / every);
  if (options.max_frames > 0) frames = std::min(frames, options.max_frames);
  if (frames == 0) return FailedPrecondition("the walk has no poses");

  const capture::Intrinsics rgb_k = RgbIntrinsics(options);
  const capture::Intrinsics depth_k =
      rgb_k.Scaled(capture::kDepthWidth, capture::kDepthHeight);
  GIST_ASSIGN_OR_RETURN(auto depth, DepthRenderer::Create(mesh, options.lidar));
  GIST_ASSIGN_OR_RETURN(auto writer,
                        capture::CaptureWriter::Create(out_dir, rgb_k, {}));
  const fs::path gt = writer.staging_dir() / "ground_truth";
  std::error_code ec;
  fs::create_directories(gt / "instances", ec);
  if (ec)
    return IoError((gt / "instances").string() +
                   ": cannot create folder: " + ec.message());

  // Contact sheet: six frames spread over the walk.
  std::vector<int> sample_frames;
  for (int s = 0; s < 6; ++s)
    sample_frames.push_back(std::min(frames - 1, s * frames / 6 + frames / 12));
  std::vector<Sample> samples(sample_frames.size());

  const int threads =
      options.threads > 0
          ? options.threads
          : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  std::atomic<int> next{0};
  std::atomic<bool> failed{false};
  std::mutex error_mu;
  std::optional<Error> first_error;
  auto fail = [&](const Error& e) {
    std::lock_guard lock(error_mu);
    if (!first_error) first_error = e;
    failed = true;
  };
  // One colour renderer (OSMesa context) per worker, all made before the
  // workers start and destroyed after every worker has joined: a context
  // torn down while another thread still renders with its own (a worker
  // that finished first) crashed Debian 12's Mesa now and then under load.
  std::vector<std::unique_ptr<ColorRenderer>> colors;
  for (int t = 0; t < threads; ++t) {
    auto color = ColorRenderer::Create(mesh, rgb_k, options.color);
    if (!color) return std::unexpected(color.error());
    colors.push_back(*std::move(color));
  }
  progress.Begin("render", frames);
  const auto render_start = std::chrono::steady_clock::now();
  auto worker = [&](ColorRenderer* color) {
    cv::Mat rgb, ids, depth_mm, confidence,
        instances(rgb_k.height, rgb_k.width, CV_16UC1);
    for (int k = next++; k < frames && !failed; k = next++) {
      const size_t pose = static_cast<size_t>(k) * every;
      const Eigen::Isometry3d& world_T_camera = walk.truth[pose].world_T_camera;
      const Eigen::Isometry3d& previous =
          walk.truth[pose > 0 ? pose - 1 : 0].world_T_camera;
      depth->RenderRows(world_T_camera,
                        depth_k,
                        seed * 0x9E3779B97F4A7C15ull + static_cast<uint64_t>(k),
                        0,
                        depth_k.height,
                        &depth_mm,
                        &confidence);
      if (auto s = color->Render(previous, world_T_camera, &rgb, &ids); !s)
        return fail(s.error());
      for (int v = 0; v < ids.rows; ++v) {
        const int32_t* in = ids.ptr<int32_t>(v);
        uint16_t* out = instances.ptr<uint16_t>(v);
        for (int u = 0; u < ids.cols; ++u)
          out[u] = index.Compact(static_cast<uint32_t>(in[u]));
      }
      if (auto s = writer.WriteFrame(k, rgb, depth_mm, confidence); !s)
        return fail(s.error());
      if (auto s = io::WriteImageAtomic(
              gt / "instances" / (capture::FrameId(k) + ".png"), instances);
          !s) {
        return fail(s.error());
      }
      for (size_t s = 0; s < sample_frames.size(); ++s) {
        if (sample_frames[s] == k)
          samples[s] = {k, rgb.clone(), depth_mm.clone(), instances.clone()};
      }
      progress.Advance();
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) pool.emplace_back(worker, colors[t].get());
  for (auto& t : pool) t.join();
  colors.clear();
  progress.End();
  if (first_error) return std::unexpected(*first_error);
  const double render_s = std::chrono::duration<double>(
                              std::chrono::steady_clock::now() - render_start)
                              .count();

  std::vector<capture::Frame> odometry(frames), truth(frames);
  for (int k = 0; k < frames; ++k) {
    const size_t pose = static_cast<size_t>(k) * every;
    for (auto* list : {&odometry, &truth}) {
      capture::Frame& f = (*list)[k];
      f.index = k;
      f.id = capture::FrameId(k);
      f.timestamp_s = walk.truth[pose].timestamp_s;
      f.rgb_intrinsics = rgb_k;
    }
    odometry[k].world_T_camera = walk.odometry[pose].world_T_camera;
    truth[k].world_T_camera = walk.truth[pose].world_T_camera;
  }
  std::vector<capture::Frame> all_truth(walk.truth.size());
  for (size_t i = 0; i < walk.truth.size(); ++i) {
    all_truth[i].id = capture::FrameId(static_cast<int>(i));
    all_truth[i].timestamp_s = walk.truth[i].timestamp_s;
    all_truth[i].world_T_camera = walk.truth[i].world_T_camera;
  }
  GIST_ASSIGN_OR_RETURN(const std::string scene_bytes, ReadBytes(scene_path));
  GIST_ASSIGN_OR_RETURN(const std::string catalogue_bytes,
                        ReadBytes(catalogue_path));
  GIST_RETURN_IF_ERROR(io::WriteFileAtomic(gt / "scene.json", scene_bytes));
  GIST_RETURN_IF_ERROR(
      io::WriteFileAtomic(gt / "catalogue.json", catalogue_bytes));
  GIST_RETURN_IF_ERROR(io::WriteFileAtomic(gt / "poses.csv", PosesCsv(truth)));
  GIST_RETURN_IF_ERROR(
      io::WriteFileAtomic(gt / "trajectory.csv", PosesCsv(all_truth)));
  GIST_RETURN_IF_ERROR(io::WriteFileAtomic(gt / "instances.json",
                                           index.ToJson(scene).dump(1) + "\n"));
  nlohmann::json render_json = ToJson(options);
  render_json["format_version"] = 1;
  render_json["seed"] = seed;
  GIST_RETURN_IF_ERROR(
      io::WriteFileAtomic(gt / "render.json", render_json.dump(1) + "\n"));
  GIST_RETURN_IF_ERROR(
      io::WriteImageAtomic(gt / "contact_sheet.png", ContactSheet(samples)));
  GIST_RETURN_IF_ERROR(writer.Finish(odometry, ImuFromTrajectory(walk.truth)));

  RenderSummary summary;
  summary.frames = frames;
  summary.poses = static_cast<int>(walk.truth.size());
  summary.walk_length_m = walk.length_m;
  summary.walk_duration_s =
      walk.truth.empty() ? 0 : walk.truth.back().timestamp_s;
  summary.seconds_rendering = render_s;
  summary.seconds_total =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  return summary;
}

}  // namespace gist::generators
