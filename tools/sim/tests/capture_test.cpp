// Tests of calibration captures (capture.h): the triangle board in the renderer and the laser,
// the capture folder of scenes/calib_board.yaml (deterministic by seed; the true E, F of
// board.yaml on the scan; the true A, B, C, projected with the true calibration, on the image's
// edges), listed poses, and the `calibration:` section's errors.
#include "capture.h"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>

#include "laser.h"
#include "path.h"
#include "render.h"
#include "scene.h"
#include "strata/error.h"
#include "strata/formats/calibration_yaml.h"
#include "strata/formats/carmen.h"
#include "strata/formats/time_text.h"
#include "writer.h"
#include "yaml_json.h"

#ifdef STRATA_HAVE_DRIVERS
#include "dataset_driver.h"
#include "strata/messages.h"
#include "strata/testing.h"
#endif

#include "test_support.h"

namespace strata::sim {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const std::string kCalibBoard = std::string(STRATA_SOURCE_DIR) + "/scenes/calib_board.yaml";
constexpr double kDeg = M_PI / 180.0;

fs::path tempDir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() /
                     ("strata_capture_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  return p;
}

using strata::testing::readFile;

json readYaml(const fs::path& p) { return runtime::parseYaml(readFile(p)).value; }

Eigen::Vector3d vec3(const json& a) {
  return {a[0].get<double>(), a[1].get<double>(), a[2].get<double>()};
}

// A small capture scene: the paper's sensors at 160 x 120, a far wall, `calibration` appended.
std::string captureScene(const std::string& calibration, const std::string& robot_extra = "") {
  return "scene: small-capture\n"
         "seed: 4\n"
         "boxes:\n"
         "  - {name: far_wall, min: [6.0, -8.0, 0.0], max: [6.1, 8.0, 3.0]}\n"
         "robot:\n"
         "  laser: {height: 0.2, range_sigma: 0.0}\n"
         "  camera: {width: 320, height: 240, noise_sigma: 0.0}\n" +
         robot_extra + "calibration:\n" + calibration;
}

std::string errorOf(const std::string& text, const std::vector<std::string>& sets = {}) {
  try {
    parseScene(text, "scene.yaml", sets);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// Bilinear sample of a CV_32F image.
double sample(const cv::Mat& m, double u, double v) {
  const int u0 = static_cast<int>(std::floor(u)), v0 = static_cast<int>(std::floor(v));
  if (u0 < 0 || v0 < 0 || u0 + 1 >= m.cols || v0 + 1 >= m.rows) return 0.0;
  const double a = u - u0, b = v - v0;
  return (1 - a) * (1 - b) * m.at<float>(v0, u0) + a * (1 - b) * m.at<float>(v0, u0 + 1) +
         (1 - a) * b * m.at<float>(v0 + 1, u0) + a * b * m.at<float>(v0 + 1, u0 + 1);
}

// ---------------------------------------------------------------------------------------------
// The triangle primitive

Triangle facingTriangle(double x, double y_edge, double z0, double z1, double width) {
  Triangle t;
  t.a = {x, y_edge, z0};
  t.b = {x, y_edge, z1};
  t.c = {x, y_edge - width, 0.5 * (z0 + z1)};
  t.texture = Texture{Texture::Kind::kPlain, 0.04, 0.8, 230.0};
  return t;
}

TEST(SimTriangle, LaserRangesAreExact) {
  const Scene scene = parseScene(captureScene("  board: {base: 0.8, height: 0.8}\n"
                                              "  poses: [{distance: 2.0}]\n"),
                                 "s.yaml");
  const LaserSim laser(scene);
  // A vertical triangle across the laser plane at x = 2 (both sides hit), one above it (missed:
  // the wall at 6 m), and one behind the wall (the wall is nearer).
  const std::vector<Triangle> across = {facingTriangle(2.0, 0.5, 0.0, 0.8, 1.0)};
  EXPECT_NEAR(laser.cast(0, 0, 0.0, across), 2.0, 1e-12);
  EXPECT_NEAR(laser.cast(0, 0, std::atan2(0.2, 2.0), across), std::hypot(2.0, 0.2), 1e-12);
  EXPECT_NEAR(laser.cast(4.0, 0, M_PI, across), 2.0, 1e-12) << "seen from behind";
  EXPECT_NEAR(laser.cast(0, 0, 0.0, {facingTriangle(2.0, 0.5, 0.3, 0.8, 1.0)}), 6.0, 1e-12);
  EXPECT_NEAR(laser.cast(0, 0, 0.0, {facingTriangle(7.0, 0.5, 0.0, 0.8, 1.0)}), 6.0, 1e-12);
  // Past its slanted side: at z = 0.2 the triangle spans y from 0.5 down to 0.5 - 0.5 = 0.
  EXPECT_NEAR(laser.cast(0, 0, std::atan2(-0.01, 2.0), across),
              6.0 / std::cos(std::atan2(0.01, 2.0)), 1e-9);
  // A tilted board: the plane x = 2 + (z - 0.2) leaned back 45 deg meets the beam at x = 2.
  Triangle tilted;
  tilted.a = {1.8, 0.5, 0.0};
  tilted.b = {2.6, 0.5, 0.8};
  tilted.c = {2.2, -0.5, 0.4};
  EXPECT_NEAR(laser.cast(0, 0, 0.0, {tilted}), 2.0, 1e-12);
  // No triangles: the boxes' ranges, exactly.
  EXPECT_EQ(laser.cast(0, 0, 0.3, {}), laser.cast(0, 0, 0.3));
}

TEST(SimTriangle, RenderedWithExactDepthAndAntiAliasedEdges) {
  const Scene scene = parseScene(captureScene("  board: {base: 0.8, height: 0.8}\n"
                                              "  poses: [{distance: 2.0}]\n"),
                                 "s.yaml");
  const Renderer renderer(scene);
  const Eigen::Isometry3d cam = cameraPose(scene, {0, 0, 0}, false);
  const double fx = scene.camera.fx(), cx = scene.camera.cx();
  // A vertical edge at depth 2 that projects to u = 160.25: pixel 160 spans [159.5, 160.5], so
  // the triangle, right of the edge, covers a quarter of it (4 of 16 sub-sample columns).
  const double y_edge = -(160.25 - cx) * 2.0 / fx;
  const std::vector<Triangle> tri = {facingTriangle(2.0, y_edge, 0.1, 0.8, 0.6)};
  cv::Mat without, with, depth, depth_without, mask;
  renderer.render(cam, nullptr, without, &depth_without, nullptr);
  renderer.render(cam, nullptr, with, &depth, &mask, tri);
  const int v = 120;  // the edge's middle rows are at the camera's height
  EXPECT_NEAR(depth.at<float>(v, 170), 2.0, 1e-5);  // inside: exact depth
  EXPECT_EQ(with.at<std::uint8_t>(v, 170), 230);
  EXPECT_EQ(mask.at<std::uint8_t>(v, 170), 0);                                 // a plain board
  EXPECT_EQ(with.at<std::uint8_t>(v, 150), without.at<std::uint8_t>(v, 150));  // outside
  EXPECT_EQ(depth.at<float>(v, 150), depth_without.at<float>(v, 150));
  const double behind = without.at<std::uint8_t>(v, 160);
  EXPECT_NEAR(with.at<std::uint8_t>(v, 160), 0.25 * 230 + 0.75 * behind, 0.51 + 0.75 * 0.5);
  // The pixel's centre (160) is left of the edge: its depth is what lies behind.
  EXPECT_EQ(depth.at<float>(v, 160), depth_without.at<float>(v, 160));
  EXPECT_NEAR(depth.at<float>(v, 161), 2.0, 1e-5);
  // Nothing else changes where the triangle is not.
  EXPECT_EQ(cv::countNonZero(with(cv::Rect(0, 0, 100, 240)) != without(cv::Rect(0, 0, 100, 240))),
            0);
  // A textured board: noise fixed to the board, in the mask, the same seen from the right camera.
  std::vector<Triangle> textured = tri;
  textured[0].texture = Texture{Texture::Kind::kNoise, 0.05, 0.6, 150.0};
  textured[0].origin = textured[0].c;
  textured[0].seed = 77;
  cv::Mat noisy;
  renderer.render(cam, nullptr, noisy, nullptr, &mask, textured);
  EXPECT_EQ(mask.at<std::uint8_t>(v, 170), 255);
  cv::Scalar mean, stddev;
  cv::meanStdDev(noisy(cv::Rect(163, 110, 15, 20)), mean, stddev);  // inside it
  EXPECT_NEAR(mean[0], 150.0, 30.0);
  EXPECT_GT(stddev[0], 5.0);
}

TEST(SimTriangle, CameraMountTakesYawRollAndOffsets) {
  CameraConfig c;
  c.hfov = 60 * kDeg;
  c.pitch = 5 * kDeg;
  c.yaw = 10 * kDeg;
  c.roll = -3 * kDeg;
  c.ahead_of_laser = 0.05;
  c.left_of_laser = -0.02;
  const Eigen::Isometry3d t = laserToCamera(c);
  const Eigen::Matrix3d body = (Eigen::AngleAxisd(c.yaw, Eigen::Vector3d::UnitZ()) *
                                Eigen::AngleAxisd(c.pitch, Eigen::Vector3d::UnitY()) *
                                Eigen::AngleAxisd(c.roll, Eigen::Vector3d::UnitX()))
                                   .toRotationMatrix();
  EXPECT_TRUE(t.linear().col(2).isApprox(body.col(0), 1e-12));   // looks along the body's x
  EXPECT_TRUE(t.linear().col(0).isApprox(-body.col(1), 1e-12));  // image right = body right
  EXPECT_TRUE(t.linear().col(1).isApprox(-body.col(2), 1e-12));  // image down = body down
  EXPECT_NEAR(t.linear().col(2).z(), -std::sin(c.pitch), 1e-12);
  EXPECT_TRUE(t.translation().isApprox(Eigen::Vector3d(0.05, -0.02, 0.23), 1e-12));
  // Without yaw and roll it is the paper's mount, whatever the pitch.
  c.yaw = c.roll = 0;
  const Eigen::Isometry3d p = laserToCamera(c);
  EXPECT_TRUE(
      p.linear().col(2).isApprox(Eigen::Vector3d(std::cos(c.pitch), 0, -std::sin(c.pitch)), 1e-15));
}

// ---------------------------------------------------------------------------------------------
// The capture of scenes/calib_board.yaml

class SimCapture : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scene_ = new Scene(loadScene(kCalibBoard));
    dir_ = new fs::path(tempDir("board"));
    summary_ = writeDataset(*scene_, *dir_);
    board_ = new json(readYaml(*dir_ / "board.yaml"));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete board_;
    delete dir_;
    delete scene_;
  }
  static std::vector<formats::CarmenRecord> scans() {
    formats::CarmenReader::Options strict;
    strict.strict = true;
    formats::CarmenReader reader(*dir_ / "scan.clf", strict);
    std::vector<formats::CarmenRecord> out;
    formats::CarmenRecord r;
    while (reader.next(r)) {
      if (r.kind == formats::CarmenKind::kRobotLaser1) out.push_back(r);
    }
    return out;
  }
  static Scene* scene_;
  static fs::path* dir_;
  static json* board_;
  static WriteSummary summary_;
};
Scene* SimCapture::scene_ = nullptr;
fs::path* SimCapture::dir_ = nullptr;
json* SimCapture::board_ = nullptr;
WriteSummary SimCapture::summary_;

TEST_F(SimCapture, IsADatasetFolderWithTheTrueCalibration) {
  EXPECT_TRUE(scene_->calibration.present);
  EXPECT_EQ(summary_.frames, 20u);
  EXPECT_EQ(summary_.scans, 20u);
  for (const char* f :
       {"scan.clf", "calibration.yaml", "board.yaml", "trajectory.txt", "camera_trajectory.txt",
        "stereo/times.txt", "stereo/000019_left.png", "stereo/000019_right.png",
        "stereo/disparity/000019.png", "scene.yaml", ".strata-sim"}) {
    EXPECT_TRUE(fs::is_regular_file(*dir_ / f)) << f;
  }
  EXPECT_FALSE(fs::exists(*dir_ / "ground_truth.pgm"));
  EXPECT_FALSE(fs::exists(*dir_ / "stereo/000020_left.png"));
  // The images were rendered with exactly the calibration the folder states.
  const formats::Calibration cal = formats::loadCalibration(*dir_ / "calibration.yaml");
  EXPECT_TRUE(cal.stereo.laser_to_camera.isApprox(laserToCamera(scene_->camera), 1e-11));
  EXPECT_NEAR(cal.stereo.left.fx, scene_->camera.fx(), 1e-9);
  EXPECT_NEAR(cal.stereo.laser_height, 0.2, 1e-12);
  EXPECT_NEAR(cal.stereo.laser_to_camera.translation().z(), 0.23, 1e-12);
  // Frame i is pose i, 1 s apart; its scan carries the same stamp.
  std::istringstream times(readFile(*dir_ / "stereo/times.txt"));
  const auto laser = scans();
  ASSERT_EQ(laser.size(), 20u);
  const json& poses = (*board_)["poses"];
  ASSERT_EQ(poses.size(), 20u);
  std::string line;
  for (std::size_t i = 0; i < 20; ++i) {
    ASSERT_TRUE(std::getline(times, line));
    const Time t = formats::parseDecimalSeconds(line).value_or(-1);
    EXPECT_EQ(t, (Time{1000000000} + static_cast<Time>(i)) * kNanosPerSecond) << line;
    EXPECT_EQ(laser[i].stamp, t) << "scan " << i;
    EXPECT_EQ(poses[i]["stamp"].get<std::string>(), line);
    EXPECT_EQ(poses[i]["frame"].get<int>(), static_cast<int>(i));
    EXPECT_EQ(poses[i]["first_scan"].get<int>(), static_cast<int>(i));
    // The robot stands still at the origin.
    EXPECT_EQ(laser[i].robot_pose.x, 0.0);
    EXPECT_EQ(laser[i].robot_pose.theta, 0.0);
  }
  // The poses are spread as the scene asks.
  double dmin = 1e9, dmax = -1e9, ymin = 1e9, ymax = -1e9, tmin = 1e9, tmax = -1e9;
  for (const json& p : poses) {
    dmin = std::min(dmin, p["distance"].get<double>());
    dmax = std::max(dmax, p["distance"].get<double>());
    ymin = std::min(ymin, p["yaw"].get<double>());
    ymax = std::max(ymax, p["yaw"].get<double>());
    tmin = std::min(tmin, p["tilt"].get<double>());
    tmax = std::max(tmax, p["tilt"].get<double>());
  }
  EXPECT_GE(dmin, 1.0);
  EXPECT_LE(dmax, 3.0);
  EXPECT_GT(dmax - dmin, 1.0);
  EXPECT_GE(ymin, -35 * kDeg);
  EXPECT_LE(ymax, 35 * kDeg);
  EXPECT_GT(ymax - ymin, 30 * kDeg);
  EXPECT_GE(tmin, -25 * kDeg);
  EXPECT_LE(tmax, 25 * kDeg);
  EXPECT_GT(tmax - tmin, 20 * kDeg);
}

TEST_F(SimCapture, BoardYamlIsConsistent) {
  const json& b = (*board_)["board"];
  EXPECT_EQ(b["apex"], "up");
  EXPECT_DOUBLE_EQ(b["base"].get<double>(), 1.2);
  EXPECT_DOUBLE_EQ(b["height"].get<double>(), 0.35);
  const Eigen::Vector3d va = vec3(b["A"]), vb = vec3(b["B"]), vc = vec3(b["C"]);
  for (const json& p : (*board_)["poses"]) {
    Eigen::Matrix3d r;
    for (int k = 0; k < 9; ++k) r(k / 3, k % 3) = p["laser_to_board"]["rotation"][k].get<double>();
    const Eigen::Vector3d t = vec3(p["laser_to_board"]["translation"]);
    EXPECT_LT((r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-10);
    const Eigen::Vector3d a = vec3(p["A"]), bb = vec3(p["B"]), c = vec3(p["C"]);
    EXPECT_LT((r * va + t - a).norm(), 1e-9);
    EXPECT_LT((r * vb + t - bb).norm(), 1e-9);
    EXPECT_LT((r * vc + t - c).norm(), 1e-9);
    // E on AB and F on AC, in the laser plane, between the ends.
    const Eigen::Vector3d e = vec3(p["E"]), f = vec3(p["F"]);
    EXPECT_EQ(e.z(), 0.0);
    EXPECT_EQ(f.z(), 0.0);
    EXPECT_LT((e - a).cross(bb - a).norm() / (bb - a).norm(), 1e-9);
    EXPECT_LT((f - a).cross(c - a).norm() / (c - a).norm(), 1e-9);
    EXPECT_NEAR((e - a).norm() + (bb - e).norm(), (bb - a).norm(), 1e-9);
    EXPECT_NEAR((f - a).norm() + (c - f).norm(), (c - a).norm(), 1e-9);
    // The base 10 cm above the floor: B and C at z = 0.1 - 0.2 in the laser frame.
    EXPECT_NEAR(bb.z(), -0.1, 1e-12);
    EXPECT_NEAR(c.z(), -0.1, 1e-12);
  }
}

TEST_F(SimCapture, TrueCrossingsLieOnTheScan) {
  const auto laser = scans();
  const double sigma = scene_->laser.range_sigma;
  ASSERT_GT(sigma, 0.0);
  const double tolerance = 5 * sigma + 1e-4;  // noise, and the log's 0.1 mm
  const json& poses = (*board_)["poses"];
  int inside_total = 0;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const Eigen::Vector3d e = vec3(poses[i]["E"]), f = vec3(poses[i]["F"]);
    const formats::CarmenRecord& s = laser[i * scene_->calibration.scans_per_pose];
    const double start = s.config.start_angle, step = s.config.angular_resolution;
    const double be = std::atan2(e.y(), e.x()), bf = std::atan2(f.y(), f.x());
    const double lo = std::min(be, bf), hi = std::max(be, bf);
    // The true range along a bearing between E and F: where the beam meets the segment EF.
    auto onEF = [&](double a) {
      const Eigen::Vector2d d(std::cos(a), std::sin(a)), p = e.head<2>(), q = f.head<2>() - p;
      const double den = d.x() * q.y() - d.y() * q.x();
      return (p.x() * q.y() - p.y() * q.x()) / den;
    };
    int inside = 0, nearest_e = -1;
    for (std::size_t k = 0; k < s.ranges.size(); ++k) {
      const double a = start + k * step;
      if (!(a > lo && a < hi)) continue;
      ++inside;
      EXPECT_NEAR(s.ranges[k], onEF(a), tolerance) << "pose " << i << " beam " << k;
      if (nearest_e < 0 || std::abs(a - be) < std::abs(start + nearest_e * step - be)) {
        nearest_e = static_cast<int>(k);
      }
    }
    inside_total += inside;
    ASSERT_GE(inside, kMinBoardBeams) << "pose " << i;
    // The beam nearest E's bearing reads |E|, within the noise and how far that beam's own
    // point on the board is from E.
    const double a_e = start + nearest_e * step;
    EXPECT_NEAR(s.ranges[nearest_e], e.norm(), tolerance + std::abs(onEF(a_e) - e.norm()))
        << "pose " << i;
    EXPECT_LT(std::abs(onEF(a_e) - e.norm()), 0.05) << "pose " << i;
    // Just outside E and F the beams pass the board: a jump to the wall (6 m) or max range.
    const int out_e = be > bf ? nearest_e + 1 : nearest_e - 1;
    int nearest_f = static_cast<int>(std::lround((bf - start) / step));
    while (!(start + nearest_f * step > lo && start + nearest_f * step < hi)) {
      nearest_f += bf > be ? -1 : 1;
    }
    const int out_f = bf > be ? nearest_f + 1 : nearest_f - 1;
    EXPECT_GT(s.ranges[out_e], e.norm() + 2.0) << "pose " << i;
    EXPECT_GT(s.ranges[out_f], f.norm() + 2.0) << "pose " << i;
  }
  RecordProperty("board_beams", inside_total);
}

// For every pose of a capture folder: A, B, C projected with the folder's calibration.yaml (not
// the simulator's own projection) match board.yaml's image_* and lie inside the image; along
// each edge (15 % to 85 % of it) the gradient magnitude on the projected line is far above
// that on parallel lines 10 px to either side, and the gradient's centroid across the edge
// (over +-3 px) lies on the line. Returns the worst ratio and the worst mean offset (px).
std::pair<double, double> checkEdges(const fs::path& dir, const json& board) {
  const formats::Calibration cal = formats::loadCalibration(dir / "calibration.yaml");
  const Eigen::Isometry3d camera_to_laser = cal.stereo.laser_to_camera.inverse();
  const auto& k = cal.stereo.left;
  double worst_ratio = 1e9, worst_offset = 0.0;
  const json& poses = board["poses"];
  for (std::size_t i = 0; i < poses.size(); ++i) {
    char name[64];
    std::snprintf(name, sizeof name, "stereo/%06zu_left.png", i % 1000000);
    const cv::Mat img = cv::imread((dir / name).string(), cv::IMREAD_GRAYSCALE);
    EXPECT_FALSE(img.empty()) << name;
    if (img.empty()) continue;
    cv::Mat gx, gy, mag;
    cv::Sobel(img, gx, CV_32F, 1, 0, 3);
    cv::Sobel(img, gy, CV_32F, 0, 1, 3);
    cv::magnitude(gx, gy, mag);
    Eigen::Vector2d px[3];
    const char* corner[3] = {"A", "B", "C"};
    for (int c = 0; c < 3; ++c) {
      const Eigen::Vector3d q = camera_to_laser * vec3(poses[i][corner[c]]);
      EXPECT_GT(q.z(), 0.0);
      px[c] = {k.cx + k.fx * q.x() / q.z(), k.cy + k.fy * q.y() / q.z()};
      const json& written = poses[i][std::string("image_") + corner[c]];
      EXPECT_NEAR(px[c].x(), written[0].get<double>(), 1e-6);
      EXPECT_NEAR(px[c].y(), written[1].get<double>(), 1e-6);
      EXPECT_GE(px[c].x(), 2.0);
      EXPECT_LE(px[c].x(), img.cols - 3.0);
      EXPECT_GE(px[c].y(), 2.0);
      EXPECT_LE(px[c].y(), img.rows - 3.0);
    }
    const int edges[3][2] = {{0, 1}, {0, 2}, {1, 2}};  // AB, AC (the slanted sides), BC
    for (const auto& ed : edges) {
      const std::string edge = std::string(corner[ed[0]]) + corner[ed[1]];
      const Eigen::Vector2d p = px[ed[0]], q = px[ed[1]];
      const double len = (q - p).norm();
      EXPECT_GT(len, 40.0) << "pose " << i << " edge " << edge;
      const Eigen::Vector2d dir = (q - p) / len, normal(-dir.y(), dir.x());
      double on = 0, off_a = 0, off_b = 0, offset = 0;
      int n = 0;
      for (double s = 0.15 * len; s <= 0.85 * len; s += 1.0, ++n) {
        const Eigen::Vector2d x = p + s * dir;
        on += sample(mag, x.x(), x.y());
        off_a += sample(mag, x.x() + 10 * normal.x(), x.y() + 10 * normal.y());
        off_b += sample(mag, x.x() - 10 * normal.x(), x.y() - 10 * normal.y());
        double w = 0, wd = 0;
        for (double d = -3.0; d <= 3.0; d += 0.25) {
          const double m = sample(mag, x.x() + d * normal.x(), x.y() + d * normal.y());
          w += m;
          wd += m * d;
        }
        offset += wd / w;
      }
      on /= n;
      offset /= n;
      const double ratio = on / std::max(1.0, std::max(off_a, off_b) / n);
      worst_ratio = std::min(worst_ratio, ratio);
      worst_offset = std::max(worst_offset, std::abs(offset));
      EXPECT_GT(ratio, 10.0) << "pose " << i << " edge " << edge;
      EXPECT_GT(on, 200.0) << "pose " << i << " edge " << edge;
      EXPECT_LT(std::abs(offset), 0.15) << "pose " << i << " edge " << edge;
    }
  }
  return {worst_ratio, worst_offset};
}

TEST_F(SimCapture, TrueCornersLieOnTheImageEdges) {
  const auto [ratio, offset] = checkEdges(*dir_, *board_);
  std::printf("edges: gradient on / 10 px off >= %.1f, mean edge offset <= %.3f px\n", ratio,
              offset);
  RecordProperty("worst_gradient_ratio", std::to_string(ratio));
  RecordProperty("worst_edge_offset_px", std::to_string(offset));
}

TEST(SimCaptureScene, AnotherMountIsTheStatedCalibration) {
  // A camera off the nominal mount (what a calibration is for): the images follow the stated,
  // true extrinsics, not the nominal ones.
  const Scene scene = loadScene(
      kCalibBoard, {"calibration.poses.count=4", "robot.camera.yaw_deg=2",
                    "robot.camera.roll_deg=-1.5", "robot.camera.pitch_deg=3",
                    "robot.camera.ahead_of_laser=0.04", "robot.camera.left_of_laser=-0.03"});
  const fs::path dir = tempDir("mount");
  writeDataset(scene, dir);
  const formats::Calibration cal = formats::loadCalibration(dir / "calibration.yaml");
  EXPECT_TRUE(cal.stereo.laser_to_camera.isApprox(laserToCamera(scene.camera), 1e-11));
  EXPECT_TRUE(
      cal.stereo.laser_to_camera.translation().isApprox(Eigen::Vector3d(0.04, -0.03, 0.23), 1e-12));
  const Eigen::Vector3d axis = cal.stereo.laser_to_camera.linear().col(2);
  EXPECT_NEAR(std::atan2(axis.y(), axis.x()), 2 * kDeg, 1e-9);
  const json board = readYaml(dir / "board.yaml");
  EXPECT_EQ(board["poses"].size(), 4u);
  checkEdges(dir, board);
  fs::remove_all(dir);
}

TEST_F(SimCapture, SameSeedSameBytesAnotherSeedDiffers) {
  const fs::path again = tempDir("again");
  WriteOptions one_thread;
  one_thread.threads = 1;
  writeDataset(*scene_, again, one_thread);
  const std::size_t files = strata::testing::expectSameTree(*dir_, again);
  EXPECT_EQ(files, 8 + 3 * 20u);  // 7 files, times.txt, 20 frames of 3 images
  Scene other = *scene_;
  other.seed = 16;
  writeDataset(other, again);
  EXPECT_NE(readFile(*dir_ / "board.yaml"), readFile(again / "board.yaml"));
  EXPECT_NE(readFile(*dir_ / "scan.clf"), readFile(again / "scan.clf"));
  EXPECT_NE(readFile(*dir_ / "stereo/000003_left.png"), readFile(again / "stereo/000003_left.png"));
  fs::remove_all(again);
}

#ifdef STRATA_HAVE_DRIVERS
TEST_F(SimCapture, DriverDatasetPlaysIt) {
  using drivers::DatasetDriver;
  auto runner = strata::testing::StageRunner::of<DatasetDriver>(
      {{"path", dir_->string()}, {"laser", "auto"}, {"stereo", true}, {"strict", true}});
  runner.produceAll();
  runner.finish();
  EXPECT_EQ(runner.log().find("[warning]"), std::string::npos) << runner.log();
  const auto scans = runner.outputs(DatasetDriver::kScan);
  const auto frames = runner.outputs(DatasetDriver::kStereo);
  ASSERT_EQ(scans.size(), 20u);
  ASSERT_EQ(frames.size(), 20u);
  for (std::size_t i = 0; i < 20; ++i) {
    EXPECT_EQ(scans[i]->header.stamp, frames[i]->header.stamp) << i;
  }
  EXPECT_TRUE(frames[0]->calibration.laser_to_camera.isApprox(laserToCamera(scene_->camera), 1e-9));
}
#endif

// ---------------------------------------------------------------------------------------------
// Listed poses, more scans per pose, apex down

TEST(SimCaptureScene, ListedPosesAreRenderedAsWritten) {
  const Scene scene = parseScene(captureScene("  board: {apex: down, base: 0.6, height: 0.5, "
                                              "elevation: 0.1}\n"
                                              "  poses:\n"
                                              "    - {distance: 2.0}\n"
                                              "    - {distance: 2.5, lateral: 0.3, yaw_deg: 20, "
                                              "tilt_deg: -10, elevation: 0.05}\n"
                                              "  interval: 0.5\n"
                                              "  scans_per_pose: 3\n"),
                                 "s.yaml");
  ASSERT_EQ(scene.calibration.poses.size(), 2u);
  EXPECT_EQ(scene.calibration.poses[1].line, 12);
  const fs::path dir = tempDir("listed");
  const WriteSummary summary = writeDataset(scene, dir);
  EXPECT_EQ(summary.frames, 2u);
  EXPECT_EQ(summary.scans, 6u);
  const json board = readYaml(dir / "board.yaml");
  EXPECT_EQ(board["board"]["apex"], "down");
  EXPECT_EQ(board["scans_per_pose"], 3);
  EXPECT_TRUE(vec3(board["board"]["A"]).isZero());  // apex down: the origin is the apex
  const json& p = board["poses"];
  ASSERT_EQ(p.size(), 2u);
  EXPECT_DOUBLE_EQ(p[1]["distance"].get<double>(), 2.5);
  EXPECT_NEAR(p[1]["yaw"].get<double>(), 20 * kDeg, 1e-12);
  EXPECT_NEAR(p[1]["tilt"].get<double>(), -10 * kDeg, 1e-12);
  EXPECT_DOUBLE_EQ(p[0]["elevation"].get<double>(), 0.1);  // the board's, by default
  // Pose 0, square on at 2 m, the apex 0.1 m above the floor: the laser (0.2) cuts the sides
  // 0.1 m up a 0.5 m triangle whose base is 0.6 m wide: E, F at y = +-0.06.
  EXPECT_TRUE(vec3(p[0]["E"]).isApprox(Eigen::Vector3d(2.0, 0.06, 0.0), 1e-12));
  EXPECT_TRUE(vec3(p[0]["F"]).isApprox(Eigen::Vector3d(2.0, -0.06, 0.0), 1e-12));
  EXPECT_TRUE(vec3(p[0]["A"]).isApprox(Eigen::Vector3d(2.0, 0.0, -0.1), 1e-12));
  EXPECT_EQ(p[1]["first_scan"], 3);
  // Scans 0-2 belong to pose 0 at 0, 0.1 and 0.2 s; 3-5 to pose 1 from 0.5 s; exact ranges.
  formats::CarmenReader reader(dir / "scan.clf");
  formats::CarmenRecord r;
  std::vector<formats::CarmenRecord> scans;
  while (reader.next(r)) {
    if (r.kind == formats::CarmenKind::kRobotLaser1) scans.push_back(r);
  }
  ASSERT_EQ(scans.size(), 6u);
  const Time t0 = Time{1000000000} * kNanosPerSecond;
  const Time expected[6] = {0, 100000000, 200000000, 500000000, 600000000, 700000000};
  for (int k = 0; k < 6; ++k) EXPECT_EQ(scans[k].stamp - t0, expected[k]) << k;
  const std::size_t ahead = 270;  // 135 deg / 0.5 deg: straight ahead
  EXPECT_NEAR(scans[0].ranges[ahead], 2.0, 1e-4);
  EXPECT_EQ(scans[0].ranges, scans[2].ranges);  // no range noise in this scene
  EXPECT_EQ(readFile(dir / "stereo/times.txt"), "1000000000.000000000\n1000000000.500000000\n");
  fs::remove_all(dir);
}

// ---------------------------------------------------------------------------------------------
// Errors

const std::string kBoard = "  board: {base: 0.8, height: 0.8}\n";

TEST(SimCaptureScene, BadSectionsAreRefusedWhereWritten) {
  // An unknown key, at its line and column.
  std::string e =
      errorOf(captureScene("  board: {base: 0.8, height: 0.8, colour: white}\n"
                           "  poses: [{distance: 2.0}]\n"));
  EXPECT_EQ(e.rfind("scene.yaml:9:35: calibration.board: unknown key \"colour\"", 0), 0u) << e;
  e = errorOf(captureScene(kBoard + "  poses: {count: 3, distance: [1, 2], yaw: [0, 1]}\n"));
  EXPECT_EQ(e.rfind("scene.yaml:10:39: calibration.poses: unknown key \"yaw\"; did you mean", 0),
            0u)
      << e;
  e = errorOf(captureScene(kBoard + "  poses: [{distance: 2.0, tilt: 3}]\n"));
  EXPECT_NE(e.find("scene.yaml:10:27: calibration.poses[0]: unknown key \"tilt\""),
            std::string::npos)
      << e;
  // A pose the laser plane misses: the board raised above it.
  e = errorOf(captureScene(kBoard + "  poses:\n    - {distance: 2.0}\n"
                                    "    - {distance: 2.0, elevation: 0.3}\n"));
  EXPECT_EQ(e.rfind("scene.yaml:12:7: calibration.poses[1]: the laser plane (0.2 m above the "
                    "floor) misses the board's side AB, which runs from 0.3 to 1.1 m",
                    0),
            0u)
      << e;
  EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  // Too near: the apex above the image.
  e = errorOf(captureScene(kBoard + "  poses: [{distance: 0.6}]\n"));
  EXPECT_NE(e.find("scene.yaml:10:11: calibration.poses[0]: corner A falls outside the left "
                   "image"),
            std::string::npos)
      << e;
  // Turned edge-on to the laser: too few beams between E and F (or none).
  e = errorOf(captureScene(kBoard + "  poses: [{distance: 2.0, yaw_deg: 89}]\n"));
  EXPECT_NE(e.find("calibration.poses[0]: only "), std::string::npos) << e;
  // Random poses that can never be valid, at the poses' line.
  e = errorOf(captureScene(kBoard + "  poses: {count: 2, distance: [0.3, 0.5]}\n"));
  EXPECT_EQ(
      e.rfind("scene.yaml:10:3: calibration.poses: no valid board pose in 1000 random draws", 0),
      0u)
      << e;
  // A range backwards, a poses value of the wrong kind, a missing key.
  e = errorOf(captureScene(kBoard + "  poses: {count: 2, distance: [3, 1]}\n"));
  EXPECT_NE(e.find("scene.yaml:10:35: calibration.poses.distance: the range [3, 1] runs backwards"),
            std::string::npos)
      << e;
  e = errorOf(captureScene(kBoard + "  poses: 5\n"));
  EXPECT_NE(e.find("calibration.poses: expected array or object, got integer 5"), std::string::npos)
      << e;
  e = errorOf(captureScene(kBoard + "  poses: {distance: [1, 3]}\n"));
  EXPECT_NE(e.find("calibration.poses: missing required key \"count\""), std::string::npos) << e;
  e = errorOf(captureScene(kBoard + "  poses: []\n"));
  EXPECT_NE(e.find("calibration.poses: must have at least 1 item"), std::string::npos) << e;
  e = errorOf(captureScene(kBoard + "  poses: [{distance: 2.0}]\n  scans_per_pose: 20\n"));
  EXPECT_NE(e.find("scene.yaml:11:3: calibration: 20 scans at 10 Hz take longer than the "
                   "interval of 1 s"),
            std::string::npos)
      << e;
  // A drive still needs its path; a capture does not.
  e = errorOf("scene: x\nboxes: [{name: w, min: [0, 0, 0], max: [1, 1, 1]}]\nrobot: {}\n");
  EXPECT_EQ(e.rfind("scene.yaml:3:1: robot: missing required key \"path\"", 0), 0u) << e;
  EXPECT_EQ(errorOf(captureScene(kBoard + "  poses: [{distance: 2.0}]\n")), "");
  // A flag's problem names the flag.
  e = errorOf(captureScene(kBoard + "  poses: [{distance: 2.0}]\n"),
              {"calibration.poses=[{distance: 2.0, elevation: 0.5}]"});
  EXPECT_EQ(e.rfind("--set calibration.poses=[{distance: 2.0, elevation: 0.5}]: "
                    "calibration.poses[0]: the laser plane",
                    0),
            0u)
      << e;
}

TEST(SimCaptureScene, SetVariesTheCapture) {
  const Scene s = loadScene(kCalibBoard, {"calibration.poses.count=3", "robot.camera.yaw_deg=2"});
  EXPECT_EQ(s.calibration.count, 3);
  EXPECT_EQ(capturePoses(s).size(), 3u);
  EXPECT_NEAR(s.camera.yaw, 2 * kDeg, 1e-15);
  // The same seed draws the same poses; another seed others.
  const auto a = capturePoses(s), b = capturePoses(s);
  EXPECT_EQ(a[2].distance, b[2].distance);
  Scene t = s;
  t.seed = 99;
  EXPECT_NE(capturePoses(t)[0].distance, a[0].distance);
  for (const BoardPose& p : capturePoses(t)) EXPECT_EQ(placementProblem(t, p), "");
}

int runCommand(const std::string& cmd, std::string* err) {
  const fs::path log = tempDir("stderr");
  const int rc = std::system((cmd + " 2>" + log.string()).c_str());
  *err = readFile(log);
  fs::remove(log);
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

TEST(SimCaptureScene, CommandRefusesABadSectionWithExitTwo) {
  const fs::path dir = tempDir("cmd");
  fs::create_directories(dir);
  {
    std::ofstream(dir / "bad.yaml")
        << captureScene(kBoard + "  poses: [{distance: 2.0, elevation: 0.4}]\n");
  }
  std::string err;
  EXPECT_EQ(runCommand(std::string(STRATA_BINARY) + " sim " + (dir / "bad.yaml").string() + " " +
                           (dir / "out").string(),
                       &err),
            2);
  EXPECT_NE(err.find("bad.yaml:10:11: calibration.poses[0]: the laser plane"), std::string::npos)
      << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  EXPECT_FALSE(fs::exists(dir / "out"));
  { std::ofstream(dir / "typo.yaml") << captureScene("  bord: {base: 0.8, height: 0.8}\n"); }
  EXPECT_EQ(runCommand(std::string(STRATA_BINARY) + " sim " + (dir / "typo.yaml").string() + " " +
                           (dir / "out").string(),
                       &err),
            2);
  // The first problem in file order, the others counted.
  EXPECT_NE(err.find("typo.yaml:8:1: calibration: missing required key \"board\" (and 2 more "
                     "problems)"),
            std::string::npos)
      << err;
  // A good capture, on the command line.
  {
    std::ofstream(dir / "good.yaml")
        << captureScene(kBoard + "  poses: [{distance: 2.0}, {distance: 2.5}]\n");
  }
  EXPECT_EQ(runCommand(std::string(STRATA_BINARY) + " sim " + (dir / "good.yaml").string() + " " +
                           (dir / "out").string(),
                       &err),
            0)
      << err;
  EXPECT_NE(err.find("capture of 2 board poses, 2 scans, 2 stereo frames"), std::string::npos)
      << err;
  EXPECT_TRUE(fs::exists(dir / "out/board.yaml"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace strata::sim
