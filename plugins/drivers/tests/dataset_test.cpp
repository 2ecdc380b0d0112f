// Tests of the driver.dataset stage under StageRunner: a hand-written dataset folder
// (scan.clf with ODOM, ROBOTLASER1 and FLASER lines, stereo/, calibration.yaml, trajectory.txt)
// played in merged stamp order.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "dataset_driver.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include "stereo_fixtures.h"
#include "strata/testing.h"

namespace strata::drivers {
namespace {

namespace fs = std::filesystem;
using strata::testing::StageRunner;
using strata::testing::syntheticImage;
using strata::testing::TempDir;
using strata::testing::writeCalibration;
using strata::testing::writeSequence;
using strata::testing::writeText;

std::string odomLine(double x, const std::string& stamp) {
  std::ostringstream s;
  s << "ODOM " << x << " 0.0 0.0 0.2 0.0 0.0 " << stamp << " host " << stamp;
  return s.str();
}

// Five beams from -90 deg, 45 deg apart, 50 m maximum range; the robot at (robot_x, 0, 0).
std::string robotLaserLine(double robot_x, const std::string& stamp) {
  std::ostringstream s;
  s << "ROBOTLASER1 0 -1.5708 3.1416 0.7854 50.0 0.01 0 5 1.0 1.1 1.2 1.3 1.4 0 0.0 0.0 0.0 "
    << robot_x << " 0.0 0.0 0.3 0.1 0.0 0.0 0.0 " << stamp << " host " << stamp;
  return s.str();
}

std::string flaserLine(const std::string& stamp) {
  return "FLASER 3 2.0 2.5 3.0 0 0 0 0 0 0 " + stamp + " host " + stamp;
}

// The log in file order. Note the ODOM at 100.2 written before the scan at 100.15: the
// driver must still emit the scan first.
std::string defaultLog() {
  return "# hand-written test log\n"
         "PARAM robot_length 0.5\n" +
         odomLine(0.0, "100.000") + "\n" + robotLaserLine(0.01, "100.050") + "\n" +
         flaserLine("100.050") + "\n" + odomLine(0.1, "100.100") + "\n" + odomLine(0.2, "100.200") +
         "\n" + robotLaserLine(0.15, "100.150") + "\n" + robotLaserLine(0.25, "100.250") + "\n" +
         odomLine(0.3, "100.300") + "\n";
}

const double kYaw = 0.5;

std::string trajectory() {
  std::ostringstream s;
  s.precision(17);
  s << "# t x y z qx qy qz qw\n";
  for (int i = 0; i < 4; ++i) {
    s << "100." << i << " " << 0.1 * i << " 0.5 0 0 0 " << std::sin(kYaw / 2) << " "
      << std::cos(kYaw / 2) << "\n";
  }
  return s.str();
}

// scan.clf, calibration.yaml and trajectory.txt at the root, stereo/ with 3 frames at
// 100.03, 100.13, 100.23.
void writeDataset(const fs::path& root, const std::string& log = defaultLog(), bool stereo = true,
                  bool truth = true) {
  writeText(root / "scan.clf", log);
  writeCalibration(root / "calibration.yaml", {{4, "  fx: 40"}}, 16, 12);
  if (stereo) writeSequence(root / "stereo", 3, 16, 12, {"100.03", "100.13", "100.23"}, false);
  if (truth) writeText(root / "trajectory.txt", trajectory());
}

struct Ports {
  bool odom = true, scan = true, stereo = true, truth = true, true_depth = true;
};

StageRunner makeRunner(nlohmann::json params, Ports ports = {}) {
  StageRunner::Options options;
  if (!ports.scan) options.unconnected.insert(DatasetDriver::kScan.name);
  if (!ports.odom) options.unconnected.insert(DatasetDriver::kOdom.name);
  if (!ports.stereo) options.unconnected.insert(DatasetDriver::kStereo.name);
  if (!ports.truth) options.unconnected.insert(DatasetDriver::kTruth.name);
  if (!ports.true_depth) options.unconnected.insert(DatasetDriver::kTrueDepth.name);
  return StageRunner::of<DatasetDriver>(std::move(params), std::move(options));
}

// Plays to the end; each produce() must emit exactly one message until it returns false.
StageRunner play(nlohmann::json params, Ports ports = {}) {
  auto runner = makeRunner(std::move(params), ports);
  std::size_t before = 0;
  while (runner.produce()) {
    EXPECT_EQ(runner.emitted().size(), before + 1) << "one message per produce()";
    before = runner.emitted().size();
  }
  EXPECT_EQ(runner.emitted().size(), before) << "the last produce() emits nothing";
  runner.finish();
  return runner;
}

std::string configureError(nlohmann::json params) {
  try {
    makeRunner(std::move(params));
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

Time ns(double seconds) { return fromSeconds(seconds); }

TEST(DatasetSchema, IsDraft7WithDefaultsAndNoExtraKeys) {
  std::ifstream in(fs::path(STRATA_DRIVERS_SCHEMA_DIR) / "driver.dataset.json");
  const nlohmann::json s = nlohmann::json::parse(in);
  EXPECT_EQ(s["$schema"], "http://json-schema.org/draft-07/schema#");
  EXPECT_EQ(s["additionalProperties"], false);
  EXPECT_EQ(s["required"], nlohmann::json::array({"path"}));
  EXPECT_EQ(s["properties"]["laser"]["default"], "auto");
  EXPECT_EQ(s["properties"]["laser"]["enum"],
            nlohmann::json::array({"auto", "front", "robotlaser1"}));
  EXPECT_EQ(s["properties"]["stereo"]["default"], true);
  EXPECT_EQ(s["properties"]["stereo_stride"]["default"], 1);
  EXPECT_EQ(s["properties"]["strict"]["default"], false);
}

TEST(DatasetDriver, MergesAllPortsInStampOrderEachMessageOnce) {
  TempDir dir("dataset");
  writeDataset(dir.path());
  auto runner = play({{"path", dir.path().string()}});
  const DatasetDriver& driver = runner.as<DatasetDriver>();

  // Equal stamps leave in the order odom, scan, stereo, truth.
  const std::vector<std::pair<std::string, Time>> expected = {
      {"odom", ns(100.0)}, {"truth", ns(100.0)}, {"stereo", ns(100.03)}, {"scan", ns(100.05)},
      {"odom", ns(100.1)}, {"truth", ns(100.1)}, {"stereo", ns(100.13)}, {"scan", ns(100.15)},
      {"odom", ns(100.2)}, {"truth", ns(100.2)}, {"stereo", ns(100.23)}, {"scan", ns(100.25)},
      {"odom", ns(100.3)}, {"truth", ns(100.3)},
  };
  std::vector<std::pair<std::string, Time>> got;
  for (const auto& e : runner.emitted()) got.emplace_back(e.port, e.message->header.stamp);
  EXPECT_EQ(got, expected);
  EXPECT_EQ(runner.count(DatasetDriver::kOdom.name), 4u);
  EXPECT_EQ(runner.count(DatasetDriver::kScan.name), 3u);
  EXPECT_EQ(runner.count(DatasetDriver::kStereo.name), 3u);
  EXPECT_EQ(runner.count(DatasetDriver::kTruth.name), 4u);
  EXPECT_EQ(runner.counter("scans"), 3);
  EXPECT_EQ(runner.counter("odometry"), 4);
  EXPECT_EQ(runner.counter("stereo_frames"), 3);
  EXPECT_EQ(runner.counter("truth_poses"), 4);
  EXPECT_EQ(runner.counter("stamps_backwards"), 0);
  EXPECT_DOUBLE_EQ(driver.progress(), 1.0);

  // Message contents: auto chose ROBOTLASER1 (the log has some) and took its geometry.
  const auto scans = runner.outputs(DatasetDriver::kScan);
  EXPECT_EQ(scans[0]->header.frame_id, "base_laser");
  ASSERT_EQ(scans[0]->ranges.size(), 5u);
  EXPECT_FLOAT_EQ(scans[0]->ranges[4], 1.4f);
  EXPECT_FLOAT_EQ(scans[0]->angle_min, -1.5708f);
  EXPECT_FLOAT_EQ(scans[0]->angle_increment, 0.7854f);
  EXPECT_FLOAT_EQ(scans[0]->range_max, 50.f);

  const auto odom = runner.outputs(DatasetDriver::kOdom);
  EXPECT_EQ(odom[2]->header.frame_id, "odom");
  EXPECT_EQ(odom[2]->child_frame_id, "base_link");
  EXPECT_DOUBLE_EQ(odom[2]->pose.x, 0.2);
  EXPECT_DOUBLE_EQ(odom[2]->vx, 0.2);

  const auto stereo = runner.outputs(DatasetDriver::kStereo);
  EXPECT_EQ(stereo[1]->header.frame_id, "camera");
  EXPECT_EQ(stereo[1]->left.encoding, "mono8");
  EXPECT_EQ(stereo[1]->left.width, 16u);
  EXPECT_EQ(stereo[1]->left.data[5], syntheticImage(16, 12, 1, 0).at<std::uint8_t>(0, 5));
  EXPECT_DOUBLE_EQ(stereo[1]->calibration.left.fx, 40.0);  // the dataset root's calibration

  const auto truth = runner.outputs(DatasetDriver::kTruth);
  EXPECT_EQ(truth[3]->header.frame_id, "map");
  EXPECT_EQ(truth[3]->child_frame_id, "base_link");
  EXPECT_NEAR(truth[3]->pose.x, 0.3, 1e-12);
  EXPECT_NEAR(truth[3]->pose.y, 0.5, 1e-12);
  EXPECT_NEAR(truth[3]->pose.theta, kYaw, 1e-9);

  const nlohmann::json s = driver.summary();
  EXPECT_EQ(s["format"], "dataset folder");
  EXPECT_EQ(s["laser"]["laser_stream"], "ROBOTLASER1");
  EXPECT_EQ(s["laser"]["scans"], 3);
  EXPECT_EQ(s["laser"]["odometry"], 4);
  EXPECT_EQ(s["laser"]["FLASER_lines"], 1);
  EXPECT_EQ(s["laser"]["odometry_from"], "ODOM lines");
  EXPECT_EQ(s["stereo"]["frames"], 3);
  EXPECT_EQ(s["stereo"]["size"], "16x12");
  EXPECT_EQ(s["truth"]["poses"], 4);
  ASSERT_EQ(s["streams"].size(), 5u);
  EXPECT_EQ(s["streams"][4]["port"], "true_depth");
  EXPECT_EQ(s["streams"][4]["messages"], 0);  // no stereo/disparity/
  EXPECT_EQ(runner.count(DatasetDriver::kTrueDepth.name), 0u);
  EXPECT_EQ(s["streams"][1]["port"], "scan");
  EXPECT_EQ(s["streams"][1]["messages"], 3);
}

TEST(DatasetDriver, FrontLaserAndOdometryFromLaserLines) {
  TempDir dir("dataset");
  writeDataset(dir.path());
  auto runner = play({{"path", dir.path().string()}, {"laser", "front"}});
  const auto scans = runner.outputs(DatasetDriver::kScan);
  ASSERT_EQ(scans.size(), 1u);
  EXPECT_EQ(scans[0]->header.stamp, ns(100.05));
  EXPECT_EQ(scans[0]->ranges.size(), 3u);
  EXPECT_EQ(runner.count(DatasetDriver::kOdom.name), 4u);

  // A log without ODOM lines (as MIT CSAIL's): odometry from the laser lines' robot poses.
  TempDir dir2("dataset");
  writeDataset(dir2.path(), robotLaserLine(1.0, "5.0") + "\n" + robotLaserLine(2.0, "6.0") + "\n",
               false, false);
  auto runner2 = play({{"path", dir2.path().string()}});
  std::vector<std::string> order;
  for (const auto& e : runner2.emitted()) order.push_back(e.port);
  EXPECT_EQ(order, (std::vector<std::string>{"odom", "scan", "odom", "scan"}));
  const auto odom = runner2.outputs(DatasetDriver::kOdom);
  EXPECT_DOUBLE_EQ(odom[1]->pose.x, 2.0);
  EXPECT_DOUBLE_EQ(odom[1]->vx, 0.3);
  EXPECT_EQ(odom[1]->header.stamp, ns(6.0));
}

TEST(DatasetDriver, StereoSkippedAbsentOrStrided) {
  TempDir dir("dataset");
  writeDataset(dir.path());
  auto off = play({{"path", dir.path().string()}, {"stereo", false}});
  EXPECT_EQ(off.count(DatasetDriver::kStereo.name), 0u);
  EXPECT_EQ(off.emitted().size(), 11u);
  EXPECT_NE(off.log().find("stereo: false"), std::string::npos);

  auto strided = play({{"path", dir.path().string()}, {"stereo_stride", 2}});
  const auto frames = strided.outputs(DatasetDriver::kStereo);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0]->header.stamp, ns(100.03));
  EXPECT_EQ(frames[1]->header.stamp, ns(100.23));

  TempDir none("dataset");
  writeDataset(none.path(), defaultLog(), /*stereo=*/false);
  auto silent = play({{"path", none.path().string()}});
  EXPECT_EQ(silent.count(DatasetDriver::kStereo.name), 0u);
  EXPECT_EQ(silent.emitted().size(), 11u);
  const std::string log = silent.log();
  const std::string line = "has no stereo/ folder, so the stereo port stays silent";
  ASSERT_NE(log.find(line), std::string::npos) << log;
  EXPECT_EQ(log.find(line), log.rfind(line)) << "logged once";
}

// Param `calibration`: the stereo frames carry another calibration.yaml (one `strata calibrate`
// wrote) instead of the dataset's; one that does not exist is an error naming it.
TEST(DatasetDriver, CalibrationParamReplacesTheDatasetsOwn) {
  TempDir dir("dataset");
  writeDataset(dir.path());
  writeCalibration(dir / "calibrated.yaml",
                   {{4, "  fx: 40"}, {11, "  translation: [0.01, 0.02, 0.25]"}}, 16, 12);
  auto r = play(
      {{"path", dir.path().string()}, {"calibration", (dir / "calibrated.yaml").string()}});
  const auto frames = r.outputs(DatasetDriver::kStereo);
  ASSERT_EQ(frames.size(), 3u);
  for (const auto& f : frames) {
    EXPECT_NEAR(f->calibration.laser_to_camera.translation().z(), 0.25, 1e-12);
    EXPECT_NEAR(f->calibration.laser_to_camera.translation().x(), 0.01, 1e-12);
  }
  auto own = play({{"path", dir.path().string()}});
  EXPECT_NEAR(
      own.outputs(DatasetDriver::kStereo)[0]->calibration.laser_to_camera.translation().z(), 0.23,
      1e-12);
  const std::string missing = (dir / "nope.yaml").string();
  EXPECT_NE(configureError({{"path", dir.path().string()}, {"calibration", missing}})
                .find("calibration file '" + missing + "' does not exist"),
            std::string::npos);
}

// stereo/disparity/NNNNNN.png (16-bit, disparity * 256, 0 = none; as strata sim writes it) is
// played as the true depth of each played stereo frame, right after its frame.
TEST(DatasetDriver, TrueDepthFromTheDisparityMapsAfterEachFrame) {
  TempDir dir("dataset");
  writeDataset(dir.path());
  fs::create_directories(dir / "stereo" / "disparity");
  for (int i = 0; i < 3; ++i) {
    cv::Mat d(12, 16, CV_16UC1, cv::Scalar(256 * (i + 2)));  // disparity i + 2 pixels
    d.at<std::uint16_t>(3, 5) = 0;                            // no disparity
    d.at<std::uint16_t>(4, 6) = 256 * 8 + 128;                // 8.5 pixels
    cv::imwrite((dir / "stereo" / "disparity" / ("00000" + std::to_string(i) + ".png")).string(), d);
  }
  auto runner = play({{"path", dir.path().string()}, {"stereo_stride", 2}});
  std::vector<std::string> order;
  for (const auto& e : runner.emitted()) {
    if (e.port == "stereo" || e.port == "true_depth") order.push_back(e.port);
  }
  EXPECT_EQ(order, (std::vector<std::string>{"stereo", "true_depth", "stereo", "true_depth"}));
  const auto depth = runner.outputs(DatasetDriver::kTrueDepth);
  ASSERT_EQ(depth.size(), 2u);
  EXPECT_EQ(depth[1]->header.stamp, ns(100.23));  // frame 2: stride 2 plays frames 0 and 2
  EXPECT_EQ(depth[1]->header.frame_id, "camera");
  ASSERT_EQ(depth[1]->width, 16u);
  ASSERT_EQ(depth[1]->height, 12u);
  const double fb = 40.0 * 0.12;  // fx * baseline of the dataset's calibration
  EXPECT_NEAR(depth[0]->at(0, 0), fb / 2.0, 1e-5);
  EXPECT_NEAR(depth[1]->at(0, 0), fb / 4.0, 1e-5);
  EXPECT_NEAR(depth[1]->at(6, 4), fb / 8.5, 1e-5);
  EXPECT_TRUE(std::isnan(depth[1]->at(5, 3)));
  EXPECT_DOUBLE_EQ(depth[1]->intrinsics.fx, 40.0);
  EXPECT_DOUBLE_EQ(depth[1]->calibration.baseline, 0.12);
  EXPECT_EQ(runner.counter("true_depth_frames"), 2);

  // Unwired, nothing is read: a missing map does not matter.
  fs::remove(dir / "stereo" / "disparity" / "000002.png");
  Ports no_depth;
  no_depth.true_depth = false;
  EXPECT_EQ(play({{"path", dir.path().string()}}, no_depth).emitted().size(), 14u);
  // Wired, a played frame without its map is an InputError naming the file.
  auto missing = makeRunner({{"path", dir.path().string()}});
  try {
    while (missing.produce()) {
    }
    ADD_FAILURE() << "no error for the missing map";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("000002.png"), std::string::npos) << e.what();
  }
}

TEST(DatasetDriver, UnwiredPortsAreReadPastNotEmitted) {
  TempDir dir("dataset");
  writeDataset(dir.path());
  Ports only_scan;
  only_scan.odom = only_scan.stereo = only_scan.truth = false;
  auto runner = play({{"path", dir.path().string()}}, only_scan);
  ASSERT_EQ(runner.emitted().size(), 3u);
  EXPECT_EQ(runner.count(DatasetDriver::kScan.name), 3u);
  EXPECT_EQ(runner.outputs(DatasetDriver::kScan)[1]->header.stamp, ns(100.15));
}

TEST(DatasetDriver, MalformedLinesWarnOrFailWithStrict) {
  TempDir dir("dataset");
  writeDataset(dir.path(), defaultLog() + "ODOM 1 2\n");
  auto runner = play({{"path", dir.path().string()}});
  EXPECT_EQ(runner.count(DatasetDriver::kOdom.name), 4u);
  EXPECT_EQ(runner.counter("malformed_lines"), 1);
  EXPECT_NE(runner.log().find((dir / "scan.clf").string() + ":11: too few fields"),
            std::string::npos)
      << runner.log();

  const std::string e = configureError({{"path", dir.path().string()}, {"strict", true}});
  EXPECT_EQ(e.rfind((dir / "scan.clf").string() + ":11: too few fields", 0), 0u) << e;
}

TEST(DatasetDriver, BackwardsLaserStampsAreKeptInFileOrderAndCounted) {
  TempDir dir("dataset");
  writeDataset(dir.path(),
               odomLine(0, "10.0") + "\n" + odomLine(0, "9.5") + "\n" + odomLine(0, "11.0") + "\n",
               false, false);
  auto runner = play({{"path", dir.path().string()}});
  const auto odom = runner.outputs(DatasetDriver::kOdom);
  ASSERT_EQ(odom.size(), 3u);
  EXPECT_EQ(odom[1]->header.stamp, ns(9.5));
  EXPECT_EQ(runner.counter("stamps_backwards"), 1);
}

TEST(DatasetErrors, MissingLaserFileBagNotWiredAndBadParts) {
  TempDir dir("dataset");
  EXPECT_EQ(configureError({{"path", dir.path().string()}}),
            "dataset folder '" + dir.path().string() +
                "' has neither scan.clf (CARMEN log) nor scan.bag (ROS1 bag): one of them must "
                "hold the laser scans and odometry");
  EXPECT_EQ(configureError({{"path", (dir / "nope").string()}}),
            "dataset folder '" + (dir / "nope").string() + "' does not exist");

  // A scan.bag that is no bag: the bag reader's error, naming the file.
  writeText(dir / "scan.bag", "not a bag\n");
  EXPECT_NE(configureError({{"path", dir.path().string()}}).find((dir / "scan.bag").string()),
            std::string::npos);

  // stereo/ present but no calibration anywhere.
  TempDir d2("dataset");
  writeDataset(d2.path());
  fs::remove(d2 / "calibration.yaml");
  EXPECT_NE(
      configureError({{"path", d2.path().string()}}).find("no calibration for stereo sequence"),
      std::string::npos);

  // A broken stereo/ is reported as driver.stereo_sequence would.
  TempDir d3("dataset");
  writeDataset(d3.path());
  fs::remove(d3 / "stereo" / "000001_left.png");
  EXPECT_NE(
      configureError({{"path", d3.path().string()}})
          .find("frame 1 is missing its image '" + (d3 / "stereo" / "000001_left.png").string()),
      std::string::npos);

  // A bad trajectory line names file and line.
  TempDir d4("dataset");
  writeDataset(d4.path());
  writeText(d4 / "trajectory.txt", "# header\n100.0 0 0 0 0 0 0 1\n100.1 0 0 0 0 0 1\n");
  EXPECT_EQ(
      configureError({{"path", d4.path().string()}}),
      (d4 / "trajectory.txt").string() + ":3: expected 8 fields (t x y z qx qy qz qw), got 7");
}

TEST(DatasetDriver, IntelBagAsScanBag) {
  const fs::path intel = STRATA_INTEL_BAG;
  if (!fs::exists(intel)) GTEST_SKIP() << "data not found: " << intel;
  TempDir dir("dataset");
  fs::create_symlink(intel, dir / "scan.bag");
  auto runner = play({{"path", dir.path().string()}});
  const DatasetDriver& driver = runner.as<DatasetDriver>();
  // The counts of ../shared/data/README.md, every message once.
  EXPECT_EQ(runner.count(DatasetDriver::kScan.name), 13631u);
  EXPECT_EQ(runner.count(DatasetDriver::kOdom.name), 26915u);
  EXPECT_EQ(runner.count(DatasetDriver::kStereo.name), 0u);
  EXPECT_EQ(runner.count(DatasetDriver::kTruth.name), 0u);
  EXPECT_EQ(runner.counter("malformed_lines"), 0);
  // Ports merge by stamp: when a message leaves, every other port's next message is no
  // earlier, so a change of port never steps back in time. Within a port, Intel's scan stamps
  // jitter back against bag order; those are kept in bag order, as driver.rosbag keeps them.
  std::size_t back_across_ports = 0;
  for (std::size_t i = 1; i < runner.emitted().size(); ++i) {
    const auto& prev = runner.emitted()[i - 1];
    const auto& cur = runner.emitted()[i];
    if (cur.port != prev.port && cur.message->header.stamp < prev.message->header.stamp) {
      ++back_across_ports;
    }
  }
  EXPECT_EQ(back_across_ports, 0u);
  EXPECT_GE(runner.counter("stamps_backwards"), 631);
  const nlohmann::json s = driver.summary();
  EXPECT_EQ(s["laser"]["format"], "ROS bag 2.0");
  EXPECT_EQ(s["laser"]["scans"], 13631);
  EXPECT_EQ(s["laser"]["odometry"], 26915);
  EXPECT_DOUBLE_EQ(driver.progress(), 1.0);
}

// driver.dataset plays truth in time order: trajectory.txt is read with
// formats::StampOrder::kNonDecreasing (the format's own tests are formats/tests/tum_test.cpp).
TEST(DatasetDriver, TruthGoingBackwardsIsAnError) {
  TempDir dir("dataset");
  writeDataset(dir.path());
  writeText(dir / "trajectory.txt", "100.2 0 0 0 0 0 0 1\n100.1 0 0 0 0 0 0 1\n");
  EXPECT_EQ(configureError({{"path", dir.path().string()}})
                .rfind((dir / "trajectory.txt").string() + ":2: stamp goes backwards", 0),
            0u);
}

}  // namespace
}  // namespace strata::drivers
