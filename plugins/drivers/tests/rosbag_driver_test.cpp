// Tests of the driver.rosbag stage under StageRunner: the Intel bag end to end
// (counts, stamps against the relations file, geometry, summary) and the checks on topics,
// types, md5sums and malformed messages, on synthetic bags.
#include "rosbag_driver.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>

#include "rosbag_test_bag.h"
#include "strata/testing.h"

namespace strata::drivers {
namespace {

namespace fs = std::filesystem;
using formats::RosbagWriter;
using strata::testing::StageRunner;

const fs::path kIntelBag = STRATA_INTEL_BAG;
const fs::path kIntelRelations = STRATA_INTEL_RELATIONS;

#define SKIP_WITHOUT(path) \
  if (!fs::exists(path)) GTEST_SKIP() << "data not found: " << (path)

// A driver configured on `params` (the schema's defaults filled in, as users get them), with
// the outputs wired as asked.
StageRunner makeRunner(nlohmann::json params, bool scan = true, bool odom = true, bool image = true,
                       bool tf = false) {
  StageRunner::Options options;
  if (!scan) options.unconnected.insert(RosbagDriver::kScan.name);
  if (!odom) options.unconnected.insert(RosbagDriver::kOdom.name);
  if (!image) options.unconnected.insert(RosbagDriver::kImage.name);
  if (!tf) options.unconnected.insert(RosbagDriver::kTf.name);
  return StageRunner::of<RosbagDriver>(std::move(params), std::move(options));
}

void runToEnd(StageRunner& runner) {
  runner.produceAll();
  runner.finish();
}

StageRunner runToEnd(nlohmann::json params, bool scan = true, bool odom = true, bool image = true,
                     bool tf = false) {
  auto runner = makeRunner(std::move(params), scan, odom, image, tf);
  runToEnd(runner);
  return runner;
}

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

TEST(RosbagDriverSchema, IsDraft7WithDefaultsAndNoExtraKeys) {
  std::ifstream in(STRATA_ROSBAG_SCHEMA);
  const nlohmann::json schema = nlohmann::json::parse(in);
  EXPECT_EQ(schema["$schema"], "http://json-schema.org/draft-07/schema#");
  EXPECT_EQ(schema["additionalProperties"], false);
  EXPECT_EQ(schema["required"], nlohmann::json::array({"path"}));
  const auto& p = schema["properties"];
  EXPECT_EQ(p["scan_topic"]["default"], "/scan");
  EXPECT_EQ(p["odom_topic"]["default"], "/odom");
  EXPECT_EQ(p["tf_topic"]["default"], "/tf");
  EXPECT_EQ(p["odom_from_tf"]["default"], "auto");
  EXPECT_EQ(p["odom_from_tf"]["enum"], nlohmann::json::array({"auto", true, false}));
  EXPECT_EQ(p["odom_frame"]["default"], "odom");
  EXPECT_EQ(p["base_frame"]["default"], "base_link");
  EXPECT_EQ(p["image_topics"]["default"], nlohmann::json::array());
  EXPECT_EQ(p["strict"]["default"], false);
}

TEST(RosbagDriver, IntelScansOdometryAndTheirStamps) {
  SKIP_WITHOUT(kIntelBag);
  auto runner = makeRunner({{"path", kIntelBag.string()}});
  const RosbagDriver& driver = runner.as<RosbagDriver>();
  EXPECT_DOUBLE_EQ(driver.progress(), 0.0);
  runToEnd(runner);
  EXPECT_DOUBLE_EQ(driver.progress(), 1.0);

  const auto scans = runner.outputs(RosbagDriver::kScan);
  const auto odom = runner.outputs(RosbagDriver::kOdom);
  ASSERT_EQ(scans.size(), 13631u);
  ASSERT_EQ(odom.size(), 26915u);
  EXPECT_EQ(runner.counter("scans"), 13631);
  EXPECT_EQ(runner.counter("odometry"), 26915);
  EXPECT_EQ(runner.counter("malformed_messages"), 0);
  EXPECT_EQ(runner.counter("bag_warnings"), 0);

  // Geometry: 180 beams over -90..+90 deg (the bag's conversion spreads them over 179 gaps),
  // frame from the header.
  for (const auto& s : scans) ASSERT_EQ(s->ranges.size(), 180u);
  EXPECT_EQ(scans[0]->header.frame_id, "laser");
  EXPECT_NEAR(scans[0]->angle_min, -M_PI / 2, 1e-6);
  EXPECT_NEAR(scans[0]->angleMax(), M_PI / 2, 1e-5);
  EXPECT_NEAR(scans[0]->angle_increment, M_PI / 179, 1e-6);
  EXPECT_EQ(odom[0]->header.frame_id, "odom");
  EXPECT_EQ(odom[0]->child_frame_id, "base_link");

  // Bag order kept: the data README counts 631 scan stamps that go backwards.
  std::size_t scan_backwards = 0;
  for (std::size_t i = 1; i < scans.size(); ++i) {
    scan_backwards += scans[i]->header.stamp < scans[i - 1]->header.stamp ? 1 : 0;
  }
  EXPECT_EQ(scan_backwards, 631u);
  EXPECT_GE(runner.counter("stamps_backwards"), 631);

  // Every timestamp of the relations file is a scan's header stamp, to 1 ms.
  std::vector<Time> stamps;
  for (const auto& s : scans) stamps.push_back(s->header.stamp);
  std::sort(stamps.begin(), stamps.end());
  std::ifstream rel(kIntelRelations);
  ASSERT_TRUE(rel) << kIntelRelations;
  std::string line;
  std::size_t checked = 0, relations = 0;
  while (std::getline(rel, line)) {
    std::istringstream in(line);
    double t1 = 0, t2 = 0;
    if (!(in >> t1 >> t2)) continue;
    ++relations;
    for (const double t : {t1, t2}) {
      const Time ns = fromSeconds(t);
      const auto it = std::lower_bound(stamps.begin(), stamps.end(), ns);
      Time best = std::numeric_limits<Time>::max();
      if (it != stamps.end()) best = std::min(best, *it - ns);
      if (it != stamps.begin()) best = std::min(best, ns - *std::prev(it));
      ASSERT_LE(best, 1'000'000) << "relation stamp " << std::fixed << t << " matches no scan";
      ++checked;
    }
  }
  EXPECT_EQ(relations, 2984u);
  EXPECT_EQ(checked, 2 * 2984u);
}

TEST(RosbagDriver, IntelScanPortAloneCountsItsBackwardsStamps) {
  SKIP_WITHOUT(kIntelBag);
  auto runner = runToEnd({{"path", kIntelBag.string()}}, true, false, false);
  EXPECT_EQ(runner.count(RosbagDriver::kScan.name), 13631u);
  EXPECT_EQ(runner.count(RosbagDriver::kOdom.name), 0u);
  EXPECT_EQ(runner.counter("stamps_backwards"), 631);
  EXPECT_NE(runner.log().find("631 header stamps went backwards"), std::string::npos);
}

TEST(RosbagDriver, IntelSummaryComesFromTheIndex) {
  SKIP_WITHOUT(kIntelBag);
  EXPECT_TRUE(RosbagDriver().summary().is_null());  // before configure()
  auto runner = makeRunner({{"path", kIntelBag.string()}});
  const nlohmann::json s = runner.as<RosbagDriver>().summary();
  EXPECT_EQ(s["format"], "ROS bag 2.0");
  EXPECT_EQ(s["compression"], "bz2");
  EXPECT_EQ(s["chunks"], 45);
  EXPECT_EQ(s["indexed"], true);
  ASSERT_EQ(s["topics"].size(), 4u);
  EXPECT_EQ(s["topics"][0]["name"], "/odom");
  EXPECT_EQ(s["topics"][0]["type"], "nav_msgs/Odometry");
  EXPECT_EQ(s["topics"][0]["messages"], 26915);
  EXPECT_EQ(s["topics"][1]["name"], "/scan");
  EXPECT_EQ(s["topics"][1]["type"], "sensor_msgs/LaserScan");
  EXPECT_EQ(s["topics"][1]["messages"], 13631);
  EXPECT_LT(s["topics"][1]["first"].get<double>(), s["topics"][1]["last"].get<double>());
  EXPECT_NEAR(s["duration"].get<double>(), s["end"].get<double>() - s["start"].get<double>(), 1e-6);
  EXPECT_GT(s["duration"].get<double>(), 2600.0);
  EXPECT_EQ(runner.count(RosbagDriver::kScan.name), 0u);  // summarising played nothing
}

TEST(RosbagDriver, IntelOdometryFromTf) {
  SKIP_WITHOUT(kIntelBag);
  auto runner =
      runToEnd({{"path", kIntelBag.string()}, {"odom_from_tf", true}}, false, true, false);
  const auto odom = runner.outputs(RosbagDriver::kOdom);
  // Intel's /tf carries one odom -> base_link transform per /odom message.
  ASSERT_EQ(odom.size(), 26915u);
  EXPECT_EQ(odom[0]->header.frame_id, "odom");
  EXPECT_EQ(odom[0]->child_frame_id, "base_link");
}

// A bz2 bag of scans, transforms and (with_odom) odometry in two chunks; its path, and where
// its chunks are.
struct SyntheticBag {
  fs::path path;
  std::vector<RosbagWriter::ChunkLayout> chunks;
};
SyntheticBag syntheticBag(const std::string& tag, bool with_odom = true,
                          const std::string& scan_md5 = kRosLaserScan.md5sum,
                          const std::string& scan_type = kRosLaserScan.name) {
  SyntheticBag bag{testbag::tempPath(tag), {}};
  RosbagWriter::Options options;
  options.compression = "bz2";
  RosbagWriter w(bag.path, options);
  const auto scan = w.addConnection(testbag::connectionOf("/scan", scan_type, scan_md5));
  const auto tf = w.addConnection(testbag::connectionOf("/tf", kRosTfMessage));
  std::uint32_t odom = 0;
  if (with_odom) odom = w.addConnection(testbag::connectionOf("/odom", kRosOdometry));
  for (std::uint32_t i = 0; i < 6; ++i) {
    const Time t = 100 * kNanosPerSecond + i * 50'000'000LL;
    w.write(scan, t, testbag::laserScan(i, t, {1.f, 2.f, 3.f}));
    w.write(tf, t, testbag::tfMessage(t, "/odom", "/base_link", 0.1 * i, 0.0, 0.05 * i));
    if (with_odom) w.write(odom, t, testbag::odometry(i, t, 0.1 * i, 0.0, 0.05 * i));
    if (i == 2) w.closeChunk();
  }
  w.close();
  bag.chunks = w.chunks();
  return bag;
}

TEST(RosbagDriver, OdomFromTfAutoWhenTheBagHasNoOdomTopic) {
  const fs::path path = syntheticBag("tfodom", false).path;
  auto runner = runToEnd({{"path", path.string()}}, true, true, false, true);
  const auto odom = runner.outputs(RosbagDriver::kOdom);
  ASSERT_EQ(odom.size(), 6u);
  EXPECT_NEAR(odom[4]->pose.x, 0.4, 1e-12);
  EXPECT_NEAR(odom[4]->pose.theta, 0.2, 1e-12);
  EXPECT_EQ(odom[4]->header.stamp, 100 * kNanosPerSecond + 4 * 50'000'000LL);
  EXPECT_EQ(runner.count(RosbagDriver::kTf.name), 6u);
  const auto tf = runner.outputs(RosbagDriver::kTf);
  EXPECT_EQ(tf[1]->header.frame_id, "/odom");
  EXPECT_EQ(tf[1]->child_frame_id, "/base_link");
  EXPECT_NEAR(tf[1]->transform.translation().x(), 0.1, 1e-12);
  EXPECT_NE(runner.log().find("odom: from the odom -> base_link transforms on /tf"),
            std::string::npos)
      << runner.log();

  // odom_from_tf: false keeps the odom port silent.
  auto off = runToEnd({{"path", path.string()}, {"odom_from_tf", false}});
  EXPECT_EQ(off.count(RosbagDriver::kOdom.name), 0u);
  EXPECT_EQ(off.count(RosbagDriver::kScan.name), 6u);
  fs::remove(path);
}

TEST(RosbagDriver, WrongMd5OrTypeIsAnInputErrorNamingTheTopic) {
  const fs::path path = syntheticBag("md5", true, "0123456789abcdef0123456789abcdef").path;
  const std::string e = errorOf([&] { makeRunner({{"path", path.string()}}); });
  EXPECT_NE(e.find("topic '/scan'"), std::string::npos) << e;
  EXPECT_NE(e.find("expected sensor_msgs/LaserScan (md5sum 90c7ef2dc6895d81024acba2ac42f369)"),
            std::string::npos)
      << e;
  EXPECT_NE(e.find("the bag has sensor_msgs/LaserScan (md5sum 0123456789abcdef0123456789abcdef)"),
            std::string::npos)
      << e;

  const fs::path path2 = syntheticBag("type", true, kRosOdometry.md5sum, kRosOdometry.name).path;
  const std::string e2 = errorOf([&] { makeRunner({{"path", path2.string()}}); });
  EXPECT_NE(e2.find("topic '/scan'"), std::string::npos) << e2;
  EXPECT_NE(e2.find("the bag has nav_msgs/Odometry"), std::string::npos) << e2;
  fs::remove(path);
  fs::remove(path2);
}

TEST(RosbagDriver, ConfiguredTopicMissingListsTheBagsTopics) {
  const fs::path path = syntheticBag("missing").path;
  const std::string e = errorOf([&] {
    makeRunner({{"path", path.string()}, {"scan_topic", "/base_scan"}});
  });
  EXPECT_NE(e.find("'/base_scan' is not in the bag"), std::string::npos) << e;
  EXPECT_NE(e.find("/odom, /scan, /tf"), std::string::npos) << e;
  EXPECT_NE(errorOf([&] {
              makeRunner({{"path", path.string()}, {"image_topics", {"/camera/image"}}});
            }).find("'/camera/image' is not in the bag"),
            std::string::npos);
  // Topics switched off with "" are simply not played.
  auto none = runToEnd({{"path", path.string()}, {"scan_topic", ""}});
  EXPECT_EQ(none.count(RosbagDriver::kScan.name), 0u);
  EXPECT_EQ(none.count(RosbagDriver::kOdom.name), 6u);
  fs::remove(path);
}

TEST(RosbagDriver, ShortLaserScanIsAnErrorNamingTopicAndIndex) {
  const fs::path path = testbag::tempPath("short");
  {
    RosbagWriter::Options options;
    options.compression = "lz4";
    RosbagWriter w(path, options);
    const auto scan = w.addConnection(testbag::connectionOf("/scan", kRosLaserScan));
    for (std::uint32_t i = 0; i < 4; ++i) {
      std::string payload = testbag::laserScan(i, (i + 1) * kNanosPerSecond, {1.f, 2.f});
      if (i == 2) payload.resize(payload.size() - 7);
      w.write(scan, (i + 1) * kNanosPerSecond, payload);
    }
    w.close();
  }
  auto runner = runToEnd({{"path", path.string()}});
  EXPECT_EQ(runner.count(RosbagDriver::kScan.name), 3u);
  EXPECT_EQ(runner.counter("malformed_messages"), 1);
  EXPECT_NE(runner.log().find(path.string() + ": topic /scan message #2"), std::string::npos)
      << runner.log();
  EXPECT_NE(runner.log().find("payload too short"), std::string::npos) << runner.log();

  auto strict = makeRunner({{"path", path.string()}, {"strict", true}});
  const std::string e = errorOf([&] { strict.produceAll(); });
  EXPECT_NE(e.find("topic /scan message #2"), std::string::npos) << e;
  EXPECT_EQ(strict.count(RosbagDriver::kScan.name), 2u);
  fs::remove(path);
}

TEST(RosbagDriver, ImagesRawAndCompressedOnTheImagePort) {
  const fs::path path = testbag::tempPath("images");
  RosbagWriter w(path);
  const auto raw = w.addConnection(testbag::connectionOf("/cam/raw", kRosImage));
  const auto png = w.addConnection(testbag::connectionOf("/cam/png", kRosCompressedImage));
  cv::Mat grey(3, 5, CV_8UC1, cv::Scalar(77));
  std::vector<std::uint8_t> encoded;
  ASSERT_TRUE(cv::imencode(".png", grey, encoded));
  w.write(raw, kNanosPerSecond, testbag::image(kNanosPerSecond, 4, 2, "mono8", 1, "left"));
  w.write(png, 2 * kNanosPerSecond,
          testbag::compressedImage(2 * kNanosPerSecond, "png",
                                   std::string(encoded.begin(), encoded.end()), "right"));
  w.close();
  auto runner = runToEnd({{"path", path.string()}, {"image_topics", {"/cam/raw", "/cam/png"}}});
  const auto images = runner.outputs(RosbagDriver::kImage);
  ASSERT_EQ(images.size(), 2u);
  EXPECT_EQ(images[0]->header.frame_id, "left");
  EXPECT_EQ(images[0]->image.encoding, "mono8");
  EXPECT_EQ(images[0]->image.width, 4u);
  EXPECT_EQ(images[1]->header.frame_id, "right");
  EXPECT_EQ(images[1]->image.width, 5u);
  EXPECT_EQ(images[1]->image.data[7], 77);
  // Default scan and odom topics absent: silent, not an error.
  EXPECT_EQ(runner.count(RosbagDriver::kScan.name), 0u);
  fs::remove(path);
}

TEST(RosbagDriver, TruncatedBagPlaysWhatItHasAndWarns) {
  const SyntheticBag whole = syntheticBag("whole");
  const std::string bag = testbag::readBytes(whole.path);
  const std::uint64_t cut = whole.chunks[1].data_pos + 10;  // inside the second (bz2) chunk
  const fs::path path = testbag::writeTemp(bag.substr(0, cut), "trunc");
  fs::remove(whole.path);
  auto runner = runToEnd({{"path", path.string()}});
  EXPECT_EQ(runner.count(RosbagDriver::kScan.name), 3u);  // the first chunk's
  EXPECT_EQ(runner.count(RosbagDriver::kOdom.name), 3u);
  EXPECT_NE(runner.log().find(path.string() + ": the file is cut at byte " + std::to_string(cut)),
            std::string::npos)
      << runner.log();
  EXPECT_GE(runner.counter("bag_warnings"), 1);
  const nlohmann::json s = runner.as<RosbagDriver>().summary();
  EXPECT_EQ(s["indexed"], false);
  EXPECT_EQ(s["truncated_at"], cut);
  fs::remove(path);
}

}  // namespace
}  // namespace strata::drivers
