// What every scan matcher of this plugin takes and returns.
//
// A matcher estimates the pose of the robot (base frame in the map frame) at which a scan's
// points best fit a LocalMap2D, starting from the pose that odometry predicts. The odometry
// motion model is its prior: a Gaussian around the prediction with the given standard
// deviations, so that where the scan alone cannot tell poses apart (the length of a bare
// corridor) the matcher stays with odometry instead of wandering.
#pragma once

#include <array>
#include <string>

#include "local_map_2d.h"
#include "scan_points.h"
#include "strata/geometry.h"

namespace strata::slam {

struct MotionPrior {
  Pose2d prediction;         // odometry's prediction of the pose, map frame
  double sigma_xy = 0.1;     // metres, each axis
  double sigma_theta = 0.1;  // radians
};

struct MatchResult {
  bool ok = false;  // false: the match was rejected (see failure); pose is then the prediction
  Pose2d pose;
  std::array<double, 9> covariance{};  // row-major over (x, y, theta); zeros = unknown
  double score = 0.0;   // correlative: mean likelihood in [0, 1]; ICP: inlier fraction
  double overlap = 1.0;  // correlative: the share of the points near the map's structure
  int iterations = 0;   // refinement iterations
  std::string failure;  // why it was rejected, one short phrase
};

// Fills a 3x3 row-major covariance from the inverse of an information matrix.
template <class Matrix3>
std::array<double, 9> covarianceFrom(const Matrix3& information) {
  std::array<double, 9> out{};
  const Matrix3 cov = information.inverse();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out[r * 3 + c] = cov(r, c);
  }
  return out;
}

}  // namespace strata::slam
