#include "map_eval.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "strata/error.h"

namespace strata::eval {
namespace {

bool obstacle(float p) { return p > 0.5f; }

// The value of g at the world point (x, y), honouring its yaw: kUnknown outside.
float sampleAt(const msg::OccupancyGrid2D& g, double x, double y) {
  const double dx = x - g.origin.x, dy = y - g.origin.y;
  const double c = std::cos(g.origin.theta), s = std::sin(g.origin.theta);
  const double u = c * dx + s * dy, v = -s * dx + c * dy;  // in the grid's own axes
  const double col = std::floor(u / g.resolution), row = std::floor(v / g.resolution);
  if (!(col >= 0) || !(row >= 0) || col >= g.width || row >= g.height) {
    return msg::OccupancyGrid2D::kUnknown;
  }
  return g.at(static_cast<std::uint32_t>(col), static_cast<std::uint32_t>(row));
}

double ratio(std::size_t num, std::size_t den) {
  return den == 0 ? std::numeric_limits<double>::quiet_NaN()
                  : static_cast<double>(num) / static_cast<double>(den);
}

void checkGrid(const msg::OccupancyGrid2D& g, const char* what) {
  if (!(g.resolution > 0.0)) throw InputError(std::string(what) + " has a non-positive resolution");
  if (g.probability.size() != static_cast<std::size_t>(g.width) * g.height) {
    throw InputError(std::string(what) + " holds a cell count other than width * height");
  }
}

}  // namespace

MapEvalResult evaluateMap(const msg::OccupancyGrid2D& map, const msg::OccupancyGrid2D& truth,
                          const msg::OccupancyGrid2D* mask) {
  checkGrid(map, "the evaluated map");
  checkGrid(truth, "the ground truth");
  if (mask != nullptr) checkGrid(*mask, "the mask map");
  MapEvalResult r;
  r.masked = mask != nullptr;
  const msg::OccupancyGrid2D& counted = mask != nullptr ? *mask : map;
  const double c = std::cos(truth.origin.theta), s = std::sin(truth.origin.theta);
  // The GT lattice, extended to cover every cell of the counted grid: its four corners in the
  // GT's axes give the range of GT-lattice columns and rows to visit.
  long col_lo = 0, row_lo = 0, col_hi = static_cast<long>(truth.width) - 1,
       row_hi = static_cast<long>(truth.height) - 1;
  {
    const double cc = std::cos(counted.origin.theta), cs = std::sin(counted.origin.theta);
    const double w = counted.width * counted.resolution, h = counted.height * counted.resolution;
    for (const auto& [a, b] : {std::pair{0.0, 0.0}, {w, 0.0}, {0.0, h}, {w, h}}) {
      const double x = counted.origin.x + cc * a - cs * b, y = counted.origin.y + cs * a + cc * b;
      const double dx = x - truth.origin.x, dy = y - truth.origin.y;
      const double u = (c * dx + s * dy) / truth.resolution, v = (-s * dx + c * dy) / truth.resolution;
      col_lo = std::min(col_lo, static_cast<long>(std::floor(u)) - 1);
      col_hi = std::max(col_hi, static_cast<long>(std::ceil(u)) + 1);
      row_lo = std::min(row_lo, static_cast<long>(std::floor(v)) - 1);
      row_hi = std::max(row_hi, static_cast<long>(std::ceil(v)) + 1);
    }
  }
  for (long row = row_lo; row <= row_hi; ++row) {
    for (long col = col_lo; col <= col_hi; ++col) {
      const bool inside = col >= 0 && row >= 0 && col < static_cast<long>(truth.width) &&
                          row < static_cast<long>(truth.height);
      const double u = (col + 0.5) * truth.resolution, v = (row + 0.5) * truth.resolution;
      const double x = truth.origin.x + c * u - s * v, y = truth.origin.y + s * u + c * v;
      float gt = 0.f;  // outside the GT's extent: no obstacle there
      if (inside) {
        gt = truth.at(static_cast<std::uint32_t>(col), static_cast<std::uint32_t>(row));
        if (gt < 0.f) continue;  // unknown in the ground truth: nothing to score
        ++r.ground_truth_cells;
      }
      const bool gt_obstacle = obstacle(gt);
      if (gt_obstacle) ++r.ground_truth_obstacle_cells;
      const float p = sampleAt(map, x, y);
      const float known = mask != nullptr ? sampleAt(*mask, x, y) : p;
      if (known < 0.f) {
        if (inside) ++r.undiscovered_cells;
        continue;
      }
      ++r.evaluated_cells;
      if (!inside) ++r.outside_truth_cells;
      if (p < 0.f) ++r.unknown_in_mask_cells;
      const bool marked = p >= 0.f && obstacle(p);
      if (gt_obstacle) {
        ++r.true_obstacle_cells;
        ++(marked ? r.detected_obstacle_cells : r.missed_obstacle_cells);
      } else {
        ++r.true_free_cells;
        if (marked) {
          ++r.false_obstacle_cells;
          if (!inside) ++r.false_obstacle_outside_cells;
        }
      }
    }
  }
  r.detection_rate = ratio(r.detected_obstacle_cells, r.true_obstacle_cells);
  r.false_obstacle_rate = ratio(r.false_obstacle_cells, r.true_free_cells);
  r.iou = ratio(r.detected_obstacle_cells,
                r.detected_obstacle_cells + r.false_obstacle_cells + r.missed_obstacle_cells);
  return r;
}

nlohmann::json mapEvalJson(const MapEvalResult& r) {
  // NaN rates (empty denominators) become null.
  auto rate = [](double v) { return std::isnan(v) ? nlohmann::json() : nlohmann::json(v); };
  return {{"detection_rate", rate(r.detection_rate)},
          {"false_obstacle_rate", rate(r.false_obstacle_rate)},
          {"iou", rate(r.iou)},
          {"true_obstacle_cells", r.true_obstacle_cells},
          {"detected_obstacle_cells", r.detected_obstacle_cells},
          {"missed_obstacle_cells", r.missed_obstacle_cells},
          {"true_free_cells", r.true_free_cells},
          {"false_obstacle_cells", r.false_obstacle_cells},
          {"evaluated_cells", r.evaluated_cells},
          {"undiscovered_cells", r.undiscovered_cells},
          {"outside_truth_cells", r.outside_truth_cells},
          {"false_obstacle_outside_cells", r.false_obstacle_outside_cells},
          {"mask", r.masked ? "mask map" : "own known cells"},
          {"unknown_in_mask_cells", r.unknown_in_mask_cells},
          {"ground_truth_cells", r.ground_truth_cells},
          // The share of the ground truth's known cells the map (mask) knows: a map that
          // abstains where it saw little must not score well unnoticed.
          {"ground_truth_known_fraction",
           rate(ratio(r.evaluated_cells - r.outside_truth_cells, r.ground_truth_cells))},
          {"ground_truth_obstacle_cells", r.ground_truth_obstacle_cells}};
}

}  // namespace strata::eval
