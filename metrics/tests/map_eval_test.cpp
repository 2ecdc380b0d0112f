// Map evaluation: exact rates on hand-made grids, the unknown mask, alignment by world
// coordinates, and the map_server reader (PGM header, negate, thresholds, row flip), including
// maps written by io.map_writer.
#include "map_eval.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "strata/error.h"
#include "test_support.h"
#if STRATA_HAVE_PLUGINS
#include "map_writer.h"
#endif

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

class MapServerFiles : public ::testing::Test {
 protected:
  std::string write(const std::string& name, const std::string& bytes) {
    std::ofstream(dir_ / name, std::ios::binary) << bytes;
    return (dir_ / name).string();
  }
  strata::testing::TempDir tmp_{"strata_map_eval"};
  const fs::path& dir_ = tmp_.path();
};

TEST_F(MapServerFiles, ReadsHeaderCommentsThresholdsAndFlipsRows) {
  // 3 x 2 image; top row: occupied, free, unknown; bottom row: free, free, occupied.
  std::string pgm = "P5\n# written by hand\n3 2\n# maxval next\n255\n";
  pgm += std::string("\x00\xfe\xcd\xfe\xfe\x00", 6);
  write("m.pgm", pgm);
  const std::string yaml =
      write("m.yaml",
            "image: m.pgm\nresolution: 0.1\norigin: [1.0, -2.0, 0.0]\nnegate: 0\n"
            "occupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n");
  const msg::OccupancyGrid2D g = loadMapServerMap(yaml);
  EXPECT_EQ(g.width, 3u);
  EXPECT_EQ(g.height, 2u);
  EXPECT_DOUBLE_EQ(g.resolution, 0.1);
  EXPECT_DOUBLE_EQ(g.origin.x, 1.0);
  EXPECT_DOUBLE_EQ(g.origin.y, -2.0);
  // Grid row 0 is the image's bottom row.
  EXPECT_FLOAT_EQ(g.at(0, 0), 0.f);
  EXPECT_FLOAT_EQ(g.at(2, 0), 1.f);
  EXPECT_FLOAT_EQ(g.at(0, 1), 1.f);
  EXPECT_FLOAT_EQ(g.at(1, 1), 0.f);
  EXPECT_FLOAT_EQ(g.at(2, 1), kU);
  // negate: 1 reads white as occupied.
  write("n.yaml", "image: m.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nnegate: 1\n");
  const msg::OccupancyGrid2D n = loadMapServerMap((dir_ / "n.yaml").string());
  EXPECT_FLOAT_EQ(n.at(0, 1), 0.f);
  EXPECT_FLOAT_EQ(n.at(1, 1), 1.f);
  // Thresholds are honoured: with occupied_thresh 0.1, the unknown grey (p = 0.196) is occupied.
  write("t.yaml",
        "image: m.pgm\nresolution: 0.1\norigin: [0, 0, 0]\noccupied_thresh: 0.1\n"
        "free_thresh: 0.05\n");
  EXPECT_FLOAT_EQ(loadMapServerMap((dir_ / "t.yaml").string()).at(2, 1), 1.f);
}

TEST_F(MapServerFiles, MalformedFilesAreInputErrors) {
  EXPECT_THROW(loadMapServerMap((dir_ / "none.yaml").string()), InputError);
  write("p2.pgm", "P2\n1 1\n255\n0\n");
  write("p2.yaml", "image: p2.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n");
  EXPECT_THROW(loadMapServerMap((dir_ / "p2.yaml").string()), InputError);
  write("short.pgm", "P5\n4 4\n255\nab");
  write("short.yaml", "image: short.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n");
  try {
    loadMapServerMap((dir_ / "short.yaml").string());
    FAIL() << "a truncated PGM was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("16 pixels expected"), std::string::npos) << e.what();
  }
  write("wide.pgm", "P5\n1 1\n65535\n\x00\x00");
  write("wide.yaml", "image: wide.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n");
  EXPECT_THROW(loadMapServerMap((dir_ / "wide.yaml").string()), InputError);
  write("noorigin.yaml", "image: short.pgm\nresolution: 0.1\n");
  EXPECT_THROW(loadMapServerMap((dir_ / "noorigin.yaml").string()), InputError);
  write("raw.yaml", "image: short.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nmode: raw\n");
  EXPECT_THROW(loadMapServerMap((dir_ / "raw.yaml").string()), InputError);
}

#if STRATA_HAVE_PLUGINS
TEST_F(MapServerFiles, MapsWrittenByTheMapWriterReadBack) {
  // A 3 x 2 grid with every class, at a non-zero origin.
  msg::OccupancyGrid2D m = grid(-1.5, 2.25, 0.05, 3, 2, {0.9f, 0.1f, kU, 0.5f, 0.97f, 0.0f});
  write("w.pgm", io::MapWriter::renderPgm(m, 0.65, 0.196));
  write("w.yaml", io::MapWriter::renderYaml(m, "w.pgm", 0.65, 0.196, false));
  const msg::OccupancyGrid2D g = loadMapServerMap((dir_ / "w.yaml").string());
  EXPECT_EQ(g.width, 3u);
  EXPECT_EQ(g.height, 2u);
  EXPECT_NEAR(g.origin.x, -1.5, 1e-9);
  EXPECT_NEAR(g.origin.y, 2.25, 1e-9);
  EXPECT_NEAR(g.resolution, 0.05, 1e-12);
  const std::vector<float> expected = {1.f, 0.f, kU, kU, 1.f, 0.f};  // 0.5: neither class
  for (std::size_t i = 0; i < expected.size(); ++i) EXPECT_FLOAT_EQ(g.probability[i], expected[i]);
  // Scored against itself: everything it knows is right.
  const MapEvalResult r = evaluateMap(g, g);
  EXPECT_DOUBLE_EQ(r.detection_rate, 1.0);
  EXPECT_DOUBLE_EQ(r.false_obstacle_rate, 0.0);
  EXPECT_DOUBLE_EQ(r.iou, 1.0);
  EXPECT_EQ(r.evaluated_cells, 4u);
}
#endif

}  // namespace
}  // namespace strata::eval
