#include "depth_filters.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "strata/depth_image.h"

namespace strata::stereo {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// Finite and positive; written so that it compiles to compares, not a branchy isfinite().
bool validDepth(float z) { return z > 0.f && z <= std::numeric_limits<float>::max(); }

}  // namespace

std::optional<std::string> checkDepthImage(const msg::DepthImage& depth) {
  std::string problem = msg::depthImageProblem(depth);
  if (problem.empty()) return std::nullopt;
  return problem;
}

msg::CameraIntrinsics downsampleIntrinsics(const msg::CameraIntrinsics& in, int square) {
  const double a = square;
  msg::CameraIntrinsics k;
  k.fx = in.fx / a;
  k.fy = in.fy / a;
  k.cx = (in.cx + 0.5) / a - 0.5;
  k.cy = (in.cy + 0.5) / a - 0.5;
  k.width = in.width / static_cast<std::uint32_t>(square);
  k.height = in.height / static_cast<std::uint32_t>(square);
  return k;
}

int defaultMinValid(int square) { return std::max(1, (square * square + 3) / 4); }

std::size_t medianDownsample(const msg::DepthImage& depth, int square, int min_valid,
                             msg::DepthImage* out) {
  const std::uint32_t a = static_cast<std::uint32_t>(square);
  const std::uint32_t ow = depth.width / a, oh = depth.height / a;
  out->header = depth.header;
  out->calibration = depth.calibration;
  out->intrinsics = downsampleIntrinsics(depth.intrinsics, square);
  out->intrinsics.width = ow;
  out->intrinsics.height = oh;
  out->width = ow;
  out->height = oh;
  out->depth.assign(static_cast<std::size_t>(ow) * oh, kNaN);
  const std::size_t need = static_cast<std::size_t>(std::max(1, min_valid));
  std::vector<float> values(static_cast<std::size_t>(a) * a);
  std::size_t valid = 0;
  for (std::uint32_t V = 0; V < oh; ++V) {
    for (std::uint32_t U = 0; U < ow; ++U) {
      // Branch-free gather: every value is written, only valid ones advance the count.
      std::size_t n = 0;
      for (std::uint32_t v = V * a; v < V * a + a; ++v) {
        const float* row = depth.depth.data() + static_cast<std::size_t>(v) * depth.width + U * a;
        for (std::uint32_t i = 0; i < a; ++i) {
          const float z = row[i];
          values[n] = z;
          n += static_cast<std::size_t>(validDepth(z));
        }
      }
      if (n < need) continue;
      // Lower median: element (n - 1) / 2 of the sorted values.
      const auto mid = values.begin() + static_cast<std::ptrdiff_t>((n - 1) / 2);
      std::nth_element(values.begin(), mid, values.begin() + static_cast<std::ptrdiff_t>(n));
      out->depth[static_cast<std::size_t>(V) * ow + U] = *mid;
      ++valid;
    }
  }
  return valid;
}

HeightFilterStats heightFilter(const msg::DepthImage& depth, const HeightFilterOptions& options,
                               msg::DepthImage* out, std::vector<Eigen::Vector3f>* points) {
  out->header = depth.header;
  out->width = depth.width;
  out->height = depth.height;
  out->intrinsics = depth.intrinsics;
  out->calibration = depth.calibration;
  out->depth.assign(depth.depth.size(), kNaN);
  if (points != nullptr) points->clear();

  const msg::CameraIntrinsics& k = depth.intrinsics;
  const Eigen::Matrix3d R = depth.calibration.laser_to_camera.linear();
  const Eigen::Vector3d t = depth.calibration.laser_to_camera.translation();
  // Height above the floor of the camera point z * (x_n, y_n, 1), with x_n = (u - cx) / fx and
  // y_n = (v - cy) / fy: h = laser_height + t.z + z * (R20 x_n + R21 y_n + R22). Only the
  // laser frame's z row of R matters for the test; the full point is formed only when asked.
  const double h0 = depth.calibration.laser_height + t.z();
  const double lo = options.floor_clearance, hi = options.robot_height;
  HeightFilterStats s;
  for (std::uint32_t v = 0; v < depth.height; ++v) {
    const double yn = (v - k.cy) / k.fy;
    const double row_z = R(2, 1) * yn + R(2, 2);
    const std::size_t base = static_cast<std::size_t>(v) * depth.width;
    for (std::uint32_t u = 0; u < depth.width; ++u) {
      const float z = depth.depth[base + u];
      if (!validDepth(z)) continue;
      const double xn = (u - k.cx) / k.fx;
      const double h = h0 + z * (R(2, 0) * xn + row_z);
      if (h < lo) {
        ++s.below;
        continue;
      }
      if (h > hi) {
        ++s.above;
        continue;
      }
      ++s.kept;
      out->depth[base + u] = z;
      if (points != nullptr) {
        const Eigen::Vector3d p = R * Eigen::Vector3d(xn * z, yn * z, z) + t;
        points->push_back(p.cast<float>());
      }
    }
  }
  return s;
}

}  // namespace strata::stereo
