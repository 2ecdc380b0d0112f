// The core message types of Strata. Field names and conventions follow the ROS
// messages their names recall, so that data converts without surprises.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "strata/geometry.h"
#include "strata/message.h"

namespace octomap {
class OcTree;
}

namespace strata::msg {

// As sensor_msgs/LaserScan. Beam i points at angle_min + i * angle_increment in
// the header's frame. A reading outside [range_min, range_max], zero or NaN is
// invalid: it stays in `ranges` (indices keep their angle) and must never be
// turned into an obstacle. A reading of range_max or more is a max-range miss.
struct LaserScan : Message {
  STRATA_MESSAGE("LaserScan")
  float angle_min = 0.f;
  float angle_increment = 0.f;
  float time_increment = 0.f;  // seconds between beams
  float scan_time = 0.f;       // seconds between scans
  float range_min = 0.f;
  float range_max = 0.f;
  std::vector<float> ranges;
  std::vector<float> intensities;  // empty or same size as ranges

  float angleMax() const {
    return ranges.empty() ? angle_min
                          : angle_min + angle_increment * static_cast<float>(ranges.size() - 1);
  }
  bool valid(std::size_t i) const {
    const float r = ranges[i];
    return std::isfinite(r) && r > 0.f && r >= range_min && r < range_max;
  }
};

// A planar pose estimate of child_frame_id ("base_link") in header.frame_id
// ("map" for SLAM). covariance is row-major over (x, y, theta); zeros = unknown.
struct Pose2D : Message {
  STRATA_MESSAGE("Pose2D")
  std::string child_frame_id = "base_link";
  Pose2d pose;
  std::array<double, 9> covariance{};
};

// A whole planar trajectory as a SLAM back end estimates it now: the pose of child_frame_id in
// header.frame_id at each scan the back end placed, in the order the scans arrived (node i is
// the i-th scan; stamps may repeat or go backwards on jittered logs, the order is what joins a
// node to its scan). A back end emits a new one, with a higher revision, whenever it moved its
// poses (an optimisation, a closed loop); a stage that built something from earlier poses
// rebuilds from the newest. header.stamp is the newest node's stamp.
struct Trajectory2D : Message {
  STRATA_MESSAGE("Trajectory2D")
  struct Node {
    Time stamp = 0;
    Pose2d pose;
  };
  std::string child_frame_id = "base_link";
  std::vector<Node> nodes;
  std::uint64_t revision = 0;
};

// Wheel odometry as nav_msgs/Odometry, reduced to the plane: pose of
// child_frame_id in header.frame_id ("odom"), velocity in child_frame_id.
struct Odometry : Message {
  STRATA_MESSAGE("Odometry")
  std::string child_frame_id = "base_link";
  Pose2d pose;
  double vx = 0.0, vy = 0.0, wz = 0.0;
};

// A rigid 3D transform: the pose of child_frame_id in header.frame_id.
struct Transform : Message {
  STRATA_MESSAGE("Transform")
  std::string child_frame_id;
  Eigen::Isometry3d transform = Eigen::Isometry3d::Identity();
};

// A plain image buffer, as sensor_msgs/Image. Encodings: "mono8", "rgb8",
// "bgr8", "mono16", "32FC1". Rows are `step` bytes apart.
struct Image {
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::string encoding;
  std::uint32_t step = 0;
  std::vector<std::uint8_t> data;
};

// Pinhole intrinsics of a rectified camera, pixels.
struct CameraIntrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  std::uint32_t width = 0, height = 0;
};

// Calibration of a rectified stereo pair: left intrinsics, baseline in metres
// (right camera at +baseline along the left camera's x axis), and the pose of
// the left camera (optical frame: z forward, x right, y down) in the laser
// frame.
struct StereoCalibration {
  CameraIntrinsics left;
  double baseline = 0.0;
  Eigen::Isometry3d laser_to_camera = Eigen::Isometry3d::Identity();
  double laser_height = 0.0;  // height of the laser plane above the floor, metres
};

// One camera image taken at header.stamp (sensor_msgs/Image; compressed
// images are decoded by the driver). header.frame_id names the camera.
struct CameraImage : Message {
  STRATA_MESSAGE("CameraImage")
  Image image;
};

// A rectified stereo pair taken at header.stamp.
struct StereoFrame : Message {
  STRATA_MESSAGE("StereoFrame")
  Image left;
  Image right;
  StereoCalibration calibration;
};

// Metric depth along the optical axis, row-major, metres; NaN = no depth.
struct DepthImage : Message {
  STRATA_MESSAGE("DepthImage")
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::vector<float> depth;
  CameraIntrinsics intrinsics;  // for this image's resolution
  StereoCalibration calibration;  // of the pair it came from
  float at(std::uint32_t u, std::uint32_t v) const { return depth[v * width + u]; }
};

// Left-image disparity of a rectified pair, pixels, row-major; NaN = no match.
// Depth = fx * baseline / disparity.
struct DisparityImage : Message {
  STRATA_MESSAGE("DisparityImage")
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::vector<float> disparity;
  StereoCalibration calibration;  // of the pair it came from
  float at(std::uint32_t u, std::uint32_t v) const { return disparity[v * width + u]; }
};

// An unordered set of points in header.frame_id, metres. sensor_origin is where the rays that
// measured them start, in the same frame (as pcl::PointCloud's sensor_origin_): a mapper carves
// free space from there to each point. A camera's cloud in its own optical frame has the origin
// (0, 0, 0); the same cloud moved into the laser frame has the camera's position there.
struct PointCloud : Message {
  STRATA_MESSAGE("PointCloud")
  std::vector<Eigen::Vector3f> points;
  Eigen::Vector3f sensor_origin = Eigen::Vector3f::Zero();
};

// A 2D occupancy grid in header.frame_id. Cell (col, row) covers
// [origin.x + col * resolution, +resolution) x [origin.y + row * resolution, +resolution)
// (map_server convention: row 0 is the lowest y). Each cell holds the occupancy
// probability in [0, 1], or kUnknown where nothing was observed.
struct OccupancyGrid2D : Message {
  STRATA_MESSAGE("OccupancyGrid2D")
  static constexpr float kUnknown = -1.f;
  double resolution = 0.05;
  Pose2d origin;  // pose of cell (0, 0)'s lower-left corner; theta is 0 for Strata grids
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::vector<float> probability;  // row-major, width * height

  float at(std::uint32_t col, std::uint32_t row) const { return probability[row * width + col]; }
  bool known(std::uint32_t col, std::uint32_t row) const { return at(col, row) >= 0.f; }
};

// A 3D occupancy map: an OctoMap octree (Hornung et al. 2013) in header.frame_id, shared and
// never modified after it is emitted. The SDK only declares octomap::OcTree; a stage that reads
// the tree includes <octomap/OcTree.h> and links OctoMap. The tree's own thresholds decide
// occupied (P > occupancy threshold) and free; a node that is absent is unknown.
struct OcTree : Message {
  STRATA_MESSAGE("OcTree")
  std::shared_ptr<const octomap::OcTree> tree;
};

}  // namespace strata::msg
