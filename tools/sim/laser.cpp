#include "laser.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

namespace strata::sim {

LaserSim::LaserSim(const Scene& scene) : laser_(scene.laser) {
  for (const Box& b : scene.boxes) {
    if (b.min.z() <= laser_.height && laser_.height <= b.max.z()) {
      rects_.push_back({b.min.x(), b.min.y(), b.max.x(), b.max.y()});
    }
  }
}

namespace {

// Moeller-Trumbore: the ray parameter t > 0 at which o + t * dir meets triangle abc, or +inf.
double rayTriangle(const Eigen::Vector3d& o, const Eigen::Vector3d& dir, const Triangle& tri) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const Eigen::Vector3d e1 = tri.b - tri.a, e2 = tri.c - tri.a;
  const Eigen::Vector3d p = dir.cross(e2);
  const double det = e1.dot(p);
  // A triangle containing the ray's direction (the beam grazes it) has det 0: not a hit.
  if (std::abs(det) < 1e-14 * e1.norm() * e2.norm()) return kInf;
  const double inv = 1.0 / det;
  const Eigen::Vector3d s = o - tri.a;
  const double u = s.dot(p) * inv;
  if (u < 0.0 || u > 1.0) return kInf;
  const Eigen::Vector3d q = s.cross(e1);
  const double v = dir.dot(q) * inv;
  if (v < 0.0 || u + v > 1.0) return kInf;
  const double t = e2.dot(q) * inv;
  return t > 0.0 ? t : kInf;
}

}  // namespace

double LaserSim::cast(double x, double y, double angle,
                      const std::vector<Triangle>& triangles) const {
  const double dx = std::cos(angle), dy = std::sin(angle);
  constexpr double kInf = std::numeric_limits<double>::infinity();
  // 1/0 = inf makes the slab test work for axis-parallel rays without a special case; the
  // NaN of 0 * inf (ray on a slab boundary) is avoided by the comparisons' order below.
  const double ix = 1.0 / dx, iy = 1.0 / dy;
  double best = laser_.max_range;
  for (const Rect& r : rects_) {
    double tx0 = (r.x0 - x) * ix, tx1 = (r.x1 - x) * ix;
    double ty0 = (r.y0 - y) * iy, ty1 = (r.y1 - y) * iy;
    if (tx0 > tx1) std::swap(tx0, tx1);
    if (ty0 > ty1) std::swap(ty0, ty1);
    const double t_near = std::max(tx0 > -kInf ? tx0 : -kInf, ty0 > -kInf ? ty0 : -kInf);
    const double t_far = std::min(tx1, ty1);
    if (!(t_near <= t_far) || t_far < 0.0) continue;
    const double t = std::max(t_near, 0.0);  // inside a box: range 0 (the path check forbids it)
    best = std::min(best, t);
  }
  if (!triangles.empty()) {
    const Eigen::Vector3d o(x, y, laser_.height), dir(dx, dy, 0.0);
    for (const Triangle& tri : triangles) best = std::min(best, rayTriangle(o, dir, tri));
  }
  return best;
}

std::vector<float> LaserSim::scan(const Pose2d& pose, Gaussian* noise,
                                  const std::vector<Triangle>& triangles) const {
  const int n = laser_.beams();
  std::vector<float> ranges(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const double a = pose.theta + laser_.startAngle() + i * laser_.step;
    double r = cast(pose.x, pose.y, a, triangles);
    // One draw per beam, hit or miss, so the stream does not depend on what was hit.
    const double e = noise != nullptr ? (*noise)() * laser_.range_sigma : 0.0;
    if (r < laser_.max_range) {
      r = std::clamp(r + e, 0.0, std::nextafter(laser_.max_range, 0.0));
    }
    ranges[static_cast<std::size_t>(i)] = static_cast<float>(r);
  }
  return ranges;
}

}  // namespace strata::sim
