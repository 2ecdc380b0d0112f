// Checks of a DepthImage that every stage reading one asks before use (depth.median_downsample,
// depth.height_filter, depth.to_cloud, map.stereo_grid2d, map.octomap3d): one rule, one message.
#pragma once

#include <cmath>
#include <cstddef>
#include <string>

#include "strata/messages.h"

namespace strata::msg {

// Why `d` cannot be read as a depth image, or empty when it can: a buffer other than width x
// height, intrinsics for another size (a resize that did not scale them), focal lengths that are
// not finite and positive, a principal point that is not finite. Every stage that reads DepthImage asks this first.
inline std::string depthImageProblem(const DepthImage& d) {
  const std::size_t n = static_cast<std::size_t>(d.width) * d.height;
  if (d.depth.size() != n) {
    return "depth image of " + std::to_string(d.width) + " x " + std::to_string(d.height) +
           " holds " + std::to_string(d.depth.size()) + " values";
  }
  const CameraIntrinsics& k = d.intrinsics;
  if (k.width != d.width || k.height != d.height) {
    return "depth image is " + std::to_string(d.width) + " x " + std::to_string(d.height) +
           " but its intrinsics are for " + std::to_string(k.width) + " x " +
           std::to_string(k.height);
  }
  if (!(k.fx > 0.0) || !(k.fy > 0.0) || !std::isfinite(k.fx) || !std::isfinite(k.fy)) {
    return "depth image intrinsics need finite fx, fy > 0 (fx " + std::to_string(k.fx) + ", fy " +
           std::to_string(k.fy) + ")";
  }
  if (!std::isfinite(k.cx) || !std::isfinite(k.cy)) {
    return "depth image intrinsics need a finite principal point";
  }
  return {};
}

}  // namespace strata::msg
