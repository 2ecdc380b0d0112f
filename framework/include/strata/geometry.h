// Planar and spatial geometry used by the messages. REP 103: x forward, y left,
// z up, metres, radians, angles counter-clockwise.
#pragma once

#include <cmath>

#include <Eigen/Geometry>

namespace strata {

// Wraps an angle into [-pi, pi).
inline double normalizeAngle(double a) {
  a = std::fmod(a + M_PI, 2.0 * M_PI);
  if (a < 0) a += 2.0 * M_PI;
  return a - M_PI;
}

// A rigid 2D transform (SE(2)): rotation by theta, then translation (x, y).
// As a pose, it maps points of the child frame into the parent frame.
struct Pose2d {
  double x = 0.0;
  double y = 0.0;
  double theta = 0.0;

  // this * other: apply `other` in the frame of `this`.
  Pose2d operator*(const Pose2d& o) const {
    const double c = std::cos(theta), s = std::sin(theta);
    return {x + c * o.x - s * o.y, y + s * o.x + c * o.y, normalizeAngle(theta + o.theta)};
  }
  Eigen::Vector2d operator*(const Eigen::Vector2d& p) const {
    const double c = std::cos(theta), s = std::sin(theta);
    return {x + c * p.x() - s * p.y(), y + s * p.x() + c * p.y()};
  }
  Pose2d inverse() const {
    const double c = std::cos(theta), s = std::sin(theta);
    return {-c * x - s * y, s * x - c * y, normalizeAngle(-theta)};
  }
};

// Pose between a (t = 0) and b (t = 1): linear in translation, shortest arc in
// rotation. t outside [0, 1] extrapolates.
inline Pose2d interpolate(const Pose2d& a, const Pose2d& b, double t) {
  return {a.x + t * (b.x - a.x), a.y + t * (b.y - a.y),
          normalizeAngle(a.theta + t * normalizeAngle(b.theta - a.theta))};
}

}  // namespace strata
