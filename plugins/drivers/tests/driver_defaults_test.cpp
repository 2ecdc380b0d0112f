// Every driver reads its params from the schema's defaults alone: configured on its required
// params only, each stage starts, and its schema declares a default for every other param (or
// says what leaving it unset means, as driver.carmen's geometry overrides do). What a stage
// emits on {} is checked against the schema's defaults where it shows them.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "carmen_driver.h"
#include "dataset_driver.h"
#include "rosbag_driver.h"
#include "rosbag_test_bag.h"
#include "stereo_fixtures.h"
#include "stereo_sequence_driver.h"
#include "strata/testing.h"

namespace strata::drivers {
namespace {

namespace fs = std::filesystem;
using strata::testing::StageRunner;
using strata::testing::TempDir;
using strata::testing::writeSequence;
using strata::testing::writeText;

// The schema's non-required properties without a default, which must then say in their
// description what "Unset" means.
std::vector<std::string> undocumentedOptionals(const StageSpec& spec) {
  const nlohmann::json schema = nlohmann::json::parse(spec.params_schema);
  const nlohmann::json required = schema.value("required", nlohmann::json::array());
  std::vector<std::string> out;
  for (const auto& [key, property] : schema.at("properties").items()) {
    if (std::find(required.begin(), required.end(), key) != required.end()) continue;
    if (property.contains("default")) continue;
    if (property.value("description", "").find("Unset:") != std::string::npos) continue;
    out.push_back(key);
  }
  return out;
}

nlohmann::json schemaDefault(const StageSpec& spec, const std::string& key) {
  return nlohmann::json::parse(spec.params_schema).at("properties").at(key).at("default");
}

const std::string kLog = "FLASER 3 2.0 2.5 3.0 0 0 0 0 0 0 100.0 host 100.0\n";

TEST(DriverStages, EverySchemaDefaultIsWhatTheStageReadsFromEmptyParams) {
  TempDir dir("driver_defaults");

  {
    writeText(dir / "log.clf", kLog);
    const StageSpec spec = CarmenDriver::spec();
    EXPECT_TRUE(undocumentedOptionals(spec).empty());
    auto runner = StageRunner::of<CarmenDriver>({{"path", (dir / "log.clf").string()}});
    runner.produceAll();
    runner.finish();
    const auto scans = runner.outputs(CarmenDriver::kScan);
    ASSERT_EQ(scans.size(), 1u);  // laser: front
    EXPECT_EQ(schemaDefault(spec, "laser"), "front");
    EXPECT_EQ(scans[0]->header.frame_id, schemaDefault(spec, "frame_id"));
    EXPECT_EQ(scans[0]->range_min, schemaDefault(spec, "range_min").get<float>());
  }
  {
    writeSequence(dir / "seq", 3, 16, 12);
    const StageSpec spec = StereoSequenceDriver::spec();
    EXPECT_TRUE(undocumentedOptionals(spec).empty());
    auto runner = StageRunner::of<StereoSequenceDriver>({{"path", (dir / "seq").string()}});
    runner.produceAll();
    runner.finish();
    // start 0, stride 1, max_frames -1: every frame; color false: grey.
    const auto frames = runner.outputs(StereoSequenceDriver::kStereo);
    ASSERT_EQ(frames.size(), 3u);
    EXPECT_EQ(schemaDefault(spec, "color"), false);
    EXPECT_EQ(frames[0]->left.encoding, "mono8");
  }
  {
    writeText(dir / "dataset" / "scan.clf", kLog);
    writeSequence(dir / "dataset" / "stereo", 2, 16, 12);
    const StageSpec spec = DatasetDriver::spec();
    EXPECT_TRUE(undocumentedOptionals(spec).empty());
    auto runner = StageRunner::of<DatasetDriver>({{"path", (dir / "dataset").string()}});
    runner.produceAll();
    runner.finish();
    // laser auto picks FLASER without ROBOTLASER1; stereo true, stereo_stride 1: both frames.
    EXPECT_EQ(runner.count(DatasetDriver::kScan.name), 1u);
    EXPECT_EQ(schemaDefault(spec, "stereo"), true);
    EXPECT_EQ(runner.count(DatasetDriver::kStereo.name), 2u);
  }
  {
    const fs::path bag = testbag::tempPath("defaults");
    {
      formats::RosbagWriter w(bag);
      const auto scan = w.addConnection(testbag::connectionOf("/scan", kRosLaserScan));
      w.write(scan, kNanosPerSecond, testbag::laserScan(0, kNanosPerSecond, {1.f, 2.f}));
    }  // the destructor closes the bag
    const StageSpec spec = RosbagDriver::spec();
    EXPECT_TRUE(undocumentedOptionals(spec).empty());
    auto runner = StageRunner::of<RosbagDriver>({{"path", bag.string()}});
    runner.produceAll();
    runner.finish();
    // scan_topic /scan is played; the default odom and tf topics, absent, only stay silent.
    EXPECT_EQ(schemaDefault(spec, "scan_topic"), "/scan");
    EXPECT_EQ(runner.count(RosbagDriver::kScan.name), 1u);
    EXPECT_EQ(runner.count(RosbagDriver::kOdom.name), 0u);
    fs::remove(bag);
  }
}

}  // namespace
}  // namespace strata::drivers
