// map.grid2d under strata::testing::StageRunner: pose lookup (exact, interpolated, held, too
// old), laser_pose, publish_every, params checks.
#include "grid2d_mapper.h"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "mapping_test_util.h"
#include "strata/testing.h"

namespace strata::mapping {
namespace {

using strata::testing::StageRunner;
constexpr Time kSec = kNanosPerSecond;

StageRunner runner(nlohmann::json params = nlohmann::json::object()) {
  return StageRunner::of<Grid2DMapper>(std::move(params));
}

void pose(StageRunner& r, Time stamp, Pose2d p) {
  testing::pushPose(r, Grid2DMapper::kPose, stamp, p);
}

// One beam along the laser's +x axis.
void scan(StageRunner& r, Time stamp, float range) {
  auto s = std::make_shared<msg::LaserScan>();
  s->header.stamp = stamp;
  s->header.frame_id = "base_laser";
  s->range_min = 0.1f;
  s->range_max = 20.f;
  s->ranges = {range};
  r.push(Grid2DMapper::kScan, s);
}

TEST(Grid2DMapperSchema, DefaultsMatchTheGridOptions) {
  const nlohmann::json schema = nlohmann::json::parse(Grid2DMapper::spec().params_schema);
  EXPECT_EQ(schema["additionalProperties"], false);
  const auto& p = schema["properties"];
  const LogOddsGrid2D::Options o;
  EXPECT_DOUBLE_EQ(p["resolution"]["default"].get<double>(), o.resolution);
  EXPECT_FLOAT_EQ(p["l_occ"]["default"].get<float>(), o.l_occ);
  EXPECT_FLOAT_EQ(p["l_free"]["default"].get<float>(), o.l_free);
  EXPECT_FLOAT_EQ(p["l_min"]["default"].get<float>(), o.l_min);
  EXPECT_FLOAT_EQ(p["l_max"]["default"].get<float>(), o.l_max);
  EXPECT_EQ(p["publish_every"]["default"], 0);
  EXPECT_EQ(p["max_free_range"]["default"], 5.0);
  EXPECT_EQ(p["laser_pose"]["default"], nlohmann::json::array({0.0, 0.0, 0.0}));
}

TEST(Grid2DMapper, ExactPosePerScanAndMapAtFinish) {
  auto r = runner();
  // SLAM order: the scan reaches the map first, its pose (same stamp) right after.
  scan(r, 1 * kSec, 1.0f);
  EXPECT_EQ(r.counter("scans_inserted"), 0);  // held: no pose yet
  pose(r, 1 * kSec, {0.025, 0.025, 0.0});
  EXPECT_EQ(r.counter("scans_inserted"), 1);
  EXPECT_EQ(r.count(Grid2DMapper::kMap.name), 0u);  // publish_every = 0: only at finish
  r.finish();
  ASSERT_EQ(r.count(Grid2DMapper::kMap.name), 1u);
  const auto map = r.outputs(Grid2DMapper::kMap).front();
  EXPECT_EQ(map->header.stamp, 1 * kSec);
  EXPECT_EQ(map->header.frame_id, "map");
  EXPECT_EQ(map->width, 21u);
  EXPECT_EQ(map->height, 1u);
  EXPECT_NEAR(map->origin.x, 0.0, 1e-12);
  EXPECT_NEAR(map->at(20, 0), std::exp(0.85) / (1 + std::exp(0.85)), 1e-6);
  EXPECT_NEAR(map->at(3, 0), std::exp(-0.4) / (1 + std::exp(-0.4)), 1e-6);
}

TEST(Grid2DMapper, InterpolatesThePoseBetweenStamps) {
  auto r = runner();
  pose(r, 0, {0.0, 0.025, 0.0});
  scan(r, 1 * kSec, 1.02f);  // newer than every pose: held
  EXPECT_EQ(r.counter("scans_inserted"), 0);
  pose(r, 2 * kSec, {2.0, 0.025, 0.0});
  EXPECT_EQ(r.counter("scans_inserted"), 1);
  r.finish();  // trajectory wired, publish_every 0: the grid is drawn at the end
  const LogOddsGrid2D& g = *r.as<Grid2DMapper>().grid();
  // At t = 1 s the robot is at x = 1.0 (midway), so the beam ends at x = 2.02, not 1.02 / 3.02.
  EXPECT_TRUE(g.obstacle(g.cellAt(2.02, 0.025)));
  EXPECT_FALSE(g.obstacle(g.cellAt(1.02, 0.025)));
  EXPECT_FALSE(g.known(g.cellAt(3.02, 0.025)));
  EXPECT_FALSE(g.known(g.cellAt(0.9, 0.025)));  // the ray starts at x = 1.0
  EXPECT_TRUE(g.known(g.cellAt(1.01, 0.025)));
}

// A back end moved the poses after the scans were inserted: the map emitted at finish() is
// drawn from the newest trajectory, and a scan it does not hold stays at its own pose.
TEST(Grid2DMapper, RedrawsFromTheNewestTrajectory) {
  auto r = runner();
  scan(r, 1 * kSec, 1.0f);
  pose(r, 1 * kSec, {0.025, 0.025, 0.0});
  scan(r, 2 * kSec, 1.0f);
  pose(r, 2 * kSec, {0.025, 1.025, 0.0});
  scan(r, 3 * kSec, 1.0f);
  pose(r, 3 * kSec, {0.025, 2.025, 0.0});
  auto trajectory = [](std::uint64_t revision, double shift) {
    auto t = std::make_shared<msg::Trajectory2D>();
    t->revision = revision;
    // Node 0's scan is one this stage never saw (the join must pass over it).
    t->nodes = {{500000000, {9.0, 9.0, 0.0}},
                {1 * kSec, {0.025 + shift, 0.025, 0.0}},
                {2 * kSec, {0.025 + shift, 1.025, 0.0}}};
    return t;
  };
  r.push(Grid2DMapper::kTrajectory, trajectory(2, 2.0));
  r.push(Grid2DMapper::kTrajectory, trajectory(1, 5.0));  // older: ignored
  r.finish();
  EXPECT_EQ(r.counter("rebuilds"), 1);
  const LogOddsGrid2D& g = *r.as<Grid2DMapper>().grid();
  EXPECT_TRUE(g.obstacle(g.cellAt(3.025, 0.025)));   // moved 2 m along x
  EXPECT_TRUE(g.obstacle(g.cellAt(3.025, 1.025)));
  EXPECT_FALSE(g.known(g.cellAt(1.025, 0.025)));     // where it was drawn before
  EXPECT_TRUE(g.obstacle(g.cellAt(1.025, 2.025)));   // not in the trajectory: its own pose
  EXPECT_FALSE(g.known(g.cellAt(6.025, 0.025)));     // revision 1 came late and lost
}

TEST(Grid2DMapper, LaserPoseParamPlacesTheSensor) {
  auto r = runner({{"laser_pose", {0.5, 0.0, M_PI / 2}}});
  pose(r, 0, {1.02, 1.02, M_PI / 2});  // robot facing +y
  scan(r, 0, 1.0f);
  r.finish();
  const LogOddsGrid2D& g = *r.as<Grid2DMapper>().grid();
  // Laser at (1.02, 1.52) facing -x (pi/2 + pi/2): the beam ends at (0.02, 1.52).
  EXPECT_TRUE(g.obstacle(g.cellAt(0.02, 1.52)));
  EXPECT_FALSE(g.obstacle(g.cellAt(1.02, 1.52)));
  EXPECT_TRUE(g.known(g.cellAt(0.9, 1.52)));
  EXPECT_FALSE(g.known(g.cellAt(1.52, 1.02)));  // where a laser_pose of 0 would have looked
}

TEST(Grid2DMapper, ScansOlderThanEveryPoseAreCountedAndSkipped) {
  auto r = runner();
  scan(r, 1 * kSec, 1.0f);
  pose(r, 5 * kSec, {0.0, 0.0, 0.0});
  EXPECT_EQ(r.counter("scans_too_old"), 1);
  EXPECT_EQ(r.counter("scans_inserted"), 0);
  scan(r, 6 * kSec, 1.0f);  // after the last pose: held to the end
  r.finish();
  EXPECT_EQ(r.counter("scans_without_pose"), 1);
  EXPECT_EQ(r.count(Grid2DMapper::kMap.name), 0u);  // nothing inserted, nothing emitted
  EXPECT_NE(r.log().find("no scan was inserted"), std::string::npos) << r.log();
}

TEST(Grid2DMapper, PublishEveryNScans) {
  auto r = runner({{"publish_every", 2}});
  for (int i = 0; i < 5; ++i) {
    pose(r, i * kSec, {0.1 * i, 0.0, 0.0});
    scan(r, i * kSec, 1.0f);
  }
  EXPECT_EQ(r.count(Grid2DMapper::kMap.name), 2u);
  r.finish();
  const auto maps = r.outputs(Grid2DMapper::kMap);
  ASSERT_EQ(maps.size(), 3u);
  EXPECT_EQ(maps[0]->header.stamp, 1 * kSec);
  EXPECT_EQ(maps[1]->header.stamp, 3 * kSec);
  EXPECT_EQ(maps[2]->header.stamp, 4 * kSec);
  EXPECT_LT(maps[0]->width, maps[2]->width);  // the map grew with the robot
}

TEST(Grid2DMapper, OutOfOrderPosesAreIgnored) {
  auto r = runner();
  pose(r, 2 * kSec, {0.0, 0.0, 0.0});
  pose(r, 1 * kSec, {5.0, 0.0, 0.0});
  EXPECT_EQ(r.counter("poses_out_of_order"), 1);
}

TEST(Grid2DMapper, RejectsParamsTheSchemaCannotRelate) {
  for (const auto& bad : {nlohmann::json{{"l_occ", 4.0}, {"l_max", 3.5}},
                          nlohmann::json{{"l_free", -2.5}, {"l_min", -2.0}}}) {
    EXPECT_THROW(runner(bad), InputError) << bad.dump();
  }
}

}  // namespace
}  // namespace strata::mapping
