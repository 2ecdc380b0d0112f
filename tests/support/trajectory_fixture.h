// Synthetic trajectories with known answers for the trajectory metrics' tests (the relations
// metric's in formats/tests, ATE's in metrics/tests).
#pragma once

#include <cmath>
#include <vector>

#include "strata/formats/relations.h"
#include "strata/formats/tum.h"

namespace strata::testing {

// A pose in the plane: x, y and a yaw about z.
inline Eigen::Isometry3d planar(double x, double y, double yaw) {
  return formats::poseFromXyzRpy(x, y, 0.0, 0.0, 0.0, yaw);
}

// A wavy loop, one pose per 0.1 s from t = 1000 s.
inline std::vector<formats::StampedPose> groundTruth(int n = 200) {
  std::vector<formats::StampedPose> out;
  for (int i = 0; i < n; ++i) {
    const double s = i * 0.05;
    out.push_back({1000 * kNanosPerSecond + i * kNanosPerSecond / 10,
                   planar(5 * std::cos(s), 3 * std::sin(s) + 0.3 * std::sin(7 * s), s + M_PI / 2)});
  }
  return out;
}

}  // namespace strata::testing
