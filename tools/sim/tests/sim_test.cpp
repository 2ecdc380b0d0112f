// Tests of the simulator: laser ranges against hand-computed distances, stereo images that
// OpenCV's block matcher reads correctly, determinism, scene-file errors, ground truth (the grid
// and the OctoMap tree), the camera trajectory, and the CARMEN log read back with the formats
// library's reader (and the dataset with driver.dataset).
#include <gtest/gtest.h>
#include <octomap/OcTree.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>

#include "laser.h"
#include "path.h"
#include "render.h"
#include "scene.h"
#include "strata/error.h"
#include "strata/formats/carmen.h"
#include "writer.h"

#ifdef STRATA_HAVE_DRIVERS
#include "dataset_driver.h"
#include "strata/messages.h"
#include "strata/testing.h"
#endif

#include "test_support.h"

namespace strata::sim {
namespace {

namespace fs = std::filesystem;

const std::string kPaperRoom = std::string(STRATA_SOURCE_DIR) + "/scenes/paper_room.yaml";

// A small room: robot at the origin region, one wall, one leg, one table top.
std::string smallScene(const std::string& extra_boxes = "", const std::string& robot_extra = "") {
  return "scene: small\n"
         "seed: 3\n"
         "boxes:\n"
         "  - {name: wall, min: [5.0, -10.0, 0.0], max: [5.1, 10.0, 2.0]}\n"
         "  - {name: leg, min: [2.0, 1.0, 0.0], max: [2.05, 1.05, 0.7]}\n"
         "  - {name: top, min: [1.0, -2.0, 0.7], max: [3.0, -1.0, 0.74]}\n" +
         extra_boxes +
         "robot:\n"
         "  laser: {height: 0.2, fov_deg: 270, step_deg: 0.5, max_range: 50.0, range_sigma: 0.0}\n"
         "  camera: {width: 160, height: 120, rate_hz: 1}\n" +
         robot_extra + "  path: {waypoints: [[0.0, 0.0], [3.5, 0.0]], speed: 0.5}\n";
}

fs::path tempDir(const std::string& name) {
  const fs::path p =
      fs::temp_directory_path() / ("strata_sim_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  return p;
}

using strata::testing::readFile;

std::string errorOf(const std::string& text) {
  try {
    parseScene(text, "scene.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// ---------------------------------------------------------------------------------------------
// Laser

TEST(SimLaser, ZeroNoiseRangesEqualAnalyticDistances) {
  const Scene scene = parseScene(smallScene(), "small.yaml");
  const LaserSim laser(scene);
  // Straight ahead: the wall's near face at x = 5.
  EXPECT_NEAR(laser.cast(0, 0, 0.0), 5.0, 1e-3);
  // At the leg's near face x = 2, through its middle y = 1.025: 2 / cos(a).
  const double a_leg = std::atan2(1.025, 2.0);
  EXPECT_NEAR(laser.cast(0, 0, a_leg), std::hypot(2.0, 1.025), 1e-3);
  // 60 deg right: passes under the table top (0.70 m) and reaches the wall at 5 / cos 60 = 10.
  EXPECT_NEAR(laser.cast(0, 0, -M_PI / 3), 10.0, 1e-3);
  // Backwards: nothing there, a max-range reading.
  EXPECT_EQ(laser.cast(0, 0, M_PI), 50.0);
  // From another place: towards the leg's lower face y = 1 from (2.025, 0).
  EXPECT_NEAR(laser.cast(2.025, 0, M_PI / 2), 1.0, 1e-3);

  // The whole scan at a rotated pose: beam i at theta - 135 deg + i * 0.5 deg.
  const Pose2d pose{0.5, -0.5, 0.3};
  Gaussian g(1);
  const auto ranges = laser.scan(pose, &g);
  ASSERT_EQ(ranges.size(), 541u);
  for (int i = 0; i < 541; ++i) {
    const double a = pose.theta - 135.0 * M_PI / 180 + i * 0.5 * M_PI / 180;
    // The wall alone, analytically, where the beam points at it and not at the leg.
    const double c = std::cos(a);
    if (c > 0.2) {
      const double r_wall = (5.0 - pose.x) / c;
      const double y_hit = pose.y + r_wall * std::sin(a);
      const double to_leg = std::atan2(1.025 - pose.y, 2.0 - pose.x);
      if (std::abs(y_hit) < 10 && std::abs(normalizeAngle(a - to_leg)) > 0.1) {
        EXPECT_NEAR(ranges[i], r_wall, 1e-3) << "beam " << i;
      }
    } else if (c < -0.2) {
      EXPECT_EQ(ranges[i], 50.0f) << "beam " << i;
    }
  }
}

TEST(SimLaser, NoiseHasTheGivenSigma) {
  Scene scene = parseScene(smallScene(), "small.yaml");
  scene.laser.range_sigma = 0.01;
  const LaserSim laser(scene);
  Gaussian g(5);
  double sum = 0, sum2 = 0;
  const int n = 200;
  for (int k = 0; k < n; ++k) {
    const auto r = laser.scan({0, 0, 0}, &g);
    const double e = r[270] - 5.0;  // beam 270 points straight ahead
    sum += e;
    sum2 += e * e;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.003);
  EXPECT_NEAR(std::sqrt(sum2 / n), 0.01, 0.002);
}

// ---------------------------------------------------------------------------------------------
// Stereo

// Fraction of textured pixels with a block-matching disparity that is within 1 px of the truth.
double bmAgreement(const Scene& scene, const Pose2d& pose, int* counted) {
  const Renderer renderer(scene);
  cv::Mat left, right, depth, mask;
  Gaussian nl(11), nr(12);
  renderer.render(cameraPose(scene, pose, false), &nl, left, &depth, &mask);
  renderer.render(cameraPose(scene, pose, true), &nr, right, nullptr, nullptr);
  const cv::Mat truth = renderer.disparity(depth);
  auto bm = cv::StereoBM::create(128, 15);
  cv::Mat disp16;
  bm->compute(left, right, disp16);
  int total = 0, good = 0;
  for (int v = 0; v < disp16.rows; ++v) {
    for (int u = 0; u < disp16.cols; ++u) {
      const short d = disp16.at<short>(v, u);
      if (d < 0 || mask.at<std::uint8_t>(v, u) == 0) continue;  // BM gave no value
      ++total;
      good += std::abs(d / 16.0 - truth.at<float>(v, u)) <= 1.0;
    }
  }
  *counted = total;
  return total > 0 ? static_cast<double>(good) / total : 0.0;
}

TEST(SimStereo, BlockMatchingAgreesWithTrueDisparity) {
  const Scene scene = loadScene(kPaperRoom);
  const Trajectory traj(scene.path);
  // Views along the loop: a table ahead on the left, a corner turn, the far wall.
  for (double t : {4.0, 12.0, 23.0, 45.0, 70.0}) {
    const Pose2d pose = traj.at(t);
    int counted = 0;
    const double agree = bmAgreement(scene, pose, &counted);
    std::printf(
        "StereoBM(128, 15) at t = %.0f s (%.2f, %.2f, %.0f deg): %.1f %% of %d pixels "
        "within 1 px\n",
        t, pose.x, pose.y, pose.theta * 180 / M_PI, 100 * agree, counted);
    RecordProperty("agreement_t" + std::to_string(static_cast<int>(t)),
                   std::to_string(100 * agree));
    EXPECT_GT(counted, 640 * 480 / 4) << "BM found too few disparities at t = " << t;
    EXPECT_GE(agree, 0.80) << "at t = " << t;
  }
}

TEST(SimStereo, DepthIsExactOnAKnownWall) {
  // Camera at (0, 0), facing the wall at x = 5: depth along the optical axis is 5 everywhere
  // on the wall, and disparity fx * b / 5.
  Scene scene = parseScene(smallScene(), "small.yaml");
  const Renderer renderer(scene);
  cv::Mat grey, depth;
  renderer.render(cameraPose(scene, {0, 0, 0}, false), nullptr, grey, &depth, nullptr);
  const float z = depth.at<float>(60, 80);  // the centre pixel looks straight at the wall
  EXPECT_NEAR(z, 5.0, 1e-5);
  const cv::Mat d = renderer.disparity(depth);
  EXPECT_NEAR(d.at<float>(60, 80), scene.camera.fx() * 0.12 / 5.0, 1e-4);
}

TEST(SimStereo, CalibrationMatchesTheCameraPose) {
  Scene scene = parseScene(smallScene(), "small.yaml");
  scene.camera.pitch = 10 * M_PI / 180;
  const Eigen::Isometry3d t = laserToCamera(scene.camera);
  // The optical axis points forward and 10 deg down; x points to the robot's right.
  const Eigen::Vector3d z = t.linear().col(2), x = t.linear().col(0);
  EXPECT_NEAR(z.x(), std::cos(10 * M_PI / 180), 1e-12);
  EXPECT_NEAR(z.z(), -std::sin(10 * M_PI / 180), 1e-12);
  EXPECT_NEAR(x.y(), -1.0, 1e-12);
  EXPECT_NEAR(t.linear().determinant(), 1.0, 1e-12);
  // The right camera is baseline along the left's x: to the robot's right (-y).
  const auto l = cameraPose(scene, {1, 2, 0}, false), r = cameraPose(scene, {1, 2, 0}, true);
  EXPECT_NEAR((r.translation() - l.translation()).y(), -0.12, 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Scene files

TEST(SimSceneFile, PaperRoomLoadsAndEveryTableIsSeen) {
  const Scene scene = loadScene(kPaperRoom);
  EXPECT_EQ(scene.name, "paper-room");
  EXPECT_EQ(scene.seed, 7u);
  EXPECT_EQ(scene.laser.beams(), 541);
  const auto b = scene.bounds();
  EXPECT_DOUBLE_EQ(b[2] - b[0], 8.4);
  EXPECT_DOUBLE_EQ(b[3] - b[1], 8.4);
  int tops = 0;
  for (const Box& box : scene.boxes) {
    if (box.name.find("_top") != std::string::npos) {
      ++tops;
      EXPECT_GT(box.min.z(), scene.laser.height) << box.name;
    }
    if (box.name.find("_leg") != std::string::npos) {
      EXPECT_LE(box.min.z(), scene.laser.height) << box.name;
      EXPECT_GE(box.max.z(), scene.laser.height) << box.name;
    }
  }
  EXPECT_EQ(tops, 4);
  const auto unseen = unseenBoxes(scene, 4.0);
  for (const auto& u : unseen) ADD_FAILURE() << u;
}

TEST(SimSceneFile, ATableTheCameraNeverSeesIsReported) {
  // Behind the robot's start, and the robot only drives away from it.
  const Scene scene = parseScene(
      smallScene("  - {name: behind, min: [-3.0, -0.5, 0.7], max: [-2.0, 0.5, 0.74]}\n"), "s.yaml");
  const auto unseen = unseenBoxes(scene);
  ASSERT_EQ(unseen.size(), 1u);
  EXPECT_NE(unseen[0].find("box 'behind' (line 7)"), std::string::npos) << unseen[0];
  // The table top ahead-right of the path is seen.
  EXPECT_EQ(unseenBoxes(parseScene(smallScene(), "s.yaml")).size(), 0u);
}

TEST(SimSceneFile, UnknownKeyNamesTheKeyAndLine) {
  const std::string e = errorOf(smallScene("", "  speeed: 3\n"));
  EXPECT_NE(e.find("scene.yaml:10:"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown key \"speeed\""), std::string::npos) << e;
  EXPECT_EQ(e.find('\n'), std::string::npos) << "one line: " << e;
}

TEST(SimSceneFile, InvertedBoxNamesTheBoxAndLine) {
  const std::string e =
      errorOf(smallScene("  - {name: upside, min: [4.0, 4.0, 1.0], max: [4.5, 4.5, 0.5]}\n"));
  EXPECT_NE(e.find("scene.yaml:7:"), std::string::npos) << e;
  EXPECT_NE(e.find("box 'upside' is inverted"), std::string::npos) << e;
  EXPECT_NE(e.find("min.z 1"), std::string::npos) << e;
}

TEST(SimSceneFile, NegativeRateNamesTheKeyAndLine) {
  std::string text = smallScene();
  text.replace(text.find("rate_hz: 1"), 10, "rate_hz: -2");
  const std::string e = errorOf(text);
  EXPECT_NE(e.find("scene.yaml:9:"), std::string::npos) << e;
  EXPECT_NE(e.find("robot.camera.rate_hz: must be > 0"), std::string::npos) << e;
}

TEST(SimSceneFile, CollidingPathNamesTheBox) {
  // A crate on the path at x = 3: the robot (radius 0.2) must stop short of it.
  const std::string e =
      errorOf(smallScene("  - {name: crate, min: [3.0, -0.3, 0.0], max: [3.4, 0.3, 0.4]}\n"));
  EXPECT_NE(e.find("scene.yaml:11:"), std::string::npos) << e;
  EXPECT_NE(e.find("runs into box 'crate' (line 7)"), std::string::npos) << e;
  // Passing closer than the radius counts; a table top above the robot does not.
  EXPECT_NE(errorOf(smallScene("  - {name: near, min: [1.0, 0.15, 0.0], max: [1.1, 0.5, 0.4]}\n"))
                .find("box 'near'"),
            std::string::npos);
  EXPECT_EQ(errorOf(smallScene("  - {name: high, min: [1.0, -0.5, 0.7], max: [2.0, 0.5, 0.74]}\n")),
            "");
}

TEST(SimSceneFile, OtherMistakes) {
  EXPECT_NE(errorOf("scene: x\nboxes: []\nrobot: {path: {waypoints: [[0, 0], [1, 0]]}}\n")
                .find("scene.yaml:2:1: boxes: must have at least 1 item"),
            std::string::npos);
  EXPECT_NE(errorOf("scene: [\n").find("YAML syntax error"), std::string::npos);
  EXPECT_NE(
      errorOf(smallScene("  - {name: wall, min: [0, 0, 0], max: [1, 1, 1]}\n")).find("used twice"),
      std::string::npos);
  EXPECT_THROW(loadScene("/nonexistent/scene.yaml"), InputError);
}

// ---------------------------------------------------------------------------------------------
// --set overrides

std::string errorOf(const std::string& text, const std::vector<std::string>& sets) {
  try {
    parseScene(text, "scene.yaml", sets);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(SimSceneOverride, ChangesTheParsedValues) {
  // The Hokuyo UTM-30LX geometry on the paper room: 1081 beams over 270 deg, 40 Hz, 30 m.
  const Scene s = loadScene(kPaperRoom, {"robot.laser.step_deg=0.25", "robot.laser.rate_hz=40",
                                         "robot.laser.max_range=30"});
  EXPECT_NEAR(s.laser.step, 0.25 * M_PI / 180.0, 1e-12);
  EXPECT_EQ(s.laser.beams(), 1081);
  EXPECT_DOUBLE_EQ(s.laser.rate_hz, 40.0);
  EXPECT_DOUBLE_EQ(s.laser.max_range, 30.0);
  EXPECT_DOUBLE_EQ(s.camera.rate_hz, 4.0);  // the rest is the file's
  EXPECT_EQ(s.seed, 7u);

  // A key the file leaves out is added, missing mappings on the way too; later flags win.
  const Scene t = parseScene(smallScene(), "s.yaml",
                             {"robot.laser.rate_hz=25", "ceiling.height=3", "seed=5", "seed=6"});
  EXPECT_DOUBLE_EQ(t.laser.rate_hz, 25.0);
  EXPECT_TRUE(t.ceiling.present);
  EXPECT_DOUBLE_EQ(t.ceiling.height, 3.0);
  EXPECT_EQ(t.seed, 6u);
  // Values are YAML: a list replaces a list.
  const Scene u = parseScene(smallScene(), "s.yaml", {"robot.path.waypoints=[[0, 0], [2, 0]]"});
  ASSERT_EQ(u.path.waypoints.size(), 2u);
  EXPECT_DOUBLE_EQ(u.path.waypoints[1].x(), 2.0);
}

TEST(SimSceneOverride, SchemaRejectionNamesTheFlag) {
  const std::string e = errorOf(smallScene(), {"robot.laser.rate_hz=-2"});
  EXPECT_EQ(e.rfind("--set robot.laser.rate_hz=-2: robot.laser.rate_hz: must be > 0", 0), 0u) << e;
  EXPECT_EQ(e.find("scene.yaml"), std::string::npos) << "the file has no rate_hz: " << e;
  // A value that the file has, replaced: the flag is named, not the file's line of the old one.
  EXPECT_EQ(errorOf(smallScene(), {"robot.camera.rate_hz=fast"})
                .rfind("--set robot.camera.rate_hz=fast: robot.camera.rate_hz: ", 0),
            0u);
  EXPECT_NE(
      errorOf(smallScene(), {"robot.lidar.rate_hz=40"}).find("--set robot.lidar.rate_hz=40: "),
      std::string::npos);
  EXPECT_NE(errorOf(smallScene(), {"robot.lidar.rate_hz=40"}).find("unknown key \"lidar\""),
            std::string::npos);
  EXPECT_NE(errorOf(smallScene(), {"seed="}).find("--set seed=: seed: "), std::string::npos);
  // A scene check (not the schema's) on a value a flag wrote names the flag too.
  EXPECT_EQ(errorOf(smallScene(), {"ground_truth.z_min=2"})
                .rfind("--set ground_truth.z_min=2: ground_truth: z_min 2 is not below z_max", 0),
            0u);
  // The file's own problems keep FILE:LINE:COL, after the flags' problems.
  const std::string bad_box = "  - {name: upside, min: [4.0, 4.0, 1.0], max: [4.5, 4.5, 0.5]}\n";
  EXPECT_NE(errorOf(smallScene(bad_box), {"robot.laser.rate_hz=40"}).find("scene.yaml:7:"),
            std::string::npos);
  const std::string both = errorOf(smallScene("", "  speeed: 3\n"), {"robot.laser.rate_hz=0"});
  EXPECT_EQ(both.rfind("--set robot.laser.rate_hz=0: ", 0), 0u) << both;
  EXPECT_NE(both.find("(and 1 more problem)"), std::string::npos) << both;
}

TEST(SimSceneOverride, MalformedFlagsThrow) {
  EXPECT_EQ(errorOf(smallScene(), {"robot.laser.step_deg"})
                .rfind("--set robot.laser.step_deg: expected KEY=VALUE", 0),
            0u);
  EXPECT_EQ(errorOf(smallScene(), {"robot..step_deg=1"}).rfind("--set robot..step_deg=1: ", 0), 0u);
  EXPECT_EQ(errorOf(smallScene(), {"=1"}).rfind("--set =1: expected KEY=VALUE", 0), 0u);
  EXPECT_EQ(errorOf(smallScene(), {"robot.laser.=1"}).rfind("--set robot.laser.=1: ", 0), 0u);
  const std::string e = errorOf(smallScene(), {"robot.laser.fov_deg=[270"});
  EXPECT_EQ(e.rfind("--set robot.laser.fov_deg=[270: the value is not valid YAML", 0), 0u) << e;
  EXPECT_EQ(errorOf(smallScene(), {"scene=a\nseed: 3"}).rfind("--set scene=a", 0), 0u);
  EXPECT_THROW(loadScene(kPaperRoom, {"robot.laser.step_deg"}), InputError);
}

TEST(SimSceneOverride, WalkingIntoANonMappingThrows) {
  const std::string e = errorOf(smallScene(), {"robot.laser.step_deg.x=1"});
  EXPECT_EQ(e.rfind("--set robot.laser.step_deg.x=1: 'robot.laser.step_deg' is a number, not a "
                    "mapping, so it has no 'x'",
                    0),
            0u)
      << e;
  const std::string list = errorOf(smallScene(), {"boxes.0.name=w"});
  EXPECT_EQ(
      list.rfind("--set boxes.0.name=w: 'boxes' is a list; --set does not index into lists", 0), 0u)
      << list;
  EXPECT_NE(errorOf(smallScene(), {"scene.x=1"}).find("'scene' is a string, not a mapping"),
            std::string::npos);
}

TEST(SimSceneOverride, TextRecordsTheOverrides) {
  const std::string file = smallScene();
  const Scene s = parseScene(file, "s.yaml", {"robot.laser.rate_hz=40", "seed=9"});
  EXPECT_EQ(
      s.text.rfind("# strata sim --set robot.laser.rate_hz=40\n# strata sim --set seed=9\n#", 0),
      0u)
      << s.text;
  EXPECT_NE(s.text.find(file), std::string::npos) << "the file's text follows the comments";
  // The recorded text is the unvaried scene, valid YAML; with the recorded flags, the variant.
  const Scene again = parseScene(s.text, "scene.yaml");
  EXPECT_DOUBLE_EQ(again.laser.rate_hz, 10.0);
  EXPECT_EQ(again.seed, 3u);
  EXPECT_EQ(parseScene(file, "s.yaml").text, file) << "no flags, the text unchanged";
}

// ---------------------------------------------------------------------------------------------
// Path and odometry

TEST(SimPath, DrivesStraightAndTurnsInPlace) {
  PathConfig p;
  p.waypoints = {{0, 0}, {3, 0}, {3, 3}};
  p.speed = 0.5;
  p.turn_rate = M_PI / 6;  // 30 deg/s
  const Trajectory t(p);
  EXPECT_NEAR(t.duration(), 6.0 + 3.0 + 6.0, 1e-9);
  EXPECT_NEAR(t.at(2.0).x, 1.0, 1e-12);
  EXPECT_NEAR(t.at(7.5).theta, M_PI / 4, 1e-12);  // half way through the 90 deg turn
  EXPECT_NEAR(t.at(7.5).x, 3.0, 1e-12);
  EXPECT_NEAR(t.at(15.0).y, 3.0, 1e-12);
  EXPECT_EQ(t.sampleTimes(10).size(), 151u);
}

TEST(SimPath, OdometryErrorGrowsAsStated) {
  // Over many 1 m straight runs, the distance error has std trans_sigma.
  OdometryNoise noise;
  noise.trans_sigma = 0.05;
  double sum2 = 0;
  const int runs = 400;
  for (int r = 0; r < runs; ++r) {
    OdometryModel m(noise, {0, 0, 0}, 100 + r);
    for (int k = 1; k <= 20; ++k) m.step({k * 0.05, 0, 0});
    sum2 += (m.pose().x - 1.0) * (m.pose().x - 1.0);
  }
  EXPECT_NEAR(std::sqrt(sum2 / runs), 0.05, 0.006);
}

// ---------------------------------------------------------------------------------------------
// The dataset folder

class SimDataset : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scene_ = new Scene(loadScene(kPaperRoom));
    scene_->camera.rate_hz = 0.1;  // a few frames are enough here
    dir_ = new fs::path(tempDir("dataset"));
    summary_ = writeDataset(*scene_, *dir_);
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete scene_;
  }
  static Scene* scene_;
  static fs::path* dir_;
  static WriteSummary summary_;
};
Scene* SimDataset::scene_ = nullptr;
fs::path* SimDataset::dir_ = nullptr;
WriteSummary SimDataset::summary_;

TEST_F(SimDataset, HasEveryFile) {
  for (const char* f :
       {"scan.clf", "calibration.yaml", "trajectory.txt", "ground_truth.pgm", "ground_truth.yaml",
        "ground_truth.bt", "camera_trajectory.txt", "stereo/times.txt", "stereo/000000_left.png",
        "stereo/000000_right.png", "stereo/disparity/000000.png", "scene.yaml"}) {
    EXPECT_TRUE(fs::is_regular_file(*dir_ / f)) << f;
  }
  EXPECT_EQ(summary_.frames, 10u);  // 94.3 s at 0.1 Hz: t = 0, 10, ..., 90
  EXPECT_EQ(summary_.scans, 944u);
  const cv::Mat disp =
      cv::imread((*dir_ / "stereo/disparity/000000.png").string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(disp.type(), CV_16UC1);
  const std::string cal = readFile(*dir_ / "calibration.yaml");
  EXPECT_NE(cal.find("fx: 554.256258422"), std::string::npos) << cal;
  EXPECT_NE(cal.find("rotation: [0, 0, 1,\n             -1, 0, 0,\n             0, -1, 0]"),
            std::string::npos)
      << cal;
  EXPECT_NE(cal.find("translation: [0, 0, 0.23]"), std::string::npos) << cal;
  EXPECT_NE(cal.find("laser_height: 0.2"), std::string::npos) << cal;
}

TEST_F(SimDataset, GroundTruthIsAMapServerMap) {
  const std::string pgm = readFile(*dir_ / "ground_truth.pgm");
  // Header: P5, a comment, width height, maxval.
  std::istringstream in(pgm);
  std::string magic, comment;
  int w = 0, h = 0, maxval = 0;
  in >> magic;
  in.get();
  std::getline(in, comment);
  in >> w >> h >> maxval;
  in.get();
  ASSERT_EQ(magic, "P5");
  EXPECT_EQ(comment[0], '#');
  EXPECT_EQ(w, 168);
  EXPECT_EQ(h, 168);
  EXPECT_EQ(maxval, 255);
  const std::size_t data = static_cast<std::size_t>(in.tellg());
  ASSERT_EQ(pgm.size(), data + 168 * 168);
  // Cell of world point (x, y): row 0 of the image is the top (largest y).
  auto cell = [&](double x, double y) {
    const int col = static_cast<int>(x / 0.05), row = 167 - static_cast<int>(y / 0.05);
    return static_cast<unsigned char>(pgm[data + row * 168 + col]);
  };
  EXPECT_EQ(cell(2.3, 2.2), 0);    // under table 1's top
  EXPECT_EQ(cell(6.2, 2.0), 0);    // under table 2's top
  EXPECT_EQ(cell(4.2, 4.2), 254);  // the open middle of the room
  EXPECT_EQ(cell(0.05, 4.0), 0);   // the west wall
  EXPECT_EQ(cell(4.0, 8.35), 0);   // the north wall: near the top of the image
  EXPECT_EQ(cell(4.0, 0.5), 254);
  // An image library reads it the same way (map_server loads it through SDL_image).
  const cv::Mat img = cv::imread((*dir_ / "ground_truth.pgm").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(img.type(), CV_8UC1);
  EXPECT_EQ(img.at<std::uint8_t>(167 - 44, 46), 0);  // (2.3, 2.2): table 1
  const std::string yaml = readFile(*dir_ / "ground_truth.yaml");
  for (const char* k :
       {"image: ground_truth.pgm", "resolution: 0.05", "origin: [0, 0, 0]", "negate: 0",
        "occupied_thresh: 0.65", "free_thresh: 0.196", "mode: trinary"}) {
    EXPECT_NE(yaml.find(k), std::string::npos) << k << " in\n" << yaml;
  }
}

TEST_F(SimDataset, SameSeedSameBytes) {
  // The first run rendered on one thread per core; this one on a single thread.
  const fs::path again = tempDir("again");
  WriteOptions one_thread;
  one_thread.threads = 1;
  writeDataset(*scene_, again, one_thread);
  const std::size_t files = strata::testing::expectSameTree(*dir_, again);
  EXPECT_EQ(files, 10 + 3 * 10u);  // 9 files, times.txt, 10 frames of 3 images
  // Another seed: other noise.
  Scene other = *scene_;
  other.seed = 8;
  writeDataset(other, again);
  EXPECT_NE(readFile(*dir_ / "scan.clf"), readFile(again / "scan.clf"));
  EXPECT_NE(readFile(*dir_ / "stereo/000003_left.png"), readFile(again / "stereo/000003_left.png"));
  fs::remove_all(again);
}

// The occupancy of the voxel whose cube holds (x, y, z): 1 occupied, 0 free, -1 not in the tree.
int voxelAt(const octomap::OcTree& tree, double x, double y, double z) {
  const octomap::OcTreeNode* n = tree.search(x, y, z);
  if (n == nullptr) return -1;
  return tree.isNodeOccupied(n) ? 1 : 0;
}

TEST_F(SimDataset, GroundTruthTreeHoldsEveryVoxelOfTheRoom) {
  const fs::path file = *dir_ / "ground_truth.bt";
  octomap::OcTree tree(0.1);
  ASSERT_TRUE(tree.readBinary(file.string()));
  EXPECT_DOUBLE_EQ(tree.getResolution(), 0.05);
  EXPECT_EQ(voxelAt(tree, 2.3, 2.2, 0.72), 1);    // inside table 1's top (0.70-0.74 m)
  EXPECT_EQ(voxelAt(tree, 2.3, 2.2, 0.77), 0);    // just above it
  EXPECT_EQ(voxelAt(tree, 2.3, 2.2, 0.40), 0);    // under it
  EXPECT_EQ(voxelAt(tree, 1.57, 1.87, 0.3), 1);   // table 1's leg
  EXPECT_EQ(voxelAt(tree, 2.2, 3.0, 0.45), 1);    // chair 1's seat
  EXPECT_EQ(voxelAt(tree, 0.05, 4.0, 2.45), 1);   // the west wall, at its top
  EXPECT_EQ(voxelAt(tree, 4.2, 4.2, 1.5), 0);     // open air in the middle of the room
  EXPECT_EQ(voxelAt(tree, 4.2, 4.2, 0.01), 0);    // just above the floor
  EXPECT_EQ(voxelAt(tree, 4.2, 4.2, -0.01), -1);  // below the floor
  EXPECT_EQ(voxelAt(tree, 4.2, 4.2, 2.45), 0);    // under the ceiling (2.5 m)
  EXPECT_EQ(voxelAt(tree, 4.2, 4.2, 2.51), 1);    // the ceiling's voxel layer, just above it
  EXPECT_EQ(voxelAt(tree, 4.2, 4.2, 2.56), -1);   // above it
  EXPECT_EQ(voxelAt(tree, 8.45, 4.2, 1.0), -1);   // outside the walls' x-y bounds
  EXPECT_EQ(voxelAt(tree, 4.2, -0.01, 1.0), -1);
  // The leaves tile the extent exactly: 168 x 168 x 51 voxels (50 to the walls' top, and the
  // ceiling's layer), each once.
  double volume = 0;
  std::size_t occupied_leaves = 0;
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) {
    const double n = std::pow(2.0, 16 - static_cast<int>(it.getDepth()));
    volume += n * n * n;
    occupied_leaves += tree.isNodeOccupied(*it);
    // Max likelihood: every leaf at one of the two clamping values.
    EXPECT_TRUE(it->getLogOdds() == tree.getClampingThresMaxLog() ||
                it->getLogOdds() == tree.getClampingThresMinLog());
  }
  EXPECT_EQ(volume, 168.0 * 168.0 * 51.0);
  EXPECT_GT(occupied_leaves, 0u);
  double x0, y0, z0, x1, y1, z1;
  tree.getMetricMin(x0, y0, z0);
  tree.getMetricMax(x1, y1, z1);
  EXPECT_NEAR(x0, 0.0, 1e-5);
  EXPECT_NEAR(y0, 0.0, 1e-5);
  EXPECT_NEAR(z0, 0.0, 1e-5);
  EXPECT_NEAR(x1, 8.4, 1e-5);
  EXPECT_NEAR(y1, 8.4, 1e-5);
  EXPECT_NEAR(z1, 2.55, 1e-5);
  // Pruned: far fewer nodes than voxels.
  EXPECT_LT(fs::file_size(file), 400000u) << "ground_truth.bt is " << fs::file_size(file) << " B";
  // The same file through OctoMap's file constructor; and byte for byte what OctoMap writes.
  const octomap::OcTree again(file.string());
  EXPECT_EQ(again.size(), tree.size());
  std::ostringstream octomap_bytes;
  ASSERT_TRUE(again.writeBinaryConst(octomap_bytes));
  EXPECT_TRUE(octomap_bytes.str() == readFile(file));
}

TEST(SimGroundTruthTree, ABoxFillsEveryVoxelItOverlaps) {
  // A 3 cm top at 0.73-0.76 m crosses the voxel boundary at 0.75 m and holds neither voxel's
  // centre (0.725, 0.775): both voxels are occupied. `top` (0.70-0.74 m) fills one voxel only.
  const Scene scene = parseScene(
      smallScene("  - {name: thin, min: [1.0, 1.5, 0.73], max: [3.0, 2.5, 0.76]}\n"), "s.yaml");
  const fs::path dir = tempDir("thin");
  writeDataset(scene, dir);
  const octomap::OcTree tree((dir / "ground_truth.bt").string());
  EXPECT_EQ(voxelAt(tree, 2.0, 2.0, 0.725), 1);
  EXPECT_EQ(voxelAt(tree, 2.0, 2.0, 0.775), 1);
  EXPECT_EQ(voxelAt(tree, 2.0, 2.0, 0.675), 0);
  EXPECT_EQ(voxelAt(tree, 2.0, 2.0, 0.825), 0);
  EXPECT_EQ(voxelAt(tree, 2.0, -1.5, 0.725), 1);
  EXPECT_EQ(voxelAt(tree, 2.0, -1.5, 0.675), 0);  // top's lower face lies on 0.70 m
  EXPECT_EQ(voxelAt(tree, 2.0, -1.5, 0.775), 0);
  // The x-y edges of a box work the same way: `leg` (2.0-2.05, 1.0-1.05) is one voxel column.
  EXPECT_EQ(voxelAt(tree, 2.025, 1.025, 0.3), 1);
  EXPECT_EQ(voxelAt(tree, 1.975, 1.025, 0.3), 0);
  EXPECT_EQ(voxelAt(tree, 2.075, 1.025, 0.3), 0);
  fs::remove_all(dir);
}

TEST_F(SimDataset, CameraTrajectoryIsTheRenderedLeftCamera) {
  const std::string text = readFile(*dir_ / "camera_trajectory.txt");
  const std::string times = readFile(*dir_ / "stereo/times.txt");
  std::istringstream in(text), stamps(times);
  std::string line, stamp;
  const Trajectory traj(scene_->path);
  const std::vector<double> frame_times = traj.sampleTimes(scene_->camera.rate_hz);
  std::size_t k = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream f(line);
    std::string t;
    double x, y, z, qx, qy, qz, qw;
    ASSERT_TRUE(f >> t >> x >> y >> z >> qx >> qy >> qz >> qw) << line;
    ASSERT_TRUE(std::getline(stamps, stamp));
    EXPECT_EQ(t, stamp) << "frame " << k;
    // Laser height + the camera above it.
    EXPECT_NEAR(z, scene_->laser.height + scene_->camera.above_laser, 1e-9) << line;
    ASSERT_LT(k, frame_times.size());
    const Eigen::Isometry3d truth = cameraPose(*scene_, traj.at(frame_times[k]), false);
    EXPECT_NEAR(x, truth.translation().x(), 1e-9) << line;
    EXPECT_NEAR(y, truth.translation().y(), 1e-9) << line;
    const Eigen::Quaterniond q(qw, qx, qy, qz);
    EXPECT_NEAR(q.norm(), 1.0, 1e-8);
    EXPECT_TRUE(q.toRotationMatrix().isApprox(truth.linear(), 1e-8)) << line;
    ++k;
  }
  EXPECT_EQ(k, summary_.frames);  // one line per stereo frame
}

TEST_F(SimDataset, RefusesToOverwriteOtherFolders) {
  const fs::path mine = tempDir("mine");
  fs::create_directories(mine);
  { std::ofstream(mine / "thesis.tex") << "important"; }
  Scene tiny = parseScene(smallScene(), "small.yaml");
  EXPECT_THROW(writeDataset(tiny, mine), InputError);
  EXPECT_TRUE(fs::exists(mine / "thesis.tex"));
  WriteOptions force;
  force.force = true;
  writeDataset(tiny, mine, force);
  EXPECT_FALSE(fs::exists(mine / "thesis.tex"));
  writeDataset(tiny, mine);  // a previous sim output may be replaced without --force
  EXPECT_TRUE(fs::exists(mine / "scan.clf"));
  // Nothing temporary is left next to it.
  for (const auto& e : fs::directory_iterator(mine.parent_path())) {
    EXPECT_EQ(e.path().filename().string().find("." + mine.filename().string() + ".tmp"),
              std::string::npos);
  }
  fs::remove_all(mine);
}

TEST_F(SimDataset, TimesAreExactNanoseconds) {
  const std::string times = readFile(*dir_ / "stereo/times.txt");
  EXPECT_EQ(times.substr(0, 42), "1000000000.000000000\n1000000010.000000000\n");
}

TEST_F(SimDataset, ScanLogParsesWithTheCarmenReader) {
  formats::CarmenReader::Options strict;
  strict.strict = true;
  formats::CarmenReader reader(*dir_ / "scan.clf", strict);
  formats::CarmenRecord r;
  std::map<formats::CarmenKind, int> count;
  Time last_scan = 0;
  int scans = 0;
  const Trajectory traj(scene_->path);
  double max_odom_error = 0;
  while (reader.next(r)) {
    ++count[r.kind];
    if (r.kind != formats::CarmenKind::kRobotLaser1) continue;
    ASSERT_TRUE(r.has_config);
    EXPECT_NEAR(r.config.fov, 270 * M_PI / 180, 1e-8);
    EXPECT_NEAR(r.config.angular_resolution, 0.5 * M_PI / 180, 1e-8);
    EXPECT_NEAR(r.config.start_angle, -135 * M_PI / 180, 1e-8);
    EXPECT_EQ(r.config.max_range, 50.0);
    EXPECT_EQ(r.ranges.size(), 541u);
    if (scans > 0) {
      EXPECT_EQ(r.stamp - last_scan, 100000000);
    }
    last_scan = r.stamp;
    const Pose2d truth = traj.at(scans * 0.1);
    max_odom_error =
        std::max(max_odom_error, std::hypot(r.robot_pose.x - truth.x, r.robot_pose.y - truth.y));
    ++scans;
  }
  EXPECT_EQ(reader.malformed(), 0u);
  EXPECT_EQ(reader.unknownTotal(), 0u);
  EXPECT_EQ(count[formats::CarmenKind::kOdom], 944);
  EXPECT_EQ(count[formats::CarmenKind::kRobotLaser1], 944);
  EXPECT_EQ(last_scan, Time{1000000000} * 1000000000 + Time{94300000000});
  // Noisy odometry drifts, but stays within a metre over one loop.
  EXPECT_GT(max_odom_error, 0.01);
  EXPECT_LT(max_odom_error, 1.0);
}

#ifdef STRATA_HAVE_DRIVERS
TEST_F(SimDataset, DriverDatasetReadsItBack) {
  using drivers::DatasetDriver;
  auto runner = strata::testing::StageRunner::of<DatasetDriver>({{"path", dir_->string()},
                                                                 {"laser", "auto"},
                                                                 {"stereo", true},
                                                                 {"stereo_stride", 1},
                                                                 {"strict", true}});
  runner.produceAll();
  runner.finish();
  EXPECT_EQ(runner.log().find("[warning]"), std::string::npos) << runner.log();
  EXPECT_EQ(runner.count(DatasetDriver::kScan.name), 944u);
  EXPECT_EQ(runner.count(DatasetDriver::kOdom.name), 944u);
  EXPECT_EQ(runner.count(DatasetDriver::kTruth.name), 944u);
  ASSERT_EQ(runner.count(DatasetDriver::kStereo.name), 10u);

  const auto scans = runner.outputs(DatasetDriver::kScan);
  EXPECT_NEAR(scans[0]->angle_min, -135 * M_PI / 180, 1e-6);
  EXPECT_NEAR(scans[0]->angle_increment, 0.5 * M_PI / 180, 1e-6);
  EXPECT_NEAR(scans[0]->angleMax(), 135 * M_PI / 180, 1e-5);
  EXPECT_EQ(scans[0]->range_max, 50.f);
  EXPECT_EQ(scans[0]->header.stamp, Time{1000000000} * 1000000000);

  const auto frames = runner.outputs(DatasetDriver::kStereo);
  const auto& f = *frames[3];
  EXPECT_EQ(f.header.stamp, Time{1000000030} * 1000000000);
  EXPECT_EQ(f.left.width, 640u);
  EXPECT_EQ(f.left.height, 480u);
  EXPECT_NEAR(f.calibration.left.fx, scene_->camera.fx(), 1e-6);
  EXPECT_NEAR(f.calibration.baseline, 0.12, 1e-12);
  const Eigen::Isometry3d expected = laserToCamera(scene_->camera);
  EXPECT_TRUE(f.calibration.laser_to_camera.isApprox(expected, 1e-9));
  // The images are the rendered ones, pixel for pixel.
  const cv::Mat png = cv::imread((*dir_ / "stereo/000003_left.png").string(), cv::IMREAD_GRAYSCALE);
  ASSERT_EQ(f.left.data.size(), png.total());
  EXPECT_TRUE(std::equal(f.left.data.begin(), f.left.data.end(), png.data));

  // The true poses are the trajectory's.
  const auto truth = runner.outputs(DatasetDriver::kTruth);
  const Trajectory traj(scene_->path);
  for (std::size_t k : {0u, 300u, 943u}) {
    const Pose2d p = traj.at(k * 0.1);
    EXPECT_NEAR(truth[k]->pose.x, p.x, 1e-5) << k;
    EXPECT_NEAR(truth[k]->pose.y, p.y, 1e-5) << k;
    EXPECT_NEAR(normalizeAngle(truth[k]->pose.theta - p.theta), 0.0, 1e-6) << k;
  }
}
#endif

// ---------------------------------------------------------------------------------------------
// The command

int runCommand(const std::string& cmd, std::string* err) {
  const fs::path log = tempDir("stderr");
  const int rc = std::system((cmd + " 2>" + log.string()).c_str());
  *err = readFile(log);
  fs::remove(log);
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

TEST(SimCommand, BadSceneExitsTwoWithOneLine) {
  const fs::path dir = tempDir("cmd");
  fs::create_directories(dir);
  {
    std::ofstream(dir / "bad.yaml")
        << smallScene("  - {name: upside, min: [4.0, 4.0, 1.0], max: [4.5, 4.5, 0.5]}\n");
  }
  std::string err;
  EXPECT_EQ(runCommand(std::string(STRATA_BINARY) + " sim " + (dir / "bad.yaml").string() + " " +
                           (dir / "out").string(),
                       &err),
            2);
  EXPECT_NE(err.find("bad.yaml:7:"), std::string::npos) << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  EXPECT_FALSE(fs::exists(dir / "out"));

  { std::ofstream(dir / "good.yaml") << smallScene(); }
  EXPECT_EQ(runCommand(std::string(STRATA_BINARY) + " sim " + (dir / "good.yaml").string() + " " +
                           (dir / "out").string() + " --seed 9",
                       &err),
            0)
      << err;
  EXPECT_NE(err.find("71 scans, 8 stereo frames"), std::string::npos) << err;  // 7 s of driving
  EXPECT_NE(readFile(dir / "out/.strata-sim").find("seed: 9"), std::string::npos);

  // --set: a bad one exits 2 with one line naming it; a good one varies the dataset and is
  // recorded in its scene.yaml.
  const std::string sim = std::string(STRATA_BINARY) + " sim " + (dir / "good.yaml").string() +
                          " " + (dir / "out").string();
  EXPECT_EQ(runCommand(sim + " --set robot.laser.rate_hz=-1", &err), 2);
  EXPECT_NE(err.find("--set robot.laser.rate_hz=-1: robot.laser.rate_hz: must be > 0"),
            std::string::npos)
      << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  EXPECT_EQ(runCommand(sim + " --set robot.laser.rate_hz=20 --set robot.camera.rate_hz=0.5", &err),
            0)
      << err;
  EXPECT_NE(err.find("141 scans, 4 stereo frames"), std::string::npos) << err;
  EXPECT_EQ(readFile(dir / "out/scene.yaml")
                .rfind("# strata sim --set robot.laser.rate_hz=20\n"
                       "# strata sim --set robot.camera.rate_hz=0.5\n",
                       0),
            0u);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace strata::sim
