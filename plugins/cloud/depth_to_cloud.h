// depth.to_cloud: a depth image as a point cloud, through the image's own pinhole intrinsics.
//
// Contract
// - Input `depth` (DepthImage: metres along the optical axis, row-major, NaN = no depth, with
//   its intrinsics for this resolution and the calibration of the pair it came from); output
//   `cloud` (PointCloud), one per accepted image, with the image's stamp.
// - Pixel (u, v) with depth z > 0 becomes the optical-frame point
//   (z (u - cx) / fx, z (v - cy) / fy, z) (z forward, x right, y down; pixel centres at integer
//   coordinates, as the stereo plugin's projections), computed in double and stored as float.
//   Points follow the pixels' row-major order. An image without a single depth still yields
//   an (empty) cloud.
// - Param `frame`: "camera" keeps the optical frame; frame_id = the image's frame_id, or param
//   `camera_frame` where the image has none; sensor_origin (0, 0, 0). "laser" moves each point
//   by calibration.laser_to_camera (the camera's pose in the laser frame:
//   p_laser = laser_to_camera * p_camera); frame_id = param `laser_frame`; sensor_origin =
//   laser_to_camera.translation().
// - Param `max_depth` (0: no limit): pixels deeper than it are not points.
// - Counters: pixels_without_depth (NaN, infinite, zero or negative depth: never points),
//   pixels_beyond_max_depth, points (points emitted), frames_rejected (see below).
// - An image whose buffer does not hold width * height values, whose intrinsics are for
//   another size, or whose fx, fy are not finite and > 0 (or cx, cy not finite) is dropped: no
//   output, counted in frames_rejected, warned about once per run with the reason.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "strata/messages.h"
#include "strata/stage.h"

namespace strata::cloud {

// The stage's params (depth.to_cloud.json owns their defaults; configure() sets every field).
struct DepthToCloudOptions {
  bool laser_frame = false;  // param frame == "laser"; false: the camera's optical frame
  std::string camera_frame;
  std::string laser_frame_id;  // param laser_frame
  double max_depth = 0.0;      // 0: no limit
};

struct DepthToCloudStats {
  std::uint64_t without_depth = 0;
  std::uint64_t beyond_max_depth = 0;
};

// Why `depth` cannot be projected (its sizes or intrinsics), or nullopt if it can.
std::optional<std::string> checkDepthImage(const msg::DepthImage& depth);

// The cloud of an image that passed checkDepthImage(), with its header and sensor origin set.
msg::PointCloud depthToCloud(const msg::DepthImage& depth, const DepthToCloudOptions& options,
                             DepthToCloudStats* stats);

class DepthToCloudStage : public Stage {
 public:
  static constexpr Port<msg::DepthImage> kDepth{"depth"};
  static constexpr Port<msg::PointCloud> kCloud{"cloud"};

  static StageSpec spec();

  void configure(StageContext& ctx) override;
  void process(const Input& input) override;

  // The options configure() read from the params.
  const DepthToCloudOptions& options() const { return options_; }

 private:
  StageContext* ctx_ = nullptr;
  DepthToCloudOptions options_;
  InputPort<msg::DepthImage> in_;
  OutputPort<msg::PointCloud> out_;
  Counter* without_depth_ = nullptr;
  Counter* beyond_max_ = nullptr;
  Counter* points_ = nullptr;
  Counter* rejected_ = nullptr;
};

}  // namespace strata::cloud
