// map.max_fuse: the higher occupancy wins, unknown only where both are unknown, over the union
// of extents of grids with different origins; the stage's emission rules (StageRunner).
#include "max_fuse.h"

#include <gtest/gtest.h>

#include "strata/testing.h"

namespace strata::mapping {
namespace {

using strata::testing::StageRunner;
constexpr float kU = msg::OccupancyGrid2D::kUnknown;

std::shared_ptr<msg::OccupancyGrid2D> grid(double ox, double oy, std::uint32_t w, std::uint32_t h,
                                           std::vector<float> cells, double res = 0.5) {
  auto g = std::make_shared<msg::OccupancyGrid2D>();
  g->resolution = res;
  g->origin = {ox, oy, 0.0};
  g->width = w;
  g->height = h;
  g->probability = std::move(cells);
  return g;
}

// The fused value at the world point (x, y).
float at(const msg::OccupancyGrid2D& g, double x, double y) {
  const auto col = static_cast<std::uint32_t>(std::floor((x - g.origin.x) / g.resolution));
  const auto row = static_cast<std::uint32_t>(std::floor((y - g.origin.y) / g.resolution));
  return g.at(col, row);
}

TEST(FuseMax, HigherOccupancyWinsAndUnknownOnlyWhereBothAre) {
  // a covers x in [0, 1.5), y in [0, 0.5); b covers x in [1.0, 2.0), y in [-0.5, 0.5).
  const auto a = grid(0.0, 0.0, 3, 1, {0.2f, kU, 0.9f});
  const auto b = grid(1.0, -0.5, 2, 2, {kU, 0.3f, 0.8f, kU});
  const auto f = fuseMax(*a, *b);
  // The union: x in [0, 2), y in [-0.5, 0.5).
  EXPECT_DOUBLE_EQ(f->origin.x, 0.0);
  EXPECT_DOUBLE_EQ(f->origin.y, -0.5);
  ASSERT_EQ(f->width, 4u);
  ASSERT_EQ(f->height, 2u);
  EXPECT_FLOAT_EQ(at(*f, 0.25, 0.25), 0.2f);  // only a knows it
  EXPECT_FLOAT_EQ(at(*f, 0.75, 0.25), kU);    // a unknown, outside b: unknown
  EXPECT_FLOAT_EQ(at(*f, 1.25, 0.25), 0.9f);  // max(0.9, 0.8)
  EXPECT_FLOAT_EQ(at(*f, 1.75, 0.25), kU);    // b unknown, outside a
  EXPECT_FLOAT_EQ(at(*f, 1.25, -0.25), kU);   // b unknown, outside a
  EXPECT_FLOAT_EQ(at(*f, 1.75, -0.25), 0.3f);
  EXPECT_FLOAT_EQ(at(*f, 0.25, -0.25), kU);  // in neither
  // The stereo table top over the laser's free: obstacle.
  const auto laser = grid(0.0, 0.0, 1, 1, {0.1f});
  const auto stereo = grid(0.0, 0.0, 1, 1, {0.7f});
  EXPECT_FLOAT_EQ(fuseMax(*laser, *stereo)->at(0, 0), 0.7f);
  EXPECT_FLOAT_EQ(fuseMax(*stereo, *laser)->at(0, 0), 0.7f);
}

TEST(FuseMax, OtherResolutionIsResampledOntoTheFirstGridsLattice) {
  const auto a = grid(0.0, 0.0, 2, 2, {0.1f, 0.1f, 0.1f, 0.1f}, 0.5);
  const auto b = grid(0.0, 0.0, 1, 1, {0.6f}, 1.0);  // one cell over all of a
  const auto f = fuseMax(*a, *b);
  EXPECT_DOUBLE_EQ(f->resolution, 0.5);
  ASSERT_EQ(f->width, 2u);
  for (float p : f->probability) EXPECT_FLOAT_EQ(p, 0.6f);
  auto rotated = grid(0.0, 0.0, 1, 1, {0.6f});
  rotated->origin.theta = 0.3;
  EXPECT_THROW(fuseMax(*a, *rotated), InputError);
}

TEST(MaxFuseStage, EmitsOnceBothArrivedAndOnEveryUpdate) {
  auto r = StageRunner::of<MaxFuse>();
  auto a = grid(0.0, 0.0, 1, 1, {0.2f});
  a->header.stamp = 5;
  a->header.frame_id = "map";
  r.push(MaxFuse::kA, a);
  EXPECT_EQ(r.count(MaxFuse::kMap.name), 0u);
  auto b = grid(0.0, 0.0, 1, 1, {0.4f});
  b->header.stamp = 7;
  r.push(MaxFuse::kB, b);
  ASSERT_EQ(r.count(MaxFuse::kMap.name), 1u);
  auto b2 = grid(0.0, 0.0, 1, 1, {0.1f});
  r.push(MaxFuse::kB, b2);
  ASSERT_EQ(r.count(MaxFuse::kMap.name), 2u);
  const auto maps = r.outputs(MaxFuse::kMap);
  EXPECT_FLOAT_EQ(maps[0]->at(0, 0), 0.4f);
  EXPECT_EQ(maps[0]->header.stamp, 7);
  EXPECT_EQ(maps[0]->header.frame_id, "map");
  EXPECT_FLOAT_EQ(maps[1]->at(0, 0), 0.2f);
  r.finish();
  EXPECT_EQ(r.count(MaxFuse::kMap.name), 2u);  // nothing new to fuse
}

TEST(MaxFuseStage, OnlyOneInputIsPassedOnAtFinish) {
  auto r = StageRunner::of<MaxFuse>();
  r.push(MaxFuse::kA, grid(0.0, 0.0, 1, 1, {0.9f}));
  r.finish();
  ASSERT_EQ(r.count(MaxFuse::kMap.name), 1u);
  EXPECT_FLOAT_EQ(r.outputs(MaxFuse::kMap)[0]->at(0, 0), 0.9f);
  EXPECT_NE(r.log().find("only input 'a'"), std::string::npos);
}

}  // namespace
}  // namespace strata::mapping
