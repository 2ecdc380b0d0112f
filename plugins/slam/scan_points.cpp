#include "scan_points.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>

#include "strata/error.h"

namespace strata::slam {

ScanPointsOptions scanPointsOptions(const Params& p) {
  ScanPointsOptions o;
  const auto v = p.get<std::vector<double>>("laser_pose");
  if (v.size() != 3) throw InputError("param 'laser_pose': expected [x, y, theta]");
  o.laser_pose = {v[0], v[1], v[2]};
  o.min_range = p.get<double>("min_range");
  o.max_range = p.get<double>("max_range");
  if (o.min_range >= o.max_range) throw InputError("param 'min_range' must be below 'max_range'");
  return o;
}

void readPair(const Params& p, const std::string& key, double out[2]) {
  const auto v = p.get<std::vector<double>>(key);
  if (v.size() != 2) throw InputError("param '" + key + "': expected [base, per unit]");
  out[0] = v[0];
  out[1] = v[1];
}

namespace {

// cos and sin of every beam's angle for the last scan geometry seen on this thread: the scans
// of one laser share one, and the front end and the pose graph each turn every scan into points
// (at 40 Hz and 1081 beams the cosines and sines were a twentieth of the run).
const std::vector<Eigen::Vector2d>& beamDirections(const msg::LaserScan& scan) {
  thread_local float angle_min = 0.f, increment = 0.f;
  thread_local std::vector<Eigen::Vector2d> directions;
  if (directions.size() != scan.ranges.size() || angle_min != scan.angle_min ||
      increment != scan.angle_increment) {
    angle_min = scan.angle_min;
    increment = scan.angle_increment;
    directions.resize(scan.ranges.size());
    for (std::size_t i = 0; i < directions.size(); ++i) {
      // Angles in double: a float angle_min + i * increment loses ~1e-5 rad over 360 beams.
      const double a = static_cast<double>(scan.angle_min) +
                       static_cast<double>(i) * static_cast<double>(scan.angle_increment);
      directions[i] = {std::cos(a), std::sin(a)};
    }
  }
  return directions;
}

}  // namespace

Points2d scanToPoints(const msg::LaserScan& scan, const ScanPointsOptions& options) {
  Points2d out;
  out.reserve(scan.ranges.size());
  const std::vector<Eigen::Vector2d>& directions = beamDirections(scan);
  for (std::size_t i = 0; i < scan.ranges.size(); ++i) {
    if (!scan.valid(i)) continue;
    const double r = scan.ranges[i];
    if (r < options.min_range || r > options.max_range) continue;
    out.push_back(options.laser_pose *
                  Eigen::Vector2d(r * directions[i].x(), r * directions[i].y()));
  }
  return out;
}

double beamSpacing(const Points2d& points) {
  double spacing = 0.0;
  for (std::size_t i = 1; i < points.size(); ++i) {
    const double a = std::abs(normalizeAngle(std::atan2(points[i].y(), points[i].x()) -
                                             std::atan2(points[i - 1].y(), points[i - 1].x())));
    if (a > 1e-5 && (spacing == 0.0 || a < spacing)) spacing = a;
  }
  return spacing;
}

Points2d estimateNormals(const Points2d& points, double max_neighbor_distance, int half_window) {
  const int n = static_cast<int>(points.size());
  const double spacing = beamSpacing(points);
  Points2d normals(points.size(), Eigen::Vector2d::Zero());
  for (int i = 0; i < n; ++i) {
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    Eigen::Matrix2d outer = Eigen::Matrix2d::Zero();
    int count = 0;
    const double range = points[i].norm();
    for (int j = std::max(0, i - half_window); j <= std::min(n - 1, i + half_window); ++j) {
      const double gate = neighborGate(max_neighbor_distance, range, spacing, std::abs(j - i));
      if ((points[j] - points[i]).squaredNorm() > gate * gate) continue;
      sum += points[j];
      outer += points[j] * points[j].transpose();
      ++count;
    }
    normals[i] = lineNormal(sum, outer, count);
  }
  return normals;
}

Eigen::Vector2d lineNormal(const Eigen::Vector2d& sum, const Eigen::Matrix2d& outer, int count) {
  if (count < 3) return Eigen::Vector2d::Zero();
  const Eigen::Vector2d mean = sum / count;
  const Eigen::Matrix2d cov = outer / count - mean * mean.transpose();
  // Closed-form eigen decomposition of a symmetric 2x2 matrix.
  const double a = cov(0, 0), b = cov(0, 1), c = cov(1, 1);
  const double half_trace = 0.5 * (a + c);
  const double disc = std::sqrt(std::max(0.0, 0.25 * (a - c) * (a - c) + b * b));
  const double l_small = half_trace - disc, l_big = half_trace + disc;
  if (l_big <= 0.0 || l_small > 0.1 * l_big) return Eigen::Vector2d::Zero();
  // Eigenvector of l_small: (b, l_small - a) or (l_small - c, b), whichever is better
  // conditioned.
  Eigen::Vector2d v(b, l_small - a);
  if (v.squaredNorm() < 1e-20) v = Eigen::Vector2d(l_small - c, b);
  if (v.squaredNorm() < 1e-20) v = a <= c ? Eigen::Vector2d(1, 0) : Eigen::Vector2d(0, 1);
  return v.normalized();
}

Points2d voxelFilter(const Points2d& points, double cell) {
  if (points.empty() || cell <= 0.0) return points;
  std::vector<std::pair<std::uint64_t, int>> keyed;
  keyed.reserve(points.size());
  for (int i = 0; i < static_cast<int>(points.size()); ++i) {
    const auto ix = static_cast<std::int64_t>(std::floor(points[i].x() / cell)) + (1 << 30);
    const auto iy = static_cast<std::int64_t>(std::floor(points[i].y() / cell)) + (1 << 30);
    keyed.emplace_back((static_cast<std::uint64_t>(ix) << 32) | static_cast<std::uint64_t>(iy), i);
  }
  std::sort(keyed.begin(), keyed.end());
  Points2d out;
  for (std::size_t b = 0; b < keyed.size();) {
    std::size_t e = b;
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    while (e < keyed.size() && keyed[e].first == keyed[b].first) sum += points[keyed[e++].second];
    out.push_back(sum / static_cast<double>(e - b));
    b = e;
  }
  return out;
}

namespace {

// The largest side in [cell, max_cell] whose count(side) is still >= min_points, by bisection
// (6 steps); count must not grow with the side. cell itself if even it keeps no more.
template <class Count>
double adaptiveSide(double cell, double max_cell, std::size_t min_points, Count count) {
  if (count(max_cell) >= min_points) return max_cell;
  double lo = cell, hi = max_cell;  // lo keeps >= min_points, hi fewer
  for (int i = 0; i < 6; ++i) {
    const double mid = 0.5 * (lo + hi);
    (count(mid) >= min_points ? lo : hi) = mid;
  }
  return lo;
}

// Indices of the first point (in the given order) of each square cell of side `cell`, sorted.
// A hash set of the cells seen, not a sort: the adaptive filters call this some eight times per
// scan, and a UTM-30LX scan has a thousand points.
std::vector<int> firstPerCell(const Points2d& points, double cell) {
  std::size_t size = 64;
  while (size < 2 * points.size()) size *= 2;
  constexpr std::uint64_t kEmpty = ~std::uint64_t{0};  // no cell key: ix, iy < 2^31 each
  std::vector<std::uint64_t> table(size, kEmpty);
  std::vector<int> out;
  for (int i = 0; i < static_cast<int>(points.size()); ++i) {
    const auto ix = static_cast<std::int64_t>(std::floor(points[i].x() / cell)) + (1 << 30);
    const auto iy = static_cast<std::int64_t>(std::floor(points[i].y() / cell)) + (1 << 30);
    const std::uint64_t key =
        (static_cast<std::uint64_t>(ix) << 32) | static_cast<std::uint64_t>(iy);
    // Fibonacci hashing, linear probing.
    std::size_t slot = static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ull) >> 20) & (size - 1);
    while (table[slot] != kEmpty && table[slot] != key) slot = (slot + 1) & (size - 1);
    if (table[slot] == key) continue;
    table[slot] = key;
    out.push_back(i);
  }
  return out;
}

}  // namespace

Points2d adaptiveVoxelFilter(const Points2d& points, double cell, double max_cell,
                             std::size_t min_points) {
  Points2d fine = voxelFilter(points, cell);
  if (min_points == 0 || fine.size() <= min_points || max_cell <= cell) return fine;
  // Coarser cells keep one of the fine points each, not their centroid: the centroid of a
  // 10-20 cm cell across a corner or a curved wall lies off every surface, and a matcher fitting
  // such points to the map is pulled off too (MIT CSAIL's front end alone went from 0.068 to
  // 0.44 m on the relations with centroids).
  const double side = adaptiveSide(cell, max_cell, min_points, [&](double c) {
    return firstPerCell(fine, c).size();
  });
  Points2d out;
  for (int i : firstPerCell(fine, side)) out.push_back(fine[static_cast<std::size_t>(i)]);
  return out;
}

void adaptiveThin(Points2d& points, Points2d& normals, double max_cell, std::size_t min_points) {
  if (min_points == 0 || points.size() <= min_points) return;
  // From one hundredth of the largest side: the first cells keep nearly every point.
  const double side = adaptiveSide(0.01 * max_cell, max_cell, min_points, [&](double c) {
    return firstPerCell(points, c).size();
  });
  const std::vector<int> keep = firstPerCell(points, side);
  Points2d p, n;
  p.reserve(keep.size());
  n.reserve(keep.size());
  for (int i : keep) {
    p.push_back(points[static_cast<std::size_t>(i)]);
    n.push_back(normals[static_cast<std::size_t>(i)]);
  }
  points = std::move(p);
  normals = std::move(n);
}

}  // namespace strata::slam
