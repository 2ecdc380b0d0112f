// map.grid2d through a fake StageContext: pose lookup (exact, interpolated, held, too old),
// laser_pose, publish_every, params checks.
#include "grid2d_mapper.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "fake_stage_context.h"
#include "mapping_test_util.h"

namespace strata::mapping {
namespace {

using strata::testing::FakeStageContext;
using testing::poseInput;
constexpr Time kSec = kNanosPerSecond;

std::unique_ptr<FakeStageContext> makeContext(nlohmann::json params = nlohmann::json::object()) {
  auto ctx = std::make_unique<FakeStageContext>(std::move(params));
  ctx->declareInput("scan", msg::LaserScan::kTypeName, true);
  ctx->declareInput("pose", msg::Pose2D::kTypeName, true);
  ctx->declareOutput("map", msg::OccupancyGrid2D::kTypeName);
  return ctx;
}

// One beam along the laser's +x axis.
Input scanInput(const FakeStageContext& ctx, Time stamp, float range) {
  auto s = std::make_shared<msg::LaserScan>();
  s->header.stamp = stamp;
  s->header.frame_id = "base_laser";
  s->range_min = 0.1f;
  s->range_max = 20.f;
  s->ranges = {range};
  return Input(ctx.inputIndex("scan"), std::move(s));
}

TEST(Grid2DMapperSchema, DefaultsMatchTheGridOptions) {
  std::ifstream in(STRATA_MAPPING_SCHEMA);
  const nlohmann::json schema = nlohmann::json::parse(in);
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
  auto ctx = makeContext();
  Grid2DMapper m;
  m.configure(*ctx);
  // SLAM order: the scan reaches the map first, its pose (same stamp) right after.
  m.process(scanInput(*ctx, 1 * kSec, 1.0f));
  EXPECT_EQ(ctx->counterValue("scans_inserted"), 0);  // held: no pose yet
  m.process(poseInput(*ctx, 1 * kSec, {0.025, 0.025, 0.0}));
  EXPECT_EQ(ctx->counterValue("scans_inserted"), 1);
  EXPECT_EQ(ctx->count("map"), 0u);  // publish_every = 0: only at finish
  m.finish();
  ASSERT_EQ(ctx->count("map"), 1u);
  const auto map = ctx->messages<msg::OccupancyGrid2D>("map").front();
  EXPECT_EQ(map->header.stamp, 1 * kSec);
  EXPECT_EQ(map->header.frame_id, "map");
  EXPECT_EQ(map->width, 21u);
  EXPECT_EQ(map->height, 1u);
  EXPECT_NEAR(map->origin.x, 0.0, 1e-12);
  EXPECT_NEAR(map->at(20, 0), std::exp(0.85) / (1 + std::exp(0.85)), 1e-6);
  EXPECT_NEAR(map->at(3, 0), std::exp(-0.4) / (1 + std::exp(-0.4)), 1e-6);
}

TEST(Grid2DMapper, InterpolatesThePoseBetweenStamps) {
  auto ctx = makeContext();
  Grid2DMapper m;
  m.configure(*ctx);
  m.process(poseInput(*ctx, 0, {0.0, 0.025, 0.0}));
  m.process(scanInput(*ctx, 1 * kSec, 1.02f));  // newer than every pose: held
  EXPECT_EQ(ctx->counterValue("scans_inserted"), 0);
  m.process(poseInput(*ctx, 2 * kSec, {2.0, 0.025, 0.0}));
  EXPECT_EQ(ctx->counterValue("scans_inserted"), 1);
  const LogOddsGrid2D& g = *m.grid();
  // At t = 1 s the robot is at x = 1.0 (midway), so the beam ends at x = 2.02, not 1.02 / 3.02.
  EXPECT_TRUE(g.obstacle(g.cellAt(2.02, 0.025)));
  EXPECT_FALSE(g.obstacle(g.cellAt(1.02, 0.025)));
  EXPECT_FALSE(g.known(g.cellAt(3.02, 0.025)));
  EXPECT_FALSE(g.known(g.cellAt(0.9, 0.025)));  // the ray starts at x = 1.0
  EXPECT_TRUE(g.known(g.cellAt(1.01, 0.025)));
}

TEST(Grid2DMapper, LaserPoseParamPlacesTheSensor) {
  auto ctx = makeContext({{"laser_pose", {0.5, 0.0, M_PI / 2}}});
  Grid2DMapper m;
  m.configure(*ctx);
  m.process(poseInput(*ctx, 0, {1.02, 1.02, M_PI / 2}));  // robot facing +y
  m.process(scanInput(*ctx, 0, 1.0f));
  const LogOddsGrid2D& g = *m.grid();
  // Laser at (1.02, 1.52) facing -x (pi/2 + pi/2): the beam ends at (0.02, 1.52).
  EXPECT_TRUE(g.obstacle(g.cellAt(0.02, 1.52)));
  EXPECT_FALSE(g.obstacle(g.cellAt(1.02, 1.52)));
  EXPECT_TRUE(g.known(g.cellAt(0.9, 1.52)));
  EXPECT_FALSE(g.known(g.cellAt(1.52, 1.02)));  // where a laser_pose of 0 would have looked
}

TEST(Grid2DMapper, ScansOlderThanEveryPoseAreCountedAndSkipped) {
  auto ctx = makeContext();
  Grid2DMapper m;
  m.configure(*ctx);
  m.process(scanInput(*ctx, 1 * kSec, 1.0f));
  m.process(poseInput(*ctx, 5 * kSec, {0.0, 0.0, 0.0}));
  EXPECT_EQ(ctx->counterValue("scans_too_old"), 1);
  EXPECT_EQ(ctx->counterValue("scans_inserted"), 0);
  m.process(scanInput(*ctx, 6 * kSec, 1.0f));  // after the last pose: held to the end
  m.finish();
  EXPECT_EQ(ctx->counterValue("scans_without_pose"), 1);
  EXPECT_EQ(ctx->count("map"), 0u);  // nothing inserted, nothing emitted
  EXPECT_NE(ctx->logText().find("no scan was inserted"), std::string::npos) << ctx->logText();
}

TEST(Grid2DMapper, PublishEveryNScans) {
  auto ctx = makeContext({{"publish_every", 2}});
  Grid2DMapper m;
  m.configure(*ctx);
  for (int i = 0; i < 5; ++i) {
    m.process(poseInput(*ctx, i * kSec, {0.1 * i, 0.0, 0.0}));
    m.process(scanInput(*ctx, i * kSec, 1.0f));
  }
  EXPECT_EQ(ctx->count("map"), 2u);
  m.finish();
  const auto maps = ctx->messages<msg::OccupancyGrid2D>("map");
  ASSERT_EQ(maps.size(), 3u);
  EXPECT_EQ(maps[0]->header.stamp, 1 * kSec);
  EXPECT_EQ(maps[1]->header.stamp, 3 * kSec);
  EXPECT_EQ(maps[2]->header.stamp, 4 * kSec);
  EXPECT_LT(maps[0]->width, maps[2]->width);  // the map grew with the robot
}

TEST(Grid2DMapper, OutOfOrderPosesAreIgnored) {
  auto ctx = makeContext();
  Grid2DMapper m;
  m.configure(*ctx);
  m.process(poseInput(*ctx, 2 * kSec, {0.0, 0.0, 0.0}));
  m.process(poseInput(*ctx, 1 * kSec, {5.0, 0.0, 0.0}));
  EXPECT_EQ(ctx->counterValue("poses_out_of_order"), 1);
}

TEST(Grid2DMapper, RejectsParamsTheSchemaCannotRelate) {
  for (const auto& bad : {nlohmann::json{{"l_occ", 4.0}, {"l_max", 3.5}},
                          nlohmann::json{{"l_free", -2.5}, {"l_min", -2.0}}}) {
    auto ctx = makeContext(bad);
    Grid2DMapper m;
    EXPECT_THROW(m.configure(*ctx), InputError) << bad.dump();
  }
}

}  // namespace
}  // namespace strata::mapping
