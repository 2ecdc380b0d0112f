#include "branch_and_bound_matcher.h"

#include <algorithm>
#include <cmath>

namespace strata::slam {

PrecomputationStack::PrecomputationStack(const LikelihoodField2D& field, int levels) {
  levels = std::max(1, levels);
  resolution_ = field.resolution();
  // Crop to the cells above zero (the field grows with slack; a finished submap needs none).
  int x0 = field.width(), y0 = field.height(), x1 = -1, y1 = -1;
  for (int y = 0; y < field.height(); ++y) {
    for (int x = 0; x < field.width(); ++x) {
      if (field.at(x, y) <= 0.f) continue;
      x0 = std::min(x0, x);
      x1 = std::max(x1, x);
      y0 = std::min(y0, y);
      y1 = std::max(y1, y);
    }
  }
  if (x1 < 0) x0 = y0 = 0;
  origin_ = field.origin() + Eigen::Vector2d(x0, y0) * resolution_;
  width_ = x1 - x0 + 1;
  height_ = y1 - y0 + 1;
  const std::size_t cells = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
  grids_.assign(static_cast<std::size_t>(levels), {});
  std::vector<std::uint8_t>& fine = grids_[0];
  fine.assign(cells, 0);
  for (int y = 0; y < height_; ++y) {
    for (int x = 0; x < width_; ++x) {
      const float v = field.at(x + x0, y + y0);
      fine[static_cast<std::size_t>(y) * width_ + x] =
          static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.f, 1.f) * 255.f));
    }
  }
  std::vector<std::uint8_t> tmp(cells);
  for (int h = 1; h < levels; ++h) {
    const int half = 1 << (h - 1);
    const std::vector<std::uint8_t>& prev = grids_[static_cast<std::size_t>(h - 1)];
    // Level h covers [x, x + 2^h): the maximum of level h - 1 at x and x + 2^(h-1), first along
    // x, then along y.
    for (int y = 0; y < height_; ++y) {
      const std::size_t row = static_cast<std::size_t>(y) * width_;
      for (int x = 0; x < width_; ++x) {
        const std::uint8_t a = prev[row + x];
        const std::uint8_t b = x + half < width_ ? prev[row + x + half] : 0;
        tmp[row + x] = std::max(a, b);
      }
    }
    std::vector<std::uint8_t>& cur = grids_[static_cast<std::size_t>(h)];
    cur.assign(cells, 0);
    for (int y = 0; y < height_; ++y) {
      const std::size_t row = static_cast<std::size_t>(y) * width_;
      const std::size_t up = static_cast<std::size_t>(y + half) * width_;
      for (int x = 0; x < width_; ++x) {
        const std::uint8_t a = tmp[row + x];
        const std::uint8_t b = y + half < height_ ? tmp[up + x] : 0;
        cur[row + x] = std::max(a, b);
      }
    }
  }
}

std::size_t PrecomputationStack::bytes() const {
  std::size_t n = 0;
  for (const auto& g : grids_) n += g.size();
  return n;
}

namespace {

struct Search {
  const PrecomputationStack& stack;
  const std::vector<std::vector<Eigen::Vector2i>>& cells;  // per rotation, the points' cells
  int limit;                                               // |u|, |v| <= limit
  int best_angle = -1, best_u = 0, best_v = 0;
  long best_sum = 0;  // sum of bytes of the best leaf
  long visited = 0;

  // The bound of node (angle, h, u, v): the points' sum at level h. Exact where it can beat
  // `floor`; once the points still to add could not lift it above floor even at 255 each, the
  // partial sum (<= floor) is returned instead. The node is pruned either way (the best only
  // rises, and a node is entered only while its bound beats the best), so the search still
  // finds the exact optimum and visits the same nodes. (On Intel alone it made no measurable
  // difference to the run's time; it is kept as it cannot cost more than one compare per chunk.)
  long sum(int angle, int h, int u, int v, long floor) {
    ++visited;
    const std::vector<Eigen::Vector2i>& c = cells[static_cast<std::size_t>(angle)];
    const std::size_t n = c.size();
    constexpr std::size_t kChunk = 32;
    long s = 0;
    for (std::size_t i = 0; i < n;) {
      const std::size_t end = std::min(n, i + kChunk);
      for (; i < end; ++i) s += stack.at(h, c[i].x() + u, c[i].y() + v);
      if (s + 255L * static_cast<long>(n - i) <= floor) return s;
    }
    return s;
  }

  // Visits a node whose bound (sum) is already known to beat best_sum.
  void visit(int angle, int h, int u, int v) {
    if (h == 0) {
      // The bound of a leaf is its score.
      return;
    }
    const int half = 1 << (h - 1);
    struct Child {
      long bound;
      int u, v;
    };
    Child children[4];
    int n = 0;
    for (int dv = 0; dv < 2; ++dv) {
      for (int du = 0; du < 2; ++du) {
        const int cu = u + du * half, cv = v + dv * half;
        if (cu > limit || cv > limit) continue;
        children[n++] = {sum(angle, h - 1, cu, cv, best_sum), cu, cv};
      }
    }
    std::sort(children, children + n, [](const Child& a, const Child& b) {
      return a.bound > b.bound;
    });
    for (int i = 0; i < n; ++i) {
      if (children[i].bound <= best_sum) break;
      if (h - 1 == 0) {
        best_sum = children[i].bound;
        best_angle = angle;
        best_u = children[i].u;
        best_v = children[i].v;
      } else {
        visit(angle, h - 1, children[i].u, children[i].v);
      }
    }
  }
};

}  // namespace

double branchAndBoundAngularStep(const Points2d& points, double resolution) {
  if (points.empty()) return 0.0;
  // A point at the scan's 90th-percentile range moves by about one cell (Hess et al. 2016,
  // eq. (7), take the farthest point; a few far returns would multiply the rotations searched,
  // and the refinement that follows recovers the sub-step part).
  std::vector<double> ranges;
  ranges.reserve(points.size());
  for (const auto& p : points) ranges.push_back(p.norm());
  const std::size_t k90 = (ranges.size() * 9) / 10;
  std::nth_element(ranges.begin(), ranges.begin() + static_cast<std::ptrdiff_t>(k90), ranges.end());
  const double d_max = std::max(ranges[k90], resolution);
  return std::acos(std::clamp(1.0 - resolution * resolution / (2.0 * d_max * d_max), -1.0, 1.0));
}

std::optional<BranchAndBoundResult> branchAndBoundMatch(const Points2d& points,
                                                        const Pose2d& initial,
                                                        const PrecomputationStack& stack,
                                                        const BranchAndBoundOptions& options) {
  if (points.empty()) return std::nullopt;
  const double res = stack.resolution();
  const double step = branchAndBoundAngularStep(points, res);
  const int n_angles = static_cast<int>(std::ceil(options.angular_window / step));
  const int limit = static_cast<int>(std::ceil(options.linear_window / res));
  std::vector<double> angles;
  std::vector<std::vector<Eigen::Vector2i>> cells;
  for (int k = -n_angles; k <= n_angles; ++k) {
    const double theta = initial.theta + k * step;
    const Pose2d rotated{initial.x, initial.y, theta};
    std::vector<Eigen::Vector2i> c;
    c.reserve(points.size());
    for (const auto& p : points) {
      const Eigen::Vector2d q = rotated * p;
      c.emplace_back(stack.cellX(q.x()), stack.cellY(q.y()));
    }
    angles.push_back(theta);
    cells.push_back(std::move(c));
  }
  const int top = stack.levels() - 1;
  const int width = 1 << top;
  const long n = static_cast<long>(points.size());
  Search s{stack, cells, limit};
  // The best score must beat min_score: start the bound there.
  s.best_sum = static_cast<long>(std::floor(options.min_score * 255.0 * static_cast<double>(n)));
  struct Root {
    long bound;
    int angle, u, v;
  };
  std::vector<Root> roots;
  for (int a = 0; a < static_cast<int>(angles.size()); ++a) {
    for (int u = -limit; u <= limit; u += width) {
      for (int v = -limit; v <= limit; v += width) {
        roots.push_back({s.sum(a, top, u, v, s.best_sum), a, u, v});
      }
    }
  }
  std::stable_sort(roots.begin(), roots.end(),
                   [](const Root& x, const Root& y) { return x.bound > y.bound; });
  for (const Root& r : roots) {
    if (r.bound <= s.best_sum) break;
    if (top == 0) {
      s.best_sum = r.bound;
      s.best_angle = r.angle;
      s.best_u = r.u;
      s.best_v = r.v;
    } else {
      s.visit(r.angle, top, r.u, r.v);
    }
  }
  if (s.best_angle < 0) return std::nullopt;
  BranchAndBoundResult out;
  out.pose = {initial.x + s.best_u * res, initial.y + s.best_v * res,
              normalizeAngle(angles[static_cast<std::size_t>(s.best_angle)])};
  out.score = static_cast<double>(s.best_sum) / (255.0 * static_cast<double>(n));
  out.nodes_visited = s.visited;
  return out;
}

}  // namespace strata::slam
