// Depth noise filters of Lin et al. (JISE 2012), section 3.1: the block-matching depth image is
// reduced to the median of each a x a square (the paper uses a = 8), and points on the floor or
// above the robot are dropped, since only obstacles the robot can hit belong in the 2.5D map.
//
// Pixel-centre convention (as OpenCV and ROS camera_info): integer pixel coordinates (u, v) are
// the centres of pixels; pixel u covers [u - 0.5, u + 0.5). An output pixel U of a downsampling
// by a covers input pixels a*U .. a*U + a - 1, whose centre is a*U + (a - 1) / 2, so an image
// coordinate x maps to x' = (x + 0.5) / a - 0.5: fx' = fx / a, fy' = fy / a,
// cx' = (cx + 0.5) / a - 0.5, cy' = (cy + 0.5) / a - 0.5.
#pragma once

#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "strata/messages.h"

namespace strata::stereo {

// Why a depth image cannot be used, or nullopt when it can: msg::depthImageProblem()
// (strata/depth_image.h). A stage that gets an unusable image drops it (a wrong-sized image would
// place every point wrongly).
std::optional<std::string> checkDepthImage(const msg::DepthImage& depth);

// Intrinsics of an image downsampled by `square` (see the convention above); width and height
// are floor(width / square), floor(height / square).
msg::CameraIntrinsics downsampleIntrinsics(const msg::CameraIntrinsics& in, int square);

// The number of valid pixels median_downsample needs by default: a quarter of the square
// (rounded up, at least 1). A square where fewer matches survived than that is mostly
// texture-less or occluded, and its few survivors are the isolated matches the speckle filter
// misses; a median of them is an outlier of its own.
int defaultMinValid(int square);

// Median downsampling (paper section 3.1). Contract:
// - the output is floor(w / square) x floor(h / square); the last w % square columns and
//   h % square rows are dropped (a partial square would have another centre);
// - each output pixel is the median of the finite, positive depths in its square (NaN and
//   non-positive values are not depths); with an even count the lower of the two middle values,
//   so the result is always a measured depth, never a blend of two surfaces at an edge;
// - NaN where fewer than min_valid (>= 1) values are valid;
// - intrinsics by downsampleIntrinsics(), calibration and header copied.
// `depth` must pass checkDepthImage(); square >= 1. Returns the number of valid output pixels.
std::size_t medianDownsample(const msg::DepthImage& depth, int square, int min_valid,
                             msg::DepthImage* out);

struct HeightFilterOptions {
  double floor_clearance = 0.05;  // points lower than this above the floor are floor, metres
  double robot_height = 1.2;      // points higher than this cannot hit the robot, metres
};

struct HeightFilterStats {
  std::size_t kept = 0;
  std::size_t below = 0;  // dropped as floor
  std::size_t above = 0;  // dropped as above the robot
};

// Height filter (paper section 3.1). Contract:
// - pixel (u, v) with depth z (finite, > 0) is the camera point ((u - cx) / fx * z,
//   (v - cy) / fy * z, z) in the optical frame (x right, y down, z forward), placed in the laser
//   frame by calibration.laser_to_camera (the pose of the camera in the laser frame: p_laser =
//   R p_cam + t); its height above the floor is calibration.laser_height + p_laser.z;
// - kept iff floor_clearance <= height <= robot_height; every other pixel becomes NaN;
// - `out` has the input's size, intrinsics, calibration and header; `points`, when not null,
//   receives the kept points in the laser frame, in row-major pixel order.
// `depth` must pass checkDepthImage().
HeightFilterStats heightFilter(const msg::DepthImage& depth, const HeightFilterOptions& options,
                               msg::DepthImage* out, std::vector<Eigen::Vector3f>* points);

}  // namespace strata::stereo
