// Map evaluation: the obstacle detection rate of Lin et al. (JISE 2012), section 4.2 / Table 1
// (laser 48.45 %, stereo 78.71 %, fused 80.12 %), with the false-obstacle rate and the IoU of the
// obstacle sets. Saved maps are read with strata::formats::loadMapServerMap()
// (strata/formats/map_server.h).
//
// Metric rules (evaluateMap())
// - The ground truth is the reference lattice: every ground-truth cell that is occupied or free
//   (unknown GT cells are skipped) is looked up in the evaluated map at the GT cell's centre, in
//   world coordinates (both grids' origins, resolutions and yaws honoured). Counting in GT cells
//   makes "true obstacle cells" what the words say, whatever the map's resolution.
// - Every known cell of the evaluated map counts, also outside the GT's extent: the GT lattice is
//   extended over the whole counted map (or mask), and a cell outside the GT's extent holds no
//   obstacle (DESIGN.md, Table 1). An obstacle a map paints behind a room's walls is a false
//   obstacle (outside_truth_cells, false_obstacle_outside_cells), not silently ignored.
// - Counted only where the evaluated map is not unknown (the paper: "discovered" cells): a GT
//   cell whose centre falls on an unknown map cell, or outside the map, is left out and counted
//   as undiscovered.
// - With a mask map (evaluateMap()'s third argument), the counted cells are instead those the
//   mask is not unknown at; the evaluated map's own unknown cells inside them are scored as
//   "not an obstacle" (a missed obstacle, or a correctly free cell) and counted in
//   unknown_in_mask_cells. Maps of one run are compared this way over the same cells: give the
//   fused map as the mask, whose known cells are the union of what every sensor discovered.
//   Without it each map is scored over its own known cells, so two maps are ranked on two
//   different sets of cells (a map that abstains where it is unsure scores high on a small
//   mask).
// - The map marks an obstacle where P > 0.5 (the paper's rule, section 2.2).
// - detection_rate = TP / (TP + FN): true obstacle cells marked obstacle, over true obstacle
//   cells (evaluated). false_obstacle_rate = FP / (FP + TN): free GT cells marked obstacle, over
//   free GT cells (evaluated). iou = TP / (TP + FP + FN). A rate whose denominator is 0 is NaN
//   (null in JSON).
//
// Saved maps
// - A saved map is scored by its trinary classes: io.map_writer writes P > occupied_thresh (0.65)
//   as occupied and 0.196 <= P <= 0.65 as unknown, so cells with 0.5 < P <= 0.65 read back
//   unknown, and `strata eval map` on a saved map can differ slightly from eval.detection on the
//   live grid of the same run (paper room: 55.63 % vs 55.64 % fused).
#pragma once

#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>

#include "strata/messages.h"

namespace strata::eval {

struct MapEvalResult {
  std::size_t ground_truth_cells = 0;           // known GT cells
  std::size_t ground_truth_obstacle_cells = 0;  // all GT obstacles, discovered or not
  std::size_t evaluated_cells = 0;              // known GT cells over a known map (mask) cell
  std::size_t undiscovered_cells = 0;           // known GT cells over unknown map (mask)
  std::size_t unknown_in_mask_cells = 0;        // evaluated, but unknown in the map (mask only)
  std::size_t outside_truth_cells = 0;          // evaluated, outside the GT's extent (free)
  std::size_t false_obstacle_outside_cells = 0; // FP among those
  bool masked = false;                          // counted over a mask map's known cells
  std::size_t true_obstacle_cells = 0;          // TP + FN
  std::size_t true_free_cells = 0;              // FP + TN
  std::size_t detected_obstacle_cells = 0;      // TP
  std::size_t missed_obstacle_cells = 0;        // FN
  std::size_t false_obstacle_cells = 0;         // FP
  double detection_rate = 0.0;
  double false_obstacle_rate = 0.0;
  double iou = 0.0;
};

// `map`: probabilities, kUnknown where unknown. `truth`: the same (1 occupied, 0 free), e.g. from
// formats::loadMapServerMap(); a GT cell is an obstacle where P > 0.5. `mask` (optional): count
// the cells known in it instead of those known in `map` (see the rules above).
MapEvalResult evaluateMap(const msg::OccupancyGrid2D& map, const msg::OccupancyGrid2D& truth,
                          const msg::OccupancyGrid2D* mask = nullptr);

// The figures as one JSON object (detection_rate, false_obstacle_rate, iou and the counts).
nlohmann::json mapEvalJson(const MapEvalResult& r);

}  // namespace strata::eval
