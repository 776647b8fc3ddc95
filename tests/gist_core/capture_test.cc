#include "gist/capture/capture.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <sstream>
#include <thread>

namespace gist::capture {
namespace {
namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  fs::path p = fs::temp_directory_path() /
               ("gist_capture_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

void WriteText(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
}

std::string ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string RandomBytes(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::string out(n, '\0');
  for (char& c : out) c = static_cast<char>(rng() & 0xFF);
  return out;
}

// Depth in mm with a per-frame pattern: 1000 + 10·frame + u, 0 (invalid) on
// the first row.
cv::Mat MakeDepth(int frame,
                  int width = kDepthWidth,
                  int height = kDepthHeight) {
  cv::Mat depth(height, width, CV_16UC1);
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      depth.at<uint16_t>(v, u) =
          v == 0 ? 0 : static_cast<uint16_t>(1000 + 10 * frame + u);
    }
  }
  return depth;
}

cv::Mat MakeConfidence(int frame) {
  cv::Mat c(kDepthHeight, kDepthWidth, CV_8UC1);
  for (int v = 0; v < c.rows; ++v) {
    for (int u = 0; u < c.cols; ++u) c.at<uint8_t>(v, u) = (u + v + frame) % 3;
  }
  return c;
}

// Smooth colour gradients (JPEG keeps them within a few levels).
cv::Mat MakeRgb(int frame, int width, int height) {
  cv::Mat rgb(height, width, CV_8UC3);
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      rgb.at<cv::Vec3b>(v, u) =
          cv::Vec3b(static_cast<uint8_t>(u * 255 / width),
                    static_cast<uint8_t>(v * 255 / height),
                    static_cast<uint8_t>(40 * frame));
    }
  }
  return rgb;
}

// The real app's spelling: ", " separators, 6-digit frames, no header in
// camera_matrix.csv.
constexpr char kStrayHeader[] = "timestamp, frame, x, y, z, qx, qy, qz, qw\n";
constexpr char kStrayCameraMatrix[] =
    "1600.5, 0.0, 959.75\n0.0, 1600.5, 719.25\n0.0, 0.0, 1.0\n";

// Three frames: camera looking along world −z (q = (1, 0, 0, 0)), then turned
// 90° about world +y, then the identity.
const std::string kStrayRows =
    "12345.678901, 000000, 0.1, 1.2, -0.3, 1.0, 0.0, 0.0, 0.0\n"
    "12345.695567, 000001, 0.2, 1.25, -0.35, 0.0, 0.7071067811865476, 0.0, "
    "0.7071067811865476\n"
    "12345.712234, 000002, 0.3, 1.3, -0.4, 0.0, 0.0, 0.0, 1.0\n";

// A capture as the Stray app writes it, without RGB.
fs::path MakeStrayCapture(const std::string& name,
                          const std::string& rows = kStrayRows,
                          bool confidence = true) {
  const fs::path dir = TempDir(name);
  WriteText(dir / "odometry.csv", kStrayHeader + rows);
  WriteText(dir / "camera_matrix.csv", kStrayCameraMatrix);
  WriteText(dir / "imu.csv",
            "timestamp, a_x, a_y, a_z, alpha_x, alpha_y, alpha_z\n"
            "12345.670000, 0.01, -0.99, 0.02, 0.001, 0.002, -0.003\n"
            "12345.680000, 0.02, -1.01, 0.03, 0.004, 0.005, -0.006\n");
  fs::create_directories(dir / "depth");
  if (confidence) fs::create_directories(dir / "confidence");
  for (int i = 0; i < 3; ++i) {
    cv::imwrite((dir / "depth" / (FrameId(i) + ".png")).string(), MakeDepth(i));
    if (confidence) {
      cv::imwrite((dir / "confidence" / (FrameId(i) + ".png")).string(),
                  MakeConfidence(i));
    }
  }
  return dir;
}

// Expects an error whose message contains every one of `parts`.
template <typename T>
void ExpectError(const Result<T>& result,
                 ErrorCode code,
                 std::initializer_list<std::string> parts) {
  ASSERT_FALSE(result.has_value()) << "expected an error";
  EXPECT_EQ(result.error().code, code) << result.error().message;
  for (const std::string& part : parts) {
    EXPECT_NE(result.error().message.find(part), std::string::npos)
        << "'" << result.error().message << "' lacks '" << part << "'";
  }
}

bool SameImage(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() &&
         cv::norm(a, b, cv::NORM_INF) == 0;
}

size_t CountEntries(const fs::path& dir) {
  return static_cast<size_t>(
      std::distance(fs::directory_iterator(dir), fs::directory_iterator()));
}

TEST(Capture, OpensHandMadeStrayCapture) {
  const fs::path dir = MakeStrayCapture("stray");
  auto capture = Capture::Open(dir);
  ASSERT_TRUE(capture.has_value()) << capture.error().message;
  ASSERT_EQ(capture->size(), 3);
  EXPECT_FALSE(capture->has_rgb());
  EXPECT_TRUE(capture->has_confidence());

  // No RGB: the size is the common one nearest 2·(cx, cy) = (1919.5, 1438.5).
  const Intrinsics& rgb = capture->rgb_intrinsics();
  EXPECT_EQ(rgb.width, 1920);
  EXPECT_EQ(rgb.height, 1440);
  EXPECT_EQ(rgb.fx, 1600.5);
  EXPECT_EQ(rgb.cy, 719.25);
  // Depth K = K / 7.5 (1920 / 256 = 1440 / 192 = 7.5), tolerance 1e-12.
  const Intrinsics& depth = capture->depth_intrinsics();
  EXPECT_EQ(depth.width, 256);
  EXPECT_EQ(depth.height, 192);
  EXPECT_NEAR(depth.fx, 1600.5 / 7.5, 1e-12);
  EXPECT_NEAR(depth.fy, 1600.5 / 7.5, 1e-12);
  EXPECT_NEAR(depth.cx, 959.75 / 7.5, 1e-12);
  EXPECT_NEAR(depth.cy, 719.25 / 7.5, 1e-12);
  const Eigen::Matrix3d scale =
      Eigen::Vector3d(1 / 7.5, 1 / 7.5, 1).asDiagonal();
  EXPECT_TRUE(depth.K().isApprox(scale * rgb.K(), 1e-12));

  const Frame& f0 = capture->frame(0);
  EXPECT_EQ(f0.index, 0);
  EXPECT_EQ(f0.id, "000000");
  EXPECT_DOUBLE_EQ(f0.timestamp_s, 12345.678901);
  EXPECT_FALSE(f0.rgb_intrinsics.has_value());
  // q = (qx, qy, qz, qw) = (1, 0, 0, 0): OpenCV camera looking along world
  // −z (ARKit forward) with +y down, R = diag(1, −1, −1). Exact to 1e-12.
  const Eigen::Matrix3d r0 = f0.world_T_camera.linear();
  EXPECT_TRUE(r0.isApprox(
      Eigen::Vector3d(1, -1, -1).asDiagonal().toDenseMatrix(), 1e-12))
      << r0;
  EXPECT_TRUE(f0.world_T_camera.translation().isApprox(
      Eigen::Vector3d(0.1, 1.2, -0.3), 1e-12));
  // 90° about +y: camera forward (+z) maps to world +x.
  Eigen::Matrix3d r1_expected;
  r1_expected << 0, 0, 1, 0, 1, 0, -1, 0, 0;
  EXPECT_TRUE(
      capture->frame(1).world_T_camera.linear().isApprox(r1_expected, 1e-12));
  EXPECT_TRUE(capture->frame(2).world_T_camera.linear().isIdentity(1e-12));

  auto depth_mm = capture->LoadDepth(1);
  ASSERT_TRUE(depth_mm.has_value()) << depth_mm.error().message;
  EXPECT_EQ(depth_mm->type(), CV_16UC1);
  EXPECT_EQ(depth_mm->at<uint16_t>(5, 20), 1000 + 10 + 20);  // millimetres
  EXPECT_EQ(depth_mm->at<uint16_t>(0, 20), 0);               // no return
  auto confidence = capture->LoadConfidence(2);
  ASSERT_TRUE(confidence.has_value()) << confidence.error().message;
  EXPECT_TRUE(SameImage(*confidence, MakeConfidence(2)));

  ExpectError(capture->LoadRgb(0), ErrorCode::kFailedPrecondition, {"no RGB"});
  ExpectError(capture->LoadDepth(3),
              ErrorCode::kInvalidArgument,
              {"frame 3 out of range"});

  ASSERT_EQ(capture->imu().size(), 2u);
  EXPECT_DOUBLE_EQ(capture->imu()[1].accel_g.y(), -1.01);
  EXPECT_DOUBLE_EQ(capture->imu()[1].gyro_rad_s.z(), -0.006);
  fs::remove_all(dir);
}

TEST(Capture, NoConfidenceFolderMeansAllHigh) {
  const fs::path dir = MakeStrayCapture("noconf", kStrayRows, false);
  auto capture = Capture::Open(dir);
  ASSERT_TRUE(capture.has_value()) << capture.error().message;
  EXPECT_FALSE(capture->has_confidence());
  auto confidence = capture->LoadConfidence(0);
  ASSERT_TRUE(confidence.has_value());
  EXPECT_TRUE(SameImage(
      *confidence, cv::Mat(kDepthHeight, kDepthWidth, CV_8UC1, cv::Scalar(2))));
  fs::remove_all(dir);
}

TEST(Capture, FifteenColumnsGivePerFrameIntrinsicsAndRgbMayBeOneShort) {
  const fs::path dir = TempDir("fifteen");
  WriteText(
      dir / "odometry.csv",
      "timestamp, frame, x, y, z, qx, qy, qz, qw, fx, fy, cx, cy, "
      "distortion_center_x, distortion_center_y\n"
      "1.0, 000000, 0, 0, 0, 0, 0, 0, 1, 801.5, 802.25, 479.5, 361.0, , \n"
      "1.5, 000001, 0, 0, 0.5, 0, 0, 0, 1, 790, 791, 481, 359, 480.1, "
      "360.2\n"
      "2.0, 000002, 0, 0, 1.0, 0, 0, 0, 1, , , , , , \n");
  WriteText(dir / "camera_matrix.csv", "800, 0, 480\n0, 800, 360\n0, 0, 1\n");
  fs::create_directories(dir / "depth");
  fs::create_directories(dir / "rgb");
  for (int i = 0; i < 3; ++i) {
    cv::imwrite((dir / "depth" / (FrameId(i) + ".png")).string(), MakeDepth(i));
  }
  // RGB (PNG, 960×720) lacks the last frame, as real captures can.
  for (int i = 0; i < 2; ++i) {
    cv::imwrite((dir / "rgb" / (FrameId(i) + ".png")).string(),
                MakeRgb(i, 960, 720));
  }
  auto capture = Capture::Open(dir);
  ASSERT_TRUE(capture.has_value()) << capture.error().message;
  EXPECT_TRUE(capture->has_rgb());
  EXPECT_FALSE(capture->has_confidence());
  EXPECT_EQ(capture->rgb_intrinsics().width, 960);  // from the first frame
  EXPECT_EQ(capture->rgb_intrinsics().height, 720);
  EXPECT_DOUBLE_EQ(capture->depth_intrinsics().fx, 800.0 * 256 / 960);

  const auto& k0 = capture->frame(0).rgb_intrinsics;
  ASSERT_TRUE(k0.has_value());
  EXPECT_EQ(k0->fx, 801.5);
  EXPECT_EQ(k0->fy, 802.25);
  EXPECT_EQ(k0->cx, 479.5);
  EXPECT_EQ(k0->cy, 361.0);
  EXPECT_EQ(k0->width, 960);
  EXPECT_EQ(k0->height, 720);
  ASSERT_TRUE(capture->frame(1).rgb_intrinsics.has_value());
  EXPECT_EQ(capture->frame(1).rgb_intrinsics->fx, 790);
  EXPECT_FALSE(capture->frame(2).rgb_intrinsics.has_value());  // all empty
  EXPECT_DOUBLE_EQ(capture->frame(2).world_T_camera.translation().z(), 1.0);

  auto rgb = capture->LoadRgb(1);
  ASSERT_TRUE(rgb.has_value()) << rgb.error().message;
  EXPECT_TRUE(SameImage(*rgb, MakeRgb(1, 960, 720)));
  ExpectError(capture->LoadRgb(2),
              ErrorCode::kNotFound,
              {"rgb/000002", "one frame short"});
  fs::remove_all(dir);
}

Intrinsics WriterK() {
  Intrinsics k;
  k.fx = 700.125;
  k.fy = 701.0625;
  k.cx = 479.3;
  k.cy = 359.7;
  k.width = 960;
  k.height = 720;
  return k;
}

std::vector<Frame> WriterFrames(int n) {
  std::vector<Frame> frames(n);
  for (int i = 0; i < n; ++i) {
    Frame& f = frames[i];
    f.index = i;
    f.id = FrameId(i);
    f.timestamp_s = 1000.0 + i / 60.0;
    const Eigen::AngleAxisd turn(
        0.3 * i + 0.1, Eigen::Vector3d(0.2, 1, -0.1 * i).normalized());
    f.world_T_camera.linear() =
        turn.toRotationMatrix() * Eigen::Vector3d(1, -1, -1).asDiagonal();
    f.world_T_camera.translation() =
        Eigen::Vector3d(0.1 * i + 1.0 / 3.0, 1.4, -0.07 * i - M_PI);
    f.rgb_intrinsics = WriterK();
  }
  if (n > 2) frames[2].rgb_intrinsics->fx = 705.123456789;  // drift
  return frames;
}

std::vector<ImuSample> WriterImu() {
  std::vector<ImuSample> imu(3);
  for (int i = 0; i < 3; ++i) {
    imu[i].timestamp_s = 999.99 + 0.01 * i;
    imu[i].accel_g = Eigen::Vector3d(0.01 * i, -1.0 + 1e-7 * i, 0.1 / 3);
    imu[i].gyro_rad_s = Eigen::Vector3d(0.001, -0.002 * i, 1.0 / 7);
  }
  return imu;
}

// Writes `n` frames from two threads (even / odd) and finishes.
Status WriteCapture(const fs::path& out,
                    int n,
                    const CaptureWriter::Options& o) {
  GIST_ASSIGN_OR_RETURN(auto writer, CaptureWriter::Create(out, WriterK(), o));
  std::vector<Status> results(2);
  std::vector<std::thread> threads;
  for (int t = 0; t < 2; ++t) {
    threads.emplace_back([&, t] {
      for (int i = t; i < n; i += 2) {
        Status s = writer.WriteFrame(
            i, MakeRgb(i, 960, 720), MakeDepth(i), MakeConfidence(i));
        if (!s) {
          results[t] = s;
          return;
        }
      }
    });
  }
  for (auto& th : threads) th.join();
  for (const Status& s : results) GIST_RETURN_IF_ERROR(s);
  if (!o.per_frame_intrinsics) {
    std::vector<Frame> frames = WriterFrames(n);
    for (Frame& f : frames) f.rgb_intrinsics.reset();
    return writer.Finish(frames, {});
  }
  return writer.Finish(WriterFrames(n), WriterImu());
}

std::map<std::string, std::string> FolderBytes(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file()) {
      out[fs::relative(e.path(), dir).string()] = ReadBytes(e.path());
    }
  }
  return out;
}

TEST(CaptureWriter, RoundTripsThroughTheReaderFromTwoThreads) {
  const fs::path dir = TempDir("roundtrip");
  const int n = 5;
  CaptureWriter::Options options;
  options.jpeg_quality = 95;
  auto written = WriteCapture(dir / "a", n, options);
  ASSERT_TRUE(written.has_value()) << written.error().message;
  // Only the finished capture remains: no staging or temporary files.
  EXPECT_EQ(CountEntries(dir), 1u);

  auto capture = Capture::Open(dir / "a");
  ASSERT_TRUE(capture.has_value()) << capture.error().message;
  ASSERT_EQ(capture->size(), n);
  EXPECT_TRUE(capture->has_rgb());
  EXPECT_TRUE(capture->has_confidence());
  const Intrinsics k = WriterK();
  EXPECT_EQ(capture->rgb_intrinsics().fx, k.fx);  // shortest round-trip text
  EXPECT_EQ(capture->rgb_intrinsics().fy, k.fy);
  EXPECT_EQ(capture->rgb_intrinsics().cx, k.cx);
  EXPECT_EQ(capture->rgb_intrinsics().cy, k.cy);
  EXPECT_EQ(capture->rgb_intrinsics().width, k.width);
  EXPECT_EQ(capture->rgb_intrinsics().height, k.height);
  EXPECT_EQ(capture->depth_intrinsics().width, kDepthWidth);

  const std::vector<Frame> expected = WriterFrames(n);
  for (int i = 0; i < n; ++i) {
    const Frame& f = capture->frame(i);
    EXPECT_EQ(f.id, FrameId(i));
    EXPECT_EQ(f.timestamp_s, expected[i].timestamp_s);
    // Rotation → quaternion → rotation; tolerance 1e-9 per element.
    EXPECT_LT((f.world_T_camera.matrix() - expected[i].world_T_camera.matrix())
                  .cwiseAbs()
                  .maxCoeff(),
              1e-9)
        << "frame " << i;
    ASSERT_TRUE(f.rgb_intrinsics.has_value());
    EXPECT_EQ(f.rgb_intrinsics->fx, expected[i].rgb_intrinsics->fx);
    EXPECT_EQ(f.rgb_intrinsics->cy, expected[i].rgb_intrinsics->cy);

    auto depth = capture->LoadDepth(i);
    ASSERT_TRUE(depth.has_value()) << depth.error().message;
    EXPECT_TRUE(SameImage(*depth, MakeDepth(i)));  // PNG: lossless
    auto confidence = capture->LoadConfidence(i);
    ASSERT_TRUE(confidence.has_value()) << confidence.error().message;
    EXPECT_TRUE(SameImage(*confidence, MakeConfidence(i)));
    auto rgb = capture->LoadRgb(i);
    ASSERT_TRUE(rgb.has_value()) << rgb.error().message;
    // JPEG at quality 95 on smooth gradients: mean error below 2 levels.
    cv::Mat diff;
    cv::absdiff(*rgb, MakeRgb(i, 960, 720), diff);
    EXPECT_LT(cv::mean(diff)[0] + cv::mean(diff)[1] + cv::mean(diff)[2], 6.0);
  }
  ASSERT_EQ(capture->imu().size(), 3u);
  EXPECT_EQ(capture->imu()[2].accel_g, WriterImu()[2].accel_g);
  EXPECT_EQ(capture->imu()[2].gyro_rad_s, WriterImu()[2].gyro_rad_s);

  // The same inputs give the same bytes, whatever the thread interleaving.
  ASSERT_TRUE(WriteCapture(dir / "b", n, options).has_value());
  const auto a = FolderBytes(dir / "a");
  const auto b = FolderBytes(dir / "b");
  EXPECT_EQ(a.size(), 3u * n + 4);  // rgb, depth, confidence, 3 CSVs, marker
  EXPECT_TRUE(a == b);
  EXPECT_TRUE(ReadBytes(dir / "a" / "odometry.csv")
                  .starts_with("timestamp, frame, x, y, z, qx, qy, qz, qw, fx, "
                               "fy, cx, cy, distortion_center_x, "
                               "distortion_center_y\n"));
  fs::remove_all(dir);
}

TEST(Capture, ReducedRgbLoadIsTheFrameAtAQuarterOfItsSize) {
  const fs::path dir = TempDir("reduced");
  CaptureWriter::Options options;
  options.jpeg_quality = 95;
  ASSERT_TRUE(WriteCapture(dir / "a", 2, options).has_value());
  auto capture = Capture::Open(dir / "a");
  ASSERT_TRUE(capture.has_value()) << capture.error().message;
  auto full = capture->LoadRgb(1);
  auto quarter = capture->LoadRgb(1, 4);
  ASSERT_TRUE(full.has_value() && quarter.has_value());
  EXPECT_EQ(quarter->cols, 240);
  EXPECT_EQ(quarter->rows, 180);
  // The DCT-domain decode agrees with an area resize of the full decode.
  cv::Mat resized;
  cv::resize(*full, resized, quarter->size(), 0, 0, cv::INTER_AREA);
  EXPECT_LT(cv::norm(resized, *quarter, cv::NORM_L1) / resized.total(), 12.0);
  auto same = capture->LoadRgb(1, 1);
  ASSERT_TRUE(same.has_value());
  EXPECT_EQ(cv::norm(*same, *full, cv::NORM_INF), 0.0);
  auto bad = capture->LoadRgb(1, 3);
  ASSERT_FALSE(bad.has_value());
  EXPECT_NE(bad.error().message.find("reduce = 3"), std::string::npos);
  fs::remove_all(dir);
}

TEST(CaptureWriter, NineColumnsWithoutRgbOrConfidenceRoundTrip) {
  const fs::path dir = TempDir("nine");
  Intrinsics k = WriterK();
  k.cx = 480;  // with no RGB the reader infers 960×720 from 2·(cx, cy)
  k.cy = 360;
  CaptureWriter::Options options;
  options.per_frame_intrinsics = false;
  {
    auto writer = CaptureWriter::Create(dir / "out/", k, options);
    ASSERT_TRUE(writer.has_value()) << writer.error().message;
    std::vector<Frame> frames = WriterFrames(2);
    for (Frame& f : frames) f.rgb_intrinsics.reset();
    for (int i = 0; i < 2; ++i) {
      ASSERT_TRUE(writer->WriteFrame(i, {}, MakeDepth(i), {}).has_value());
    }
    auto finished = writer->Finish(frames, {});
    ASSERT_TRUE(finished.has_value()) << finished.error().message;
    ExpectError(writer->Finish(frames, {}),
                ErrorCode::kFailedPrecondition,
                {"already"});
  }
  EXPECT_EQ(ReadBytes(dir / "out" / "camera_matrix.csv"),
            "700.125, 0, 480\n0, 701.0625, 360\n0, 0, 1\n");
  EXPECT_FALSE(fs::exists(dir / "out" / "rgb"));
  EXPECT_FALSE(fs::exists(dir / "out" / "confidence"));
  EXPECT_FALSE(fs::exists(dir / "out" / "imu.csv"));
  auto capture = Capture::Open(dir / "out");
  ASSERT_TRUE(capture.has_value()) << capture.error().message;
  EXPECT_FALSE(capture->has_rgb());
  EXPECT_EQ(capture->rgb_intrinsics().width, 960);
  EXPECT_EQ(capture->rgb_intrinsics().height, 720);
  EXPECT_FALSE(capture->frame(1).rgb_intrinsics.has_value());
  EXPECT_LT((capture->frame(1).world_T_camera.matrix() -
             WriterFrames(2)[1].world_T_camera.matrix())
                .cwiseAbs()
                .maxCoeff(),
            1e-9);
  fs::remove_all(dir);
}

// ---- Misuse: each error names the file and what is wrong. ----

TEST(Capture, MissingOdometryIsNotFound) {
  const fs::path dir = MakeStrayCapture("noodom");
  fs::remove(dir / "odometry.csv");
  ExpectError(
      Capture::Open(dir), ErrorCode::kNotFound, {"odometry.csv: missing"});
  ExpectError(
      Capture::Open(dir / "nope"), ErrorCode::kNotFound, {"does not exist"});
  fs::remove_all(dir);
}

TEST(Capture, MissingDepthFrameIsNotFound) {
  const fs::path dir = MakeStrayCapture("nodepth");
  fs::remove(dir / "depth" / "000001.png");
  ExpectError(Capture::Open(dir),
              ErrorCode::kNotFound,
              {"depth/000001.png: missing", "odometry.csv:3"});
  fs::remove_all(dir / "depth");
  ExpectError(Capture::Open(dir), ErrorCode::kNotFound, {"depth: missing"});
  fs::remove_all(dir);
}

TEST(Capture, MissingConfidenceOrRgbFrameIsNotFound) {
  const fs::path dir = MakeStrayCapture("noconfframe");
  fs::remove(dir / "confidence" / "000002.png");
  ExpectError(Capture::Open(dir),
              ErrorCode::kNotFound,
              {"confidence/000002.png: missing"});
  fs::remove_all(dir / "confidence");
  fs::create_directories(dir / "rgb");
  // RGB may lack only the last frame; here it lacks frame 1.
  cv::imwrite((dir / "rgb" / "000000.jpg").string(), MakeRgb(0, 1920, 1440));
  ExpectError(
      Capture::Open(dir), ErrorCode::kNotFound, {"rgb/000001.jpg: missing"});
  fs::remove_all(dir);
}

TEST(Capture, BadOdometryValuesNameFileLineAndColumn) {
  struct Case {
    std::string rows;
    std::vector<std::string> parts;
  };
  const std::vector<Case> cases = {
      {"1.0, 000000, nan, 0, 0, 0, 0, 0, 1\n",
       {"odometry.csv:2: column x: 'nan' is not finite"}},
      {"1.0, 000000, 0, 0, 0, 0, 0, 0, 1\n2.0, 000001, 0, 0, 0, 0, 0, 0, abc\n",
       {"odometry.csv:3: column qw: not a number"}},
      {"1.0, 000000, 0, 0, inf, 0, 0, 0, 1\n",
       {"column z: 'inf' is not finite"}},
      {"1.0, 000000, 0, 0, 0, 0, 0, 0, 0.93\n",
       {"odometry.csv:2: quaternion norm 0.93 is not 1"}},
      {"1.0, 000000, 0, 0, 0, 0, 0, 0, 1\n1.0, 000001, 0, 0, 0, 0, 0, 0, 1\n",
       {"odometry.csv:3: timestamp 1.0 is not after the previous row's 1"}},
      {"2.0, 000000, 0, 0, 0, 0, 0, 0, 1\n1.0, 000001, 0, 0, 0, 0, 0, 0, 1\n",
       {"odometry.csv:3: timestamp"}},
      {"1.0, 000000, 0, 0, 0, 0, 0, 0, 1\n2.0, 000000, 0, 0, 0, 0, 0, 0, 1\n",
       {"odometry.csv:3: frame 000000 appears twice"}},
      {"1.0, frame0, 0, 0, 0, 0, 0, 0, 1\n", {"odometry.csv:2: column frame"}},
      {"1.0, 000000, 0, 0, 0, 0, 0, 1\n", {"odometry.csv:2: 8 fields"}},
      {"", {"odometry.csv: no frames"}},
  };
  for (const Case& c : cases) {
    const fs::path dir = MakeStrayCapture("badodom", c.rows);
    auto capture = Capture::Open(dir);
    ASSERT_FALSE(capture.has_value()) << c.rows;
    EXPECT_EQ(capture.error().code, ErrorCode::kParse);
    for (const std::string& part : c.parts) {
      EXPECT_NE(capture.error().message.find(part), std::string::npos)
          << capture.error().message << " lacks " << part;
    }
    fs::remove_all(dir);
  }
}

TEST(Capture, BadOdometryHeaderIsRejected) {
  const fs::path dir = MakeStrayCapture("badheader");
  WriteText(
      dir / "odometry.csv",
      "timestamp, frame, x, y, z, qx, qy, qz\n1, 000000, 0, 0, 0, 0, 0, 0\n");
  ExpectError(Capture::Open(dir),
              ErrorCode::kParse,
              {"odometry.csv:1: header lacks column 'qw'"});
  WriteText(dir / "odometry.csv",
            "timestamp, frame, x, y, z, qx, qy, qz, qw, speed\n");
  ExpectError(Capture::Open(dir),
              ErrorCode::kParse,
              {"odometry.csv:1: unknown column 'speed'"});
  fs::remove_all(dir);
}

TEST(Capture, GarbageBytesAsOdometryNeverCrash) {
  const fs::path dir = MakeStrayCapture("garbage");
  for (uint32_t seed = 0; seed < 50; ++seed) {
    WriteText(dir / "odometry.csv", RandomBytes(1 + seed * 97, seed));
    auto capture = Capture::Open(dir);
    ASSERT_FALSE(capture.has_value());
    EXPECT_EQ(capture.error().code, ErrorCode::kParse);
    EXPECT_NE(capture.error().message.find("odometry.csv"), std::string::npos);
  }
  // Every truncation of a valid file: an error or a shorter capture.
  const std::string valid = std::string(kStrayHeader) + kStrayRows;
  for (size_t n = 0; n <= valid.size(); ++n) {
    WriteText(dir / "odometry.csv", valid.substr(0, n));
    auto capture = Capture::Open(dir);
    if (capture) {
      EXPECT_LE(capture->size(), 3);
    }
  }
  // Garbage in the other tables as well.
  WriteText(dir / "odometry.csv", valid);
  WriteText(dir / "imu.csv", RandomBytes(300, 7));
  ExpectError(Capture::Open(dir), ErrorCode::kParse, {"imu.csv:1:"});
  fs::remove(dir / "imu.csv");
  WriteText(dir / "camera_matrix.csv", RandomBytes(300, 8));
  ExpectError(Capture::Open(dir), ErrorCode::kParse, {"camera_matrix.csv"});
  fs::remove_all(dir);
}

TEST(Capture, MalformedCameraMatrixIsRejected) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"1600, 0, 960\n0, 1600\n0, 0, 1\n",
       "camera_matrix.csv:2: expected 3 numbers, got 2"},
      {"1600, 0, 960\n0, 1600, 720\n", "expected 3 rows"},
      {"1600, 0, 960\n0, 1600, 720\n0, 0, 2\n",
       "camera_matrix.csv:3: last row must be 0, 0, 1"},
      {"-1600, 0, 960\n0, 1600, 720\n0, 0, 1\n",
       "fx = -1600, fy = 1600: must be > 0"},
      {"1600, 0, x\n0, 1600, 720\n0, 0, 1\n",
       "camera_matrix.csv:1: column 3: not a number"},
      {"1600, 5, 960\n0, 1600, 720\n0, 0, 1\n", "skew"},
  };
  for (const auto& [text, part] : cases) {
    const fs::path dir = MakeStrayCapture("badk");
    WriteText(dir / "camera_matrix.csv", text);
    ExpectError(Capture::Open(dir), ErrorCode::kParse, {part});
    fs::remove_all(dir);
  }
  // Principal point outside the RGB frame read from rgb/000000.jpg.
  const fs::path dir = MakeStrayCapture("badpp");
  fs::create_directories(dir / "rgb");
  for (int i = 0; i < 3; ++i) {
    cv::imwrite((dir / "rgb" / (FrameId(i) + ".jpg")).string(),
                MakeRgb(i, 640, 480));
  }
  ExpectError(Capture::Open(dir),
              ErrorCode::kParse,
              {"camera_matrix.csv: principal point (959.75, 719.25) is outside "
               "the 640x480 RGB image"});
  fs::remove_all(dir);
}

TEST(Capture, WrongDepthFormatIsReportedOnLoad) {
  const fs::path dir = MakeStrayCapture("baddepth");
  cv::imwrite((dir / "depth" / "000001.png").string(),
              cv::Mat(kDepthHeight, kDepthWidth, CV_8UC3, cv::Scalar(1, 2, 3)));
  cv::imwrite((dir / "depth" / "000002.png").string(), MakeDepth(2, 128, 96));
  auto capture = Capture::Open(dir);
  ASSERT_TRUE(capture.has_value()) << capture.error().message;
  ExpectError(capture->LoadDepth(1),
              ErrorCode::kParse,
              {"depth/000001.png: expected 16-bit single-channel, got 8-bit "
               "3-channel"});
  ExpectError(capture->LoadDepth(2),
              ErrorCode::kParse,
              {"depth/000002.png: size 128x96, expected 256x192"});
  // Absurd sizes are rejected from the header, before decoding.
  cv::imwrite((dir / "depth" / "000002.png").string(), MakeDepth(2, 100000, 1));
  ExpectError(capture->LoadDepth(2),
              ErrorCode::kParse,
              {"depth/000002.png: size 100000x1, expected 256x192"});
  // As the first frame it fixes the depth size: no depth sensor's, and
  // (smaller) not the 4:3 of the RGB.
  cv::imwrite((dir / "depth" / "000000.png").string(), MakeDepth(0, 100000, 1));
  ExpectError(Capture::Open(dir),
              ErrorCode::kParse,
              {"depth/000000.png: size 100000x1 is not a depth map's (sides up "
               "to 4096 pixels)"});
  cv::imwrite((dir / "depth" / "000000.png").string(), MakeDepth(0, 1000, 1));
  ExpectError(Capture::Open(dir),
              ErrorCode::kParse,
              {"depth/000000.png: size 1000x1 does not have the aspect ratio "
               "of the 1920x1440 RGB image"});
  fs::remove_all(dir);
}

TEST(Capture, CorruptOrTruncatedPngIsReportedOnLoad) {
  const fs::path dir = MakeStrayCapture("corrupt");
  WriteText(dir / "depth" / "000001.png", RandomBytes(5000, 3));
  const std::string png = ReadBytes(dir / "depth" / "000002.png");
  WriteText(dir / "depth" / "000002.png", png.substr(0, png.size() / 2));
  auto capture = Capture::Open(dir);
  ASSERT_TRUE(capture.has_value()) << capture.error().message;
  ExpectError(capture->LoadDepth(1),
              ErrorCode::kParse,
              {"depth/000001.png: not a valid PNG"});
  ExpectError(capture->LoadDepth(2),
              ErrorCode::kParse,
              {"depth/000002.png: cannot decode"});
  fs::remove(dir / "depth" / "000002.png");
  ExpectError(capture->LoadDepth(2),
              ErrorCode::kNotFound,
              {"depth/000002.png: missing"});
  // A corrupt first frame fails Open, which reads its size.
  cv::imwrite((dir / "depth" / "000002.png").string(), MakeDepth(2));
  WriteText(dir / "depth" / "000000.png", RandomBytes(100, 4));
  ExpectError(Capture::Open(dir),
              ErrorCode::kParse,
              {"depth/000000.png: not a valid PNG"});
  fs::remove_all(dir);
}

TEST(Capture, ConfidenceOutsideZeroToTwoIsRejected) {
  const fs::path dir = MakeStrayCapture("badconf");
  cv::Mat c = MakeConfidence(1);
  c.at<uint8_t>(3, 5) = 7;
  cv::imwrite((dir / "confidence" / "000001.png").string(), c);
  cv::imwrite((dir / "confidence" / "000002.png").string(),
              cv::Mat(kDepthHeight, kDepthWidth, CV_16UC1, cv::Scalar(1)));
  auto capture = Capture::Open(dir);
  ASSERT_TRUE(capture.has_value()) << capture.error().message;
  ExpectError(capture->LoadConfidence(1),
              ErrorCode::kParse,
              {"confidence/000001.png: value 7 at (5, 3) is not in {0, 1, 2}"});
  ExpectError(capture->LoadConfidence(2),
              ErrorCode::kParse,
              {"confidence/000002.png: expected 8-bit single-channel, got "
               "16-bit 1-channel"});
  fs::remove_all(dir);
}

TEST(Capture, UndecodableVideoIsAClearError) {
  const fs::path dir = MakeStrayCapture("video");
  WriteText(dir / "rgb.mp4", RandomBytes(2000, 9));
  auto capture = Capture::Open(dir);
  ASSERT_TRUE(capture.has_value()) << capture.error().message;
  EXPECT_TRUE(capture->has_rgb());
  EXPECT_EQ(capture->rgb_intrinsics().width, 1920);  // from K, not the video
  ExpectError(
      capture->LoadRgb(0),
      ErrorCode::kIo,
      {"rgb.mp4: cannot decode (OpenCV built without a video backend?)"});
  fs::remove_all(dir);
}

TEST(CaptureWriter, AbandonedWriterLeavesNothing) {
  const fs::path dir = TempDir("abandon");
  {
    auto writer = CaptureWriter::Create(dir / "out", WriterK(), {});
    ASSERT_TRUE(writer.has_value()) << writer.error().message;
    ASSERT_TRUE(writer->WriteFrame(0, MakeRgb(0, 960, 720), MakeDepth(0), {})
                    .has_value());
    EXPECT_TRUE(fs::exists(writer->staging_dir() / "depth" / "000000.png"));
    EXPECT_FALSE(fs::exists(dir / "out"));
  }
  EXPECT_EQ(CountEntries(dir), 0u);
  fs::remove_all(dir);
}

TEST(CaptureWriter, FinishWithAFrameNeverWrittenFailsAndLeavesNothing) {
  const fs::path dir = TempDir("unwritten");
  {
    auto writer = CaptureWriter::Create(dir / "out", WriterK(), {});
    ASSERT_TRUE(writer.has_value()) << writer.error().message;
    for (int i : {0, 2}) {
      ASSERT_TRUE(writer->WriteFrame(i, {}, MakeDepth(i), MakeConfidence(i))
                      .has_value());
    }
    ExpectError(writer->Finish(WriterFrames(3), {}),
                ErrorCode::kFailedPrecondition,
                {"depth/000001.png: never written"});
    EXPECT_FALSE(fs::exists(dir / "out"));
    // RGB or confidence for some frames only is also refused.
    ASSERT_TRUE(writer->WriteFrame(1, {}, MakeDepth(1), {}).has_value());
    ExpectError(writer->Finish(WriterFrames(3), {}),
                ErrorCode::kFailedPrecondition,
                {"confidence/000001.png: never written"});
    // More frames written than described.
    ExpectError(writer->Finish(WriterFrames(2), {}),
                ErrorCode::kFailedPrecondition,
                {"3 frames written but Finish() got 2"});
  }
  EXPECT_EQ(CountEntries(dir), 0u);
  fs::remove_all(dir);
}

TEST(CaptureWriter, RejectsBadInputsNamingThem) {
  const fs::path dir = TempDir("writerbad");
  CaptureWriter::Options bad_quality;
  bad_quality.jpeg_quality = 120;
  ExpectError(CaptureWriter::Create(dir / "out", WriterK(), bad_quality),
              ErrorCode::kInvalidArgument,
              {"CaptureWriter::Options::jpeg_quality = 120"});
  Intrinsics k = WriterK();
  k.fx = 0;
  ExpectError(CaptureWriter::Create(dir / "out", k, {}),
              ErrorCode::kInvalidArgument,
              {"fx, fy = 0, 701.0625"});

  auto writer = CaptureWriter::Create(dir / "out", WriterK(), {});
  ASSERT_TRUE(writer.has_value()) << writer.error().message;
  ExpectError(writer->WriteFrame(0, {}, cv::Mat(192, 256, CV_8UC1), {}),
              ErrorCode::kInvalidArgument,
              {"WriteFrame(0): depth must be CV_16UC1"});
  ExpectError(writer->WriteFrame(0, MakeRgb(0, 640, 480), MakeDepth(0), {}),
              ErrorCode::kInvalidArgument,
              {"rgb must be CV_8UC3 960x720"});
  cv::Mat c = MakeConfidence(0);
  c.at<uint8_t>(0, 0) = 9;
  ExpectError(writer->WriteFrame(0, {}, MakeDepth(0), c),
              ErrorCode::kInvalidArgument,
              {"confidence value 9"});
  ASSERT_TRUE(writer->WriteFrame(0, {}, MakeDepth(0), {}).has_value());
  ASSERT_TRUE(writer->WriteFrame(1, {}, MakeDepth(1), {}).has_value());
  std::vector<Frame> frames = WriterFrames(2);
  frames[1].index = 0;
  ExpectError(writer->Finish(frames, {}),
              ErrorCode::kInvalidArgument,
              {"frames[1].index = 0: must equal its position"});
  frames = WriterFrames(2);
  frames[1].timestamp_s = frames[0].timestamp_s;
  ExpectError(writer->Finish(frames, {}),
              ErrorCode::kInvalidArgument,
              {"frames[1].timestamp_s"});
  frames = WriterFrames(2);
  frames[0].world_T_camera.linear() *= 2;
  ExpectError(writer->Finish(frames, {}),
              ErrorCode::kInvalidArgument,
              {"frames[0].world_T_camera"});
  EXPECT_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace gist::capture
