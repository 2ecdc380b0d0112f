// Tests of the driver.carmen stage under StageRunner (its own schema and defaults; no runtime,
// no plugin loader).
#include "carmen_driver.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "strata/testing.h"

namespace strata::drivers {
namespace {

namespace fs = std::filesystem;
using strata::testing::StageRunner;

const fs::path kMitClf = STRATA_MIT_CSAIL_CLF;
const fs::path kVariants = STRATA_CARMEN_VARIANTS_DIR;

#define SKIP_WITHOUT(path) \
  if (!fs::exists(path)) GTEST_SKIP() << "data not found: " << (path)

StageRunner makeRunner(nlohmann::json params) {
  return StageRunner::of<CarmenDriver>(std::move(params));
}

// Runs a driver to the end the way the runtime does: configure, produce until false, finish.
StageRunner runToEnd(nlohmann::json params) {
  auto runner = makeRunner(std::move(params));
  runner.produceAll();
  runner.finish();
  return runner;
}

fs::path writeTemp(const std::string& text) {
  static int n = 0;
  const fs::path p = fs::temp_directory_path() /
                     ("carmen_driver_" + std::to_string(getpid()) + "_" + std::to_string(n++));
  std::ofstream(p) << text;
  return p;
}

TEST(CarmenDriverSchema, IsDraft7WithDefaultsAndNoExtraKeys) {
  std::ifstream in(STRATA_DRIVERS_SCHEMA);
  const nlohmann::json schema = nlohmann::json::parse(in);
  EXPECT_EQ(schema["$schema"], "http://json-schema.org/draft-07/schema#");
  EXPECT_EQ(schema["additionalProperties"], false);
  EXPECT_EQ(schema["required"], nlohmann::json::array({"path"}));
  EXPECT_EQ(schema["properties"]["laser"]["default"], "front");
  EXPECT_EQ(schema["properties"]["strict"]["default"], false);
  EXPECT_EQ(schema["properties"]["odom_from_laser"]["default"], "auto");
}

TEST(CarmenDriver, MitCsailScansAndOdometryFromLaserLines) {
  SKIP_WITHOUT(kMitClf);
  auto runner = makeRunner({{"path", kMitClf.string()}, {"odom_from_laser", true}});
  const CarmenDriver& driver = runner.as<CarmenDriver>();
  EXPECT_GE(driver.progress(), 0.0);
  EXPECT_LT(driver.progress(), 0.5);
  runner.produceAll();
  runner.finish();
  EXPECT_DOUBLE_EQ(driver.progress(), 1.0);

  const auto scans = runner.outputs(CarmenDriver::kScan);
  const auto odom = runner.outputs(CarmenDriver::kOdom);
  ASSERT_EQ(scans.size(), 1988u);
  ASSERT_EQ(odom.size(), 1988u);
  EXPECT_EQ(runner.counter("scans"), 1988);
  EXPECT_EQ(runner.counter("stamps_backwards"), 0);
  EXPECT_EQ(runner.counter("malformed_lines"), 0);

  const msg::LaserScan& s = *scans.front();
  EXPECT_EQ(s.header.frame_id, "base_laser");
  EXPECT_EQ(s.header.stamp, 1134864629895182000);
  ASSERT_EQ(s.ranges.size(), 361u);
  EXPECT_FLOAT_EQ(s.angle_min, static_cast<float>(-M_PI / 2));
  EXPECT_FLOAT_EQ(s.angle_increment, static_cast<float>(M_PI / 360));
  EXPECT_NEAR(s.angleMax(), M_PI / 2, 1e-5);
  EXPECT_FLOAT_EQ(s.range_max, 80.f);
  // SICK no-return readings stay in place, as max-range misses that are not valid hits.
  EXPECT_FLOAT_EQ(s.ranges[24], 81.91f);
  EXPECT_FALSE(s.valid(24));
  EXPECT_TRUE(s.valid(0));

  EXPECT_EQ(odom.front()->header.frame_id, "odom");
  EXPECT_EQ(odom.front()->child_frame_id, "base_link");
  EXPECT_EQ(odom.front()->header.stamp, s.header.stamp);
  EXPECT_DOUBLE_EQ(odom.front()->pose.x, 576.536523);
  EXPECT_DOUBLE_EQ(odom.front()->pose.theta, -2.255213);
  for (std::size_t i = 1; i < scans.size(); ++i) {
    ASSERT_LE(scans[i - 1]->header.stamp, scans[i]->header.stamp);
  }
}

TEST(CarmenDriver, IntelCorrectedKeepsFileOrderAndCountsBackwardStamps) {
  const fs::path p = kVariants / "intel-corrected.log.gz";
  SKIP_WITHOUT(p);
  auto runner = runToEnd({{"path", p.string()}});
  EXPECT_EQ(runner.count(CarmenDriver::kScan.name), 910u);
  EXPECT_EQ(runner.count(CarmenDriver::kOdom.name), 14541u);
  // Counted with awk over the IPC stamps in file order: 4 FLASER and 1498 ODOM steps back.
  EXPECT_EQ(runner.counter("stamps_backwards"), 1502);
  EXPECT_EQ(runner.counter("unknown_messages"), 910);  // NEFF
  const auto scans = runner.outputs(CarmenDriver::kScan);
  EXPECT_EQ(scans.front()->ranges.size(), 180u);
  EXPECT_NEAR(scans.front()->angleMax(), 89 * M_PI / 180, 1e-5);
  EXPECT_NE(runner.log().find("stamps went backwards"), std::string::npos);
}

// The default odom_from_laser "auto": MIT CSAIL (FLASER lines only) gets the laser lines'
// odometry, one per scan; a log whose ODOM lines come first keeps them.
TEST(CarmenDriver, OdomFromLaserAutoReadsWhereTheLogKeepsItsOdometry) {
  SKIP_WITHOUT(kMitClf);
  auto mit = runToEnd({{"path", kMitClf.string()}, {"laser", "auto"}});
  EXPECT_EQ(mit.count(CarmenDriver::kScan.name), 1988u);
  EXPECT_EQ(mit.count(CarmenDriver::kOdom.name), 1988u);
  EXPECT_NE(mit.log().find("odom_from_laser auto: the laser lines come first"), std::string::npos)
      << mit.log();
  EXPECT_EQ(mit.log().find("no ODOM lines"), std::string::npos) << mit.log();
  const fs::path log = writeTemp(
      "ODOM 0.0 0.0 0.0 0.0 0.0 0.0 1.0 host 1.0\n"
      "FLASER 3 1.0 1.0 1.0 5.0 5.0 0.5 9.0 9.0 0.5 1.1 host 1.1\n"
      "ODOM 0.1 0.0 0.0 0.0 0.0 0.0 1.2 host 1.2\n");
  auto runner = runToEnd({{"path", log.string()}});
  fs::remove(log);
  ASSERT_EQ(runner.count(CarmenDriver::kOdom.name), 2u);
  EXPECT_NEAR(runner.outputs(CarmenDriver::kOdom).back()->pose.x, 0.1, 1e-12);
  EXPECT_NE(runner.log().find("odometry from the ODOM lines"), std::string::npos) << runner.log();
}

TEST(CarmenDriver, LaserChoiceAutoAndRear) {
  SKIP_WITHOUT(kMitClf);
  {
    auto runner =
        runToEnd({{"path", kMitClf.string()}, {"laser", "auto"}, {"odom_from_laser", false}});
    EXPECT_EQ(runner.count(CarmenDriver::kScan.name), 1988u);
    EXPECT_EQ(runner.count(CarmenDriver::kOdom.name), 0u);
    EXPECT_NE(runner.log().find("auto picked the FLASER stream"), std::string::npos);
    EXPECT_NE(runner.log().find("no ODOM lines, so no odometry was emitted; odom_from_laser"),
              std::string::npos);
  }
  {
    auto runner = runToEnd({{"path", kMitClf.string()}, {"laser", "rear"}});
    EXPECT_EQ(runner.count(CarmenDriver::kScan.name), 0u);
    EXPECT_NE(runner.log().find("no scans"), std::string::npos);
  }
}

TEST(CarmenDriver, RobotLaser1GeometryAndRangeMaxComeFromTheLine) {
  const fs::path p = writeTemp(
      "FLASER 2 1 2 0 0 0 0 0 0 0.5 h 0.5\n"
      "ROBOTLASER1 0 -2.0 4.0 0.02 30.0 0.01 1 3 1.0 2.0 30.0 3 10 20 30 "
      "1.1 2.2 0.3 1.0 2.0 0.25 0.5 -0.1 0.4 0.2 0.0 1.0 h 1.0\n");
  {
    auto runner =
        runToEnd({{"path", p.string()}, {"laser", "robotlaser1"}, {"odom_from_laser", true}});
    const auto scans = runner.outputs(CarmenDriver::kScan);
    ASSERT_EQ(scans.size(), 1u);
    EXPECT_FLOAT_EQ(scans[0]->angle_min, -2.0f);
    EXPECT_FLOAT_EQ(scans[0]->angle_increment, 0.02f);
    EXPECT_FLOAT_EQ(scans[0]->range_max, 30.0f);
    EXPECT_FALSE(scans[0]->valid(2));  // 30.0 = max range: a miss
    EXPECT_EQ(scans[0]->intensities, (std::vector<float>{10.f, 20.f, 30.f}));
    const auto odom = runner.outputs(CarmenDriver::kOdom);
    ASSERT_EQ(odom.size(), 1u);
    EXPECT_DOUBLE_EQ(odom[0]->pose.x, 1.0);
    EXPECT_DOUBLE_EQ(odom[0]->pose.theta, 0.25);
    EXPECT_DOUBLE_EQ(odom[0]->vx, 0.5);
    EXPECT_DOUBLE_EQ(odom[0]->wz, -0.1);
  }
  {
    auto runner = runToEnd({{"path", p.string()}, {"laser", "auto"}, {"range_max", 20.0}});
    const auto scans = runner.outputs(CarmenDriver::kScan);
    ASSERT_EQ(scans.size(), 1u);  // auto picked FLASER, the first laser line
    EXPECT_EQ(scans[0]->ranges.size(), 2u);
    EXPECT_FLOAT_EQ(scans[0]->range_max, 20.0f);
  }
  fs::remove(p);
}

TEST(CarmenDriver, FlaserGeometryOverrides) {
  const fs::path p = writeTemp("FLASER 5 1 2 3 4 5 0 0 0 0 0 0 0.5 h 0.5\n");
  {
    auto runner = runToEnd({{"path", p.string()}, {"fov", M_PI}});
    const auto s = runner.outputs(CarmenDriver::kScan).at(0);
    EXPECT_FLOAT_EQ(s->angle_increment, static_cast<float>(M_PI / 4));
    EXPECT_FLOAT_EQ(s->angle_min, static_cast<float>(-M_PI / 2));
  }
  {
    auto runner = runToEnd({{"path", p.string()}, {"fov", 1.0}, {"angle_min", 0.0}});
    const auto s = runner.outputs(CarmenDriver::kScan).at(0);
    EXPECT_FLOAT_EQ(s->angle_min, 0.f);
    EXPECT_FLOAT_EQ(s->angleMax(), 1.f);
  }
  fs::remove(p);
}

TEST(CarmenDriver, MalformedLinesWarnAndCountOrFailWhenStrict) {
  const fs::path p = writeTemp(
      "ODOM 1 2 3 0 0 0 1.0 h 1.0\n"
      "FLASER 3 1 2 0 0 0 0 0 0 2.0 h 2.0\n"
      "ODOM 1 2 3 0 0 0 3.0 h 3.0\n");
  {
    auto runner = runToEnd({{"path", p.string()}});
    EXPECT_EQ(runner.count(CarmenDriver::kOdom.name), 2u);
    EXPECT_EQ(runner.count(CarmenDriver::kScan.name), 0u);
    EXPECT_EQ(runner.counter("malformed_lines"), 1);
    const std::string log = runner.log();
    EXPECT_NE(log.find(p.string() + ":2: FLASER declares 3 ranges"), std::string::npos) << log;
    EXPECT_NE(log.find("1 malformed lines skipped"), std::string::npos) << log;
  }
  {
    auto runner = makeRunner({{"path", p.string()}, {"strict", true}});
    EXPECT_TRUE(runner.produce());  // line 1
    try {
      runner.produce();
      FAIL() << "expected InputError";
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()).rfind(p.string() + ":2: ", 0), 0u) << e.what();
    }
  }
  fs::remove(p);
}

TEST(CarmenDriver, ConfigureRejectsMissingFileAndBadRanges) {
  const std::string missing = "/nonexistent/strata/log.clf";
  try {
    makeRunner({{"path", missing}});
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
  }
  SKIP_WITHOUT(kMitClf);
  EXPECT_THROW(makeRunner({{"path", kMitClf.string()}, {"range_min", 5.0}, {"range_max", 4.0}}),
               InputError);
}

}  // namespace
}  // namespace strata::drivers
