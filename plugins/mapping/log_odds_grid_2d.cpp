#include "log_odds_grid_2d.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace strata::mapping {
namespace {

constexpr float kNeverObserved = std::numeric_limits<float>::quiet_NaN();
// Smallest side of a fresh window: a few metres at usual resolutions, so the first scans of a run
// do not each trigger a growth.
constexpr int kMinSide = 64;

// The new [origin, origin + size) along one axis that covers [lo, hi] and the old window
// [old_origin, old_origin + old_size). The side at least doubles when it must grow, and the slack
// goes to the side(s) that needed it, where exploration is heading.
void growAxis(int lo, int hi, int old_origin, int old_size, int* origin, int* size) {
  const bool was_empty = old_size == 0;
  const int need_lo = was_empty ? lo : std::min(lo, old_origin);
  const int need_hi = was_empty ? hi : std::max(hi, old_origin + old_size - 1);
  const int need = need_hi - need_lo + 1;
  if (!was_empty && need <= old_size) {
    *origin = old_origin;
    *size = old_size;
    return;
  }
  const int new_size = std::max({need, 2 * old_size, kMinSide});
  const int slack = new_size - need;
  const bool left = was_empty || lo < old_origin;
  const bool right = was_empty || hi > old_origin + old_size - 1;
  int before = 0;
  if (left && right) {
    before = slack / 2;
  } else if (left) {
    before = slack;
  }
  *origin = need_lo - before;
  *size = new_size;
}

}  // namespace

LogOddsGrid2D::LogOddsGrid2D(const Options& options) : options_(options) {
  if (!(options_.resolution > 0.0) || !std::isfinite(options_.resolution)) {
    throw std::invalid_argument("resolution must be > 0, got " +
                                std::to_string(options_.resolution));
  }
  if (!(options_.l_occ > 0.f)) {
    throw std::invalid_argument("l_occ must be > 0 (a hit must raise the occupancy), got " +
                                std::to_string(options_.l_occ));
  }
  if (!(options_.l_free < 0.f)) {
    throw std::invalid_argument("l_free must be < 0 (a miss must lower the occupancy), got " +
                                std::to_string(options_.l_free));
  }
  if (!(options_.l_min < 0.f) || !(options_.l_max > 0.f)) {
    throw std::invalid_argument("clamping needs l_min < 0 < l_max, got [" +
                                std::to_string(options_.l_min) + ", " +
                                std::to_string(options_.l_max) + "]");
  }
}

Eigen::Vector2d LogOddsGrid2D::cellCorner(CellIndex c) const {
  return {c.x * options_.resolution, c.y * options_.resolution};
}

void LogOddsGrid2D::beginRound() {
  ++round_;
  if (round_ == 0) {
    // Wrapped after 2^32 rounds: forget the old marks so no cell looks updated already.
    std::fill(last_round_.begin(), last_round_.end(), 0u);
    round_ = 1;
  }
}

void LogOddsGrid2D::growToContain(CellIndex lo, CellIndex hi) {
  int ox, w, oy, h;
  growAxis(lo.x, hi.x, origin_.x, width_, &ox, &w);
  growAxis(lo.y, hi.y, origin_.y, height_, &oy, &h);
  if (ox == origin_.x && oy == origin_.y && w == width_ && h == height_) return;
  std::vector<float> cells(static_cast<std::size_t>(w) * static_cast<std::size_t>(h),
                           kNeverObserved);
  std::vector<std::uint32_t> rounds(cells.size(), 0u);
  for (int row = 0; row < height_; ++row) {
    const std::size_t from = static_cast<std::size_t>(row) * static_cast<std::size_t>(width_);
    const std::size_t to =
        static_cast<std::size_t>(origin_.y + row - oy) * static_cast<std::size_t>(w) +
        static_cast<std::size_t>(origin_.x - ox);
    std::copy_n(log_odds_.begin() + from, width_, cells.begin() + to);
    std::copy_n(last_round_.begin() + from, width_, rounds.begin() + to);
  }
  log_odds_ = std::move(cells);
  last_round_ = std::move(rounds);
  origin_ = {ox, oy};
  width_ = w;
  height_ = h;
}

bool LogOddsGrid2D::update(CellIndex c, float inverse_sensor_model) {
  if (!inWindow(c)) growToContain(c, c);
  if (!updateInside(offset(c), inverse_sensor_model)) return false;
  markObserved(c, c);
  return true;
}

bool LogOddsGrid2D::known(CellIndex c) const {
  return inWindow(c) && !std::isnan(log_odds_[offset(c)]);
}

float LogOddsGrid2D::logOdds(CellIndex c) const {
  return known(c) ? log_odds_[offset(c)] : kPriorLogOdds;
}

float LogOddsGrid2D::probability(CellIndex c) const {
  return known(c) ? probabilityFromLogOdds(log_odds_[offset(c)]) : msg::OccupancyGrid2D::kUnknown;
}

float LogOddsGrid2D::probabilityFromLogOdds(float l) {
  // 1 - 1 / (1 + e^l) is eq. (3) rearranged so that large |l| cannot overflow to inf / inf.
  return 1.f - 1.f / (1.f + std::exp(l));
}

float LogOddsGrid2D::logOddsFromProbability(float p) { return std::log(p / (1.f - p)); }

std::shared_ptr<msg::OccupancyGrid2D> LogOddsGrid2D::toMessage() const {
  auto m = std::make_shared<msg::OccupancyGrid2D>();
  m->resolution = options_.resolution;
  if (empty()) {
    m->origin = {0.0, 0.0, 0.0};
    return m;
  }
  const Eigen::Vector2d corner = cellCorner(known_min_);
  m->origin = {corner.x(), corner.y(), 0.0};
  m->width = static_cast<std::uint32_t>(known_max_.x - known_min_.x + 1);
  m->height = static_cast<std::uint32_t>(known_max_.y - known_min_.y + 1);
  m->probability.resize(static_cast<std::size_t>(m->width) * m->height);
  for (std::uint32_t row = 0; row < m->height; ++row) {
    for (std::uint32_t col = 0; col < m->width; ++col) {
      const CellIndex c{known_min_.x + static_cast<int>(col), known_min_.y + static_cast<int>(row)};
      m->probability[static_cast<std::size_t>(row) * m->width + col] = probability(c);
    }
  }
  return m;
}

}  // namespace strata::mapping
