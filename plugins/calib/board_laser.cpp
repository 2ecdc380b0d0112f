#include "board_laser.h"
#include "calib_text.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

namespace strata::calib {
namespace {

constexpr double kDeg = detail::kRadToDeg;
using detail::format;

struct Line {
  Eigen::Vector2d normal = Eigen::Vector2d::UnitX();  // |n| = 1, pointing away from the laser
  double distance = 0.0;                              // n . p = distance
  double rms = 0.0;                                   // orthogonal residual
};

// Total least squares: the line through the centroid along the covariance's major axis.
Line fitLine(const std::vector<Eigen::Vector2d>& pts, int a, int b) {
  const int n = b - a + 1;
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (int i = a; i <= b; ++i) c += pts[i];
  c /= n;
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (int i = a; i <= b; ++i) cov += (pts[i] - c) * (pts[i] - c).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(cov);
  Line l;
  l.normal = es.eigenvectors().col(0);  // smallest eigenvalue: across the line
  l.distance = l.normal.dot(c);
  if (l.distance < 0) {
    l.normal = -l.normal;
    l.distance = -l.distance;
  }
  l.rms = std::sqrt(std::max(0.0, es.eigenvalues()(0)) / n);
  return l;
}

double residual(const Line& l, const Eigen::Vector2d& p) { return l.normal.dot(p) - l.distance; }

// A run of consecutive valid beams [first, last] without a range jump.
struct Run {
  int first = 0, last = 0;
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
};

// How far a segment got through the checks, for the reason of a scan without a board.
struct Failure {
  int stage = -1;
  std::string what;
};

}  // namespace

std::string checkOptions(const BoardLaserOptions& o) {
  if (!(o.min_range >= 0.0 && o.min_range < o.max_range))
    return "min_range and max_range must satisfy 0 <= min_range < max_range";
  if (!(o.min_bearing < o.max_bearing)) return "min_bearing must be less than max_bearing";
  if (o.min_points < 2) return "min_points must be at least 2";
  if (!(o.max_line_residual > 0.0)) return "max_line_residual must be positive";
  if (!(o.min_length >= 0.0 && o.min_length < o.max_length))
    return "min_length and max_length must satisfy 0 <= min_length < max_length";
  if (!(o.jump_distance > 0.0)) return "jump_distance must be positive";
  return "";
}

std::optional<BoardSegment> extractBoardSegment(const msg::LaserScan& scan,
                                                const BoardLaserOptions& o, std::string* reason) {
  auto fail = [&](std::string why) -> std::optional<BoardSegment> {
    if (reason) *reason = std::move(why);
    return std::nullopt;
  };
  if (const std::string bad = checkOptions(o); !bad.empty()) return fail("options: " + bad);
  const int n = static_cast<int>(scan.ranges.size());
  if (n == 0) return fail("the scan has no beams");
  if (!(scan.angle_increment != 0.f) || !std::isfinite(scan.angle_increment))
    return fail("the scan's angle_increment is zero or not finite");

  auto bearing = [&](double i) {
    return static_cast<double>(scan.angle_min) + i * static_cast<double>(scan.angle_increment);
  };
  std::vector<Eigen::Vector2d> pts(n, Eigen::Vector2d::Zero());
  std::vector<char> valid(n, 0);
  for (int i = 0; i < n; ++i) {
    valid[i] = scan.valid(static_cast<std::size_t>(i));
    if (valid[i]) {
      const double r = scan.ranges[i], a = bearing(i);
      pts[i] = {r * std::cos(a), r * std::sin(a)};
    }
  }

  // 1. Runs of valid beams without a range jump.
  std::vector<Run> runs;
  for (int i = 0; i < n;) {
    if (!valid[i]) {
      ++i;
      continue;
    }
    Run run{i, i, Eigen::Vector2d::Zero()};
    while (run.last + 1 < n && valid[run.last + 1] &&
           std::abs(scan.ranges[run.last + 1] - scan.ranges[run.last]) <= o.jump_distance)
      ++run.last;
    for (int k = run.first; k <= run.last; ++k) run.centroid += pts[k];
    run.centroid /= (run.last - run.first + 1);
    runs.push_back(run);
    i = run.last + 1;
  }

  // 2. Candidates: every point inside both windows (a wall that reaches into them is not a
  // board; judged by its centroid, a long arc of wall would sit anywhere), nearest first.
  std::vector<Run> candidates;
  for (const Run& r : runs) {
    bool inside = true;
    for (int k = r.first; k <= r.last && inside; ++k) {
      const double range = scan.ranges[k], b = bearing(k);
      inside =
          range >= o.min_range && range <= o.max_range && b >= o.min_bearing && b <= o.max_bearing;
    }
    if (inside) candidates.push_back(r);
  }
  if (candidates.empty())
    return fail(
        format("no segment within the range window [%g, %g] m and the bearing window "
               "[%g, %g] deg",
               o.min_range, o.max_range, o.min_bearing * kDeg, o.max_bearing * kDeg));
  std::stable_sort(candidates.begin(), candidates.end(), [](const Run& a, const Run& b) {
    return a.centroid.squaredNorm() < b.centroid.squaredNorm();
  });

  // The scan's beam order may run either way; "left" is the larger bearing.
  const int left_step = scan.angle_increment > 0.f ? 1 : -1;

  Failure best;
  for (const Run& run : candidates) {
    const std::string where = format("(%.2f m, bearing %.1f deg)", run.centroid.norm(),
                                     std::atan2(run.centroid.y(), run.centroid.x()) * kDeg);
    auto reject = [&](int stage, const std::string& what) {
      if (stage > best.stage) best = {stage, "the nearest segment " + where + " " + what};
    };
    int a = run.first, b = run.last;
    // A mixed return at an end (half on the board, half on the background) sits off the line:
    // judge each end against the line through the points between the ends.
    for (int drops = 0; drops < 6 && b - a + 1 >= 5; ++drops) {
      const Line inner = fitLine(pts, a + 1, b - 1);
      const double gate = 4.0 * std::max(inner.rms, 1e-3);
      const double ra = std::abs(residual(inner, pts[a])), rb = std::abs(residual(inner, pts[b]));
      if (std::max(ra, rb) <= gate) break;
      if (ra >= rb)
        ++a;
      else
        --b;
    }
    const int count = b - a + 1;
    if (count < o.min_points) {
      reject(0, format("has %d points, need %d", count, o.min_points));
      continue;
    }
    const Line line = fitLine(pts, a, b);
    if (line.rms > o.max_line_residual) {
      reject(1, format("is not straight: line residual %.1f mm, at most %.1f mm", line.rms * 1e3,
                       o.max_line_residual * 1e3));
      continue;
    }
    // Both ends must stand clear of what lies beyond them (judged on the run's own ends, the
    // trimmed mixed returns belonging to the board's edge).
    std::string occluded;
    for (const int side : {+1, -1}) {
      const int end = (side * left_step > 0) ? run.last : run.first;
      const int beyond = end + (side * left_step > 0 ? 1 : -1);
      const char* name = side > 0 ? "left" : "right";
      if (beyond < 0 || beyond >= n) {
        occluded = format("reaches the scan's %s end", name);
        break;
      }
      if (valid[beyond] && scan.ranges[beyond] < scan.ranges[end]) {
        occluded = format("is occluded at its %s end (a nearer return beside it)", name);
        break;
      }
    }
    if (!occluded.empty()) {
      reject(2, occluded);
      continue;
    }
    // 4. The ends: E on the left (larger bearing), F on the right.
    // The fitted line's point on the ray at bearing `angle`.
    auto onLine = [&](double angle) -> std::optional<Eigen::Vector2d> {
      const Eigen::Vector2d u(std::cos(angle), std::sin(angle));
      const double cos_incidence = line.normal.dot(u);
      if (cos_incidence < 1e-3) return std::nullopt;
      return u * (line.distance / cos_incidence);
    };
    auto refine = [&](int last, int beyond) -> std::optional<Eigen::Vector2d> {
      if (o.edge == EdgeEstimate::kLastPoint)
        return pts[last] - residual(line, pts[last]) * line.normal;
      return onLine(0.5 * (bearing(last) + bearing(beyond)));
    };
    auto span = [&](int last, int beyond) -> std::optional<Eigen::Vector2d> {
      const auto p = onLine(bearing(last)), q = onLine(bearing(beyond));
      if (!p || !q) return std::nullopt;
      return *q - *p;
    };
    const int e_last = left_step > 0 ? b : a, f_last = left_step > 0 ? a : b;
    const auto e = refine(e_last, e_last + left_step);
    const auto f = refine(f_last, f_last - left_step);
    const auto e_span = span(e_last, e_last + left_step);
    const auto f_span = span(f_last, f_last - left_step);
    if (!e || !f || !e_span || !f_span) {
      reject(3, "is seen edge-on");
      continue;
    }
    const double length = (*e - *f).norm();
    if (length < o.min_length || length > o.max_length) {
      reject(3, format("is %.3f m long, expected %g to %g m", length, o.min_length, o.max_length));
      continue;
    }
    BoardSegment s;
    s.e = *e;
    s.f = *f;
    s.points = count;
    s.residual = line.rms;
    s.length = length;
    {
      const Eigen::Vector2d dir(-line.normal.y(), line.normal.x());
      Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
      for (int i = a; i <= b; ++i) centroid += pts[i];
      centroid /= count;
      double sum_t2 = 0;
      for (int i = a; i <= b; ++i) sum_t2 += std::pow(dir.dot(pts[i] - centroid), 2);
      const double s2 = count > 2 ? count * line.rms * line.rms / (count - 2) : 0.0;
      const double t[2] = {dir.dot(*e - centroid), dir.dot(*f - centroid)};
      for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 2; ++j)
          s.line_cov(i, j) = s2 * (1.0 / count + (sum_t2 > 0 ? t[i] * t[j] / sum_t2 : 0.0));
    }
    s.e_span = *e_span;
    s.f_span = *f_span;
    s.first_beam = f_last;
    s.last_beam = e_last;
    s.normal = line.normal;
    s.distance = line.distance;
    if (reason) reason->clear();
    return s;
  }
  return fail(best.what);
}

}  // namespace strata::calib
