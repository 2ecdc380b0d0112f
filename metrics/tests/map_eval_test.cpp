// Map evaluation: exact rates on hand-made grids, the unknown mask, alignment by world
// coordinates, and a map scored after a round trip through map_server files (the reader and
// writer themselves: formats/tests/map_server_test.cpp).
#include "map_eval.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "strata/error.h"
#include "strata/formats/map_server.h"
#include "test_support.h"

namespace strata::eval {
namespace {

namespace fs = std::filesystem;
constexpr float kU = msg::OccupancyGrid2D::kUnknown;

msg::OccupancyGrid2D grid(double ox, double oy, double res, std::uint32_t w, std::uint32_t h,
                          std::vector<float> rows_bottom_up) {
  msg::OccupancyGrid2D g;
  g.resolution = res;
  g.origin = {ox, oy, 0.0};
  g.width = w;
  g.height = h;
  g.probability = std::move(rows_bottom_up);
  return g;
}

TEST(MapEval, HandMadeGridsGiveExactRates) {
  // Ground truth, 4 x 2: obstacles at (0,0), (1,0), (2,0), (3,0); free on row 1.
  const auto gt = grid(0, 0, 1.0, 4, 2, {1, 1, 1, 1, 0, 0, 0, 0});
  // Map: detects 3 of 4 obstacles; marks one free cell an obstacle; P = 0.5 is no obstacle.
  const auto map = grid(0, 0, 1.0, 4, 2, {0.9f, 0.7f, 0.51f, 0.5f, 0.2f, 0.95f, 0.1f, 0.0f});
  const MapEvalResult r = evaluateMap(map, gt);
  EXPECT_EQ(r.evaluated_cells, 8u);
  EXPECT_EQ(r.true_obstacle_cells, 4u);
  EXPECT_EQ(r.detected_obstacle_cells, 3u);
  EXPECT_EQ(r.missed_obstacle_cells, 1u);
  EXPECT_EQ(r.true_free_cells, 4u);
  EXPECT_EQ(r.false_obstacle_cells, 1u);
  EXPECT_DOUBLE_EQ(r.detection_rate, 0.75);
  EXPECT_DOUBLE_EQ(r.false_obstacle_rate, 0.25);
  EXPECT_DOUBLE_EQ(r.iou, 3.0 / 5.0);
  const nlohmann::json j = mapEvalJson(r);
  EXPECT_DOUBLE_EQ(j["detection_rate"].get<double>(), 0.75);
  EXPECT_EQ(j["true_obstacle_cells"], 4);
  EXPECT_EQ(j["evaluated_cells"], 8);
}

TEST(MapEval, UnknownCellsAreExcluded) {
  const auto gt = grid(0, 0, 1.0, 4, 1, {1, 1, 0, 0});
  // The missed obstacle and the free cell are undiscovered: they count for nothing.
  const auto map = grid(0, 0, 1.0, 4, 1, {0.9f, kU, kU, 0.1f});
  const MapEvalResult r = evaluateMap(map, gt);
  EXPECT_EQ(r.evaluated_cells, 2u);
  EXPECT_EQ(r.undiscovered_cells, 2u);
  EXPECT_EQ(r.true_obstacle_cells, 1u);
  EXPECT_EQ(r.ground_truth_obstacle_cells, 2u);
  EXPECT_DOUBLE_EQ(r.detection_rate, 1.0);
  EXPECT_DOUBLE_EQ(r.false_obstacle_rate, 0.0);
  // Unknown ground truth is not scored either; nothing left: NaN, null in JSON.
  const auto none = evaluateMap(grid(0, 0, 1.0, 1, 1, {kU}), gt);
  EXPECT_TRUE(std::isnan(none.detection_rate));
  EXPECT_TRUE(mapEvalJson(none)["detection_rate"].is_null());
  const auto gt_unknown = evaluateMap(map, grid(0, 0, 1.0, 1, 1, {kU}));
  EXPECT_EQ(gt_unknown.ground_truth_cells, 0u);
}

TEST(MapEval, AMaskMapSetsTheCountedCellsAndTheMapsUnknownCellsScoreAsNoObstacle) {
  // GT 5 x 1: obstacles in cells 0-2, free in 3-4.
  const auto gt = grid(0, 0, 1.0, 5, 1, {1, 1, 1, 0, 0});
  // The map abstains on cells 1 and 3 and knows the rest: 2 of 2 known obstacles found, 0 of 1
  // known free cells marked (own cells: 100 %).
  const auto map = grid(0, 0, 1.0, 5, 1, {0.9f, kU, 0.8f, kU, 0.1f});
  const MapEvalResult own = evaluateMap(map, gt);
  EXPECT_FALSE(own.masked);
  EXPECT_EQ(own.evaluated_cells, 3u);
  EXPECT_DOUBLE_EQ(own.detection_rate, 1.0);
  // The mask knows cells 0-3 (cell 4 unknown; at 0.5 m resolution): cell 1 is now a
  // missed obstacle, cell 3 a correctly free one; cell 4, known in the map, is left out.
  std::vector<float> row = {0.2f, 0.2f, 0.7f, 0.7f, 0.1f, 0.1f, 0.3f, 0.3f, kU, kU};
  row.insert(row.end(), row.begin(), row.end());  // two rows: [0, 1) m in y
  const auto mask = grid(0, 0, 0.5, 10, 2, row);
  const MapEvalResult r = evaluateMap(map, gt, &mask);
  EXPECT_TRUE(r.masked);
  EXPECT_EQ(r.evaluated_cells, 4u);
  EXPECT_EQ(r.undiscovered_cells, 1u);
  EXPECT_EQ(r.unknown_in_mask_cells, 2u);
  EXPECT_EQ(r.true_obstacle_cells, 3u);
  EXPECT_EQ(r.detected_obstacle_cells, 2u);
  EXPECT_EQ(r.missed_obstacle_cells, 1u);
  EXPECT_EQ(r.true_free_cells, 1u);
  EXPECT_EQ(r.false_obstacle_cells, 0u);
  EXPECT_DOUBLE_EQ(r.detection_rate, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(r.false_obstacle_rate, 0.0);
  // The mask's own values do not matter, only whether it knows a cell.
  EXPECT_EQ(mapEvalJson(r)["mask"], "mask map");
  EXPECT_EQ(mapEvalJson(r)["unknown_in_mask_cells"], 2);
  EXPECT_EQ(mapEvalJson(own)["mask"], "own known cells");
  // A malformed mask is refused like a malformed map.
  auto bad = mask;
  bad.probability.pop_back();
  EXPECT_THROW(evaluateMap(map, gt, &bad), InputError);
}

TEST(MapEval, GridsAreAlignedByWorldCoordinates) {
  // GT: 2 x 1 cells of 1 m at x in [10, 12). The map, at 0.5 m from x = 9, covers [9, 12) and
  // is an obstacle only over [11, 12): the second GT cell's centre (11.5) falls there.
  const auto gt = grid(10, 0, 1.0, 2, 1, {1, 1});
  const auto map = grid(9, 0, 0.5, 6, 2,
                        {0.1f, 0.1f, 0.1f, 0.1f, 0.9f, 0.9f, 0.1f, 0.1f, 0.1f, 0.1f, 0.9f, 0.9f});
  const MapEvalResult r = evaluateMap(map, gt);
  // The two GT cells, and the map's free part left of the GT ([9, 10), centre 9.5): no obstacle.
  EXPECT_EQ(r.evaluated_cells, 3u);
  EXPECT_EQ(r.outside_truth_cells, 1u);
  EXPECT_EQ(r.detected_obstacle_cells, 1u);
  EXPECT_EQ(r.false_obstacle_cells, 0u);
  EXPECT_DOUBLE_EQ(r.detection_rate, 0.5);
  // A map that does not reach the GT: the GT is undiscovered, and its own two obstacles lie
  // where the GT says nothing is.
  const MapEvalResult apart = evaluateMap(grid(0, 0, 1.0, 2, 1, {1, 1}), gt);
  EXPECT_EQ(apart.undiscovered_cells, 2u);
  EXPECT_EQ(apart.evaluated_cells, 2u);
  EXPECT_EQ(apart.false_obstacle_cells, 2u);
  EXPECT_EQ(apart.false_obstacle_outside_cells, 2u);
}

TEST(MapEval, KnownCellsOutsideTheGroundTruthAreFreeAndCounted) {
  // GT: a 2 x 2 room at [0, 2)^2 with one obstacle. The map covers [-1, 3) x [0, 2): it finds the
  // obstacle and paints two obstacles outside the room (x in [-1, 0) and [2, 3)), one of them
  // unknown in a mask.
  const auto gt = grid(0, 0, 1.0, 2, 2, {1, 0, 0, 0});
  const auto map = grid(-1, 0, 1.0, 4, 2, {0.9f, 0.9f, 0.1f, 0.1f, kU, 0.1f, 0.1f, 0.9f});
  const MapEvalResult r = evaluateMap(map, gt);
  EXPECT_EQ(r.ground_truth_cells, 4u);
  EXPECT_EQ(r.evaluated_cells, 7u);  // 4 in the room, 3 known outside it
  EXPECT_EQ(r.outside_truth_cells, 3u);
  EXPECT_EQ(r.true_obstacle_cells, 1u);
  EXPECT_EQ(r.detected_obstacle_cells, 1u);
  EXPECT_EQ(r.true_free_cells, 6u);
  EXPECT_EQ(r.false_obstacle_cells, 2u);
  EXPECT_EQ(r.false_obstacle_outside_cells, 2u);
  EXPECT_DOUBLE_EQ(r.false_obstacle_rate, 2.0 / 6.0);
  EXPECT_EQ(mapEvalJson(r)["false_obstacle_outside_cells"], 2);
  // With a mask, the mask's known cells outside the GT count, the map's value there decides.
  const auto mask = grid(-1, 0, 1.0, 4, 2, {0, 0, 0, 0, 0, 0, 0, kU});
  const MapEvalResult m = evaluateMap(map, gt, &mask);
  EXPECT_EQ(m.outside_truth_cells, 3u);  // (-1, 0), (2, 0), (-1, 1); (2, 1) unknown in the mask
  EXPECT_EQ(m.false_obstacle_outside_cells, 1u);
  EXPECT_EQ(m.unknown_in_mask_cells, 1u);
}

TEST(MapEval, MapSavedAsMapServerFilesScoresByItsClasses) {
  // A 3 x 2 grid with every class, at a non-zero origin, saved and read back: P = 0.5 lies
  // between map_server's thresholds and comes back unknown.
  strata::testing::TempDir tmp("strata_map_eval");
  const msg::OccupancyGrid2D m = grid(-1.5, 2.25, 0.05, 3, 2, {0.9f, 0.1f, kU, 0.5f, 0.97f, 0.0f});
  formats::saveMapServerMap(tmp / "w", m, formats::MapServerParams{});
  const msg::OccupancyGrid2D g = formats::loadMapServerMap(tmp / "w.yaml").grid;
  const std::vector<float> expected = {1.f, 0.f, kU, kU, 1.f, 0.f};
  ASSERT_EQ(g.probability.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) EXPECT_FLOAT_EQ(g.probability[i], expected[i]);
  // Scored against the live grid: the cell at P = 0.5 is no obstacle in either.
  const MapEvalResult live = evaluateMap(m, g);
  EXPECT_DOUBLE_EQ(live.detection_rate, 1.0);
  EXPECT_DOUBLE_EQ(live.false_obstacle_rate, 0.0);
  EXPECT_EQ(live.evaluated_cells, 4u);
  // Scored against itself: everything it knows is right.
  const MapEvalResult r = evaluateMap(g, g);
  EXPECT_DOUBLE_EQ(r.detection_rate, 1.0);
  EXPECT_DOUBLE_EQ(r.false_obstacle_rate, 0.0);
  EXPECT_DOUBLE_EQ(r.iou, 1.0);
  EXPECT_EQ(r.evaluated_cells, 4u);
}

}  // namespace
}  // namespace strata::eval
