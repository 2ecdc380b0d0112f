// LogOddsGrid2D: an unbounded 2D occupancy grid that stores each cell's belief as log-odds, the
// representation of Lin et al. (JISE 2012), section 2.2, after Thrun, Burgard and Fox,
// "Probabilistic Robotics", ch. 9.
//
// The update of a cell observed by a measurement z_t is the paper's eq. (2):
//   l_t = l_{t-1} + log(p(m | z_t) / (1 - p(m | z_t))) - l_0
// where the middle term is the inverse sensor model (l_occ for a cell that holds a beam's end
// point, l_free for a cell the beam passed through) and l_0 = log(p(m) / (1 - p(m))) is the prior,
// 0 for p(m) = 0.5. The probability is recovered by eq. (3):
//   P = e^l / (1 + e^l)
// and a cell is an obstacle when P > 0.5 (l > 0). After every update l is clamped to
// [l_min, l_max] so that a cell seen thousands of times can still change its mind within a few
// scans (the clamping of OctoMap, Hornung et al. 2013).
//
// Contract
// - Cells are addressed by integer world indices: cell (i, j) covers
//   [i * resolution, (i + 1) * resolution) x [j * resolution, (j + 1) * resolution) in the map
//   frame. Indices never change when the grid grows, so a cell keeps its world coordinates.
// - Storage covers a rectangular window of cells that grows on demand (growToContain(), or any
//   update outside it) by at least doubling the grown side, so growing costs O(1) amortised per
//   cell ever stored. Cells never observed hold no log-odds (known() is false); reading one outside
//   the window is allowed and answers "unknown".
// - Updates are grouped in rounds (one per scan): beginRound() opens one; within it, a cell takes
//   at most one update, and the first one wins. Inserting every hit before any miss therefore
//   makes hits win over misses (the habit of Cartographer's probability grid). Before the first
//   beginRound() every update applies.
// - Options are validated by the constructor (std::invalid_argument naming the option):
//   resolution > 0, l_occ > 0, l_free < 0, l_min < 0 < l_max.
// - Not thread-safe; one writer.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "strata/messages.h"

namespace strata::mapping {

struct CellIndex {
  int x = 0;
  int y = 0;
  bool operator==(const CellIndex& o) const { return x == o.x && y == o.y; }
};

class LogOddsGrid2D {
 public:
  struct Options {
    double resolution = 0.05;  // metres per cell side
    float l_occ = 0.85f;       // inverse sensor model at a beam's end point (log-odds)
    float l_free = -0.4f;      // inverse sensor model along the beam (log-odds)
    float l_min = -2.0f;       // clamping bounds (log-odds); OctoMap's 0.12 / 0.97
    float l_max = 3.5f;
  };
  // Log-odds of the prior p(m) = 0.5: eq. (2)'s l_0.
  static constexpr float kPriorLogOdds = 0.f;

  explicit LogOddsGrid2D(const Options& options);

  const Options& options() const { return options_; }
  double resolution() const { return options_.resolution; }

  // The cell that holds the map-frame point (x, y).
  CellIndex cellAt(double x, double y) const {
    // The same arithmetic as traverseRay(), so a ray ends exactly in the cell that holds its end.
    const double inv_res = 1.0 / options_.resolution;
    return {static_cast<int>(std::floor(x * inv_res)), static_cast<int>(std::floor(y * inv_res))};
  }
  // The map-frame coordinates of a cell's lower-left corner.
  Eigen::Vector2d cellCorner(CellIndex c) const;

  // Opens a new update round: every cell may again take one update.
  void beginRound();
  // Applies eq. (2) with the inverse sensor model l_occ (hit) or l_free (miss) to cell c, unless
  // c was already updated in this round. Returns whether it updated.
  bool updateHit(CellIndex c) { return update(c, options_.l_occ); }
  bool updateMiss(CellIndex c) { return update(c, options_.l_free); }

  // Makes the storage window cover [lo, hi] (inclusive), growing if needed.
  void growToContain(CellIndex lo, CellIndex hi);

  // The fast path of an inserter that knows a whole scan's cell rectangle [lo, hi] before it
  // updates: growToContain(lo, hi), then markObserved(lo, hi) where the scan updates cells at
  // the rectangle's extremes (a laser scan: its origin and every ray's end), then any number of
  // updateHitInside / updateMissInside on cells of the rectangle. The same update as
  // updateHit / updateMiss without the window check or the bookkeeping per cell (a UTM-30LX
  // scan updates some 10^5 cells).
  void markObserved(CellIndex lo, CellIndex hi) {
    known_min_ = {std::min(known_min_.x, lo.x), std::min(known_min_.y, lo.y)};
    known_max_ = {std::max(known_max_.x, hi.x), std::max(known_max_.y, hi.y)};
  }
  bool updateHitInside(CellIndex c) { return updateInside(offset(c), options_.l_occ); }
  bool updateMissInside(CellIndex c) { return updateInside(offset(c), options_.l_free); }

  bool known(CellIndex c) const;
  // Log-odds of c; kPriorLogOdds for a cell never observed.
  float logOdds(CellIndex c) const;
  // Eq. (3), or msg::OccupancyGrid2D::kUnknown for a cell never observed.
  float probability(CellIndex c) const;
  // Paper: obstacle when P > 0.5, i.e. l > 0.
  bool obstacle(CellIndex c) const { return known(c) && logOdds(c) > 0.f; }

  // Whether any cell was ever observed; if so, the smallest cell rectangle holding them all.
  bool empty() const { return known_max_.x < known_min_.x; }
  CellIndex knownMin() const { return known_min_; }
  CellIndex knownMax() const { return known_max_; }

  // The observed part of the map as a message (cropped to knownMin()..knownMax(); width and
  // height 0 when empty()), probabilities by eq. (3), kUnknown where never observed.
  // header.stamp and frame_id are left to the caller.
  std::shared_ptr<msg::OccupancyGrid2D> toMessage() const;

  // Size of the storage window, for tests of the growth policy.
  int storageWidth() const { return width_; }
  int storageHeight() const { return height_; }

  // P = e^l / (1 + e^l), eq. (3).
  static float probabilityFromLogOdds(float l);
  static float logOddsFromProbability(float p);

 private:
  bool update(CellIndex c, float inverse_sensor_model);
  bool updateInside(std::size_t i, float inverse_sensor_model) {
    if (last_round_[i] == round_ && round_ != 0) return false;
    last_round_[i] = round_;
    const float previous = std::isnan(log_odds_[i]) ? kPriorLogOdds : log_odds_[i];
    // Eq. (2), then the clamp.
    log_odds_[i] =
        std::clamp(previous + inverse_sensor_model - kPriorLogOdds, options_.l_min, options_.l_max);
    return true;
  }
  bool inWindow(CellIndex c) const {
    return c.x >= origin_.x && c.y >= origin_.y && c.x < origin_.x + width_ &&
           c.y < origin_.y + height_;
  }
  std::size_t offset(CellIndex c) const {
    return static_cast<std::size_t>(c.y - origin_.y) * static_cast<std::size_t>(width_) +
           static_cast<std::size_t>(c.x - origin_.x);
  }

  Options options_;
  // Storage window: cells origin_ .. origin_ + (width_, height_) - 1, row-major.
  CellIndex origin_;
  int width_ = 0;
  int height_ = 0;
  // NaN marks a cell never observed, so that "unknown" needs no second array.
  std::vector<float> log_odds_;
  // The round in which each cell was last updated; a round counter instead of a flag array
  // means opening a round costs nothing.
  std::vector<std::uint32_t> last_round_;
  std::uint32_t round_ = 0;
  CellIndex known_min_{std::numeric_limits<int>::max(), std::numeric_limits<int>::max()};
  CellIndex known_max_{std::numeric_limits<int>::min(), std::numeric_limits<int>::min()};
};

}  // namespace strata::mapping
