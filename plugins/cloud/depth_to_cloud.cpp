#include "depth_to_cloud.h"

#include <spdlog/spdlog.h>

#include <cmath>
#include <memory>
#include <utility>

#include "strata/depth_image.h"
#include "strata_cloud_schemas.h"

namespace strata::cloud {

std::optional<std::string> checkDepthImage(const msg::DepthImage& depth) {
  std::string problem = msg::depthImageProblem(depth);
  if (problem.empty()) return std::nullopt;
  return problem;
}

msg::PointCloud depthToCloud(const msg::DepthImage& depth, const DepthToCloudOptions& options,
                             DepthToCloudStats* stats) {
  msg::PointCloud cloud;
  cloud.header.stamp = depth.header.stamp;
  const Eigen::Isometry3d& t = depth.calibration.laser_to_camera;
  if (options.laser_frame) {
    cloud.header.frame_id = options.laser_frame_id;
    cloud.sensor_origin = t.translation().cast<float>();
  } else {
    cloud.header.frame_id =
        depth.header.frame_id.empty() ? options.camera_frame : depth.header.frame_id;
    cloud.sensor_origin = Eigen::Vector3f::Zero();
  }
  const msg::CameraIntrinsics& k = depth.intrinsics;
  const bool limit = options.max_depth > 0.0;
  DepthToCloudStats s;
  cloud.points.reserve(depth.depth.size());
  for (std::uint32_t v = 0; v < depth.height; ++v) {
    const double yn = (v - k.cy) / k.fy;
    for (std::uint32_t u = 0; u < depth.width; ++u) {
      const double z = depth.at(u, v);
      if (!std::isfinite(z) || !(z > 0.0)) {
        ++s.without_depth;
        continue;
      }
      if (limit && z > options.max_depth) {
        ++s.beyond_max_depth;
        continue;
      }
      const Eigen::Vector3d p((u - k.cx) / k.fx * z, yn * z, z);
      cloud.points.push_back(options.laser_frame ? (t * p).cast<float>() : p.cast<float>());
    }
  }
  if (stats != nullptr) *stats = s;
  return cloud;
}

StageSpec DepthToCloudStage::spec() {
  StageSpec s;
  s.type = "depth.to_cloud";
  s.summary = "Point cloud of a depth image through its pinhole intrinsics (camera or laser frame)";
  s.inputs = {
      portSpec(kDepth, true,
               "depth along the optical axis, metres, NaN = none; intrinsics and calibration")};
  s.outputs = {portSpec(
      kCloud, false, "one point per pixel with depth, in param frame; sensor_origin = the camera")};
  s.params_schema = strata_schemas::depth_to_cloud;
  return s;
}

void DepthToCloudStage::configure(StageContext& ctx) {
  ctx_ = &ctx;
  in_ = ctx.input(kDepth);
  out_ = ctx.output(kCloud);
  const Params& p = ctx.params();
  const std::string frame = p.get<std::string>("frame");
  if (frame != "camera" && frame != "laser") {
    throw InputError("param 'frame' ('" + frame + "') must be 'camera' or 'laser'");
  }
  options_.laser_frame = frame == "laser";
  options_.camera_frame = p.get<std::string>("camera_frame");
  options_.laser_frame_id = p.get<std::string>("laser_frame");
  options_.max_depth = p.get<double>("max_depth");
  if (!(options_.max_depth >= 0.0)) {
    throw InputError("param 'max_depth' (" + std::to_string(options_.max_depth) +
                     ") must be >= 0 (0: no limit)");
  }
  without_depth_ = &ctx.counter("pixels_without_depth");
  beyond_max_ = &ctx.counter("pixels_beyond_max_depth");
  points_ = &ctx.counter("points");
  rejected_ = &ctx.counter("frames_rejected");
}

void DepthToCloudStage::process(const Input& input) {
  const Ptr<msg::DepthImage> depth = input.get(in_);
  if (!depth) return;
  if (const std::optional<std::string> why = checkDepthImage(*depth)) {
    if (rejected_->value() == 0) {
      ctx_->log().warn("{} (at {:.6f} s): frame dropped (warned once, counted in frames_rejected)",
                       *why, toSeconds(depth->header.stamp));
    }
    rejected_->add();
    return;
  }
  DepthToCloudStats s;
  auto cloud = std::make_shared<msg::PointCloud>(depthToCloud(*depth, options_, &s));
  without_depth_->add(static_cast<std::int64_t>(s.without_depth));
  beyond_max_->add(static_cast<std::int64_t>(s.beyond_max_depth));
  points_->add(static_cast<std::int64_t>(cloud->points.size()));
  out_.emit(std::move(cloud));
}

}  // namespace strata::cloud
