// Decoders from the ROS1 serialization of the message types that driver.rosbag plays into
// Strata messages.
//
// ROS1 serialization (ROS wiki, "roscpp/Overview/MessagesSerializationAndAdaptingTypes" and
// "msg"): fields in declaration order, no padding, little-endian; string = uint32 length +
// bytes; variable array = uint32 count + elements; fixed array (float64[36]) = elements only;
// time = uint32 sec + uint32 nsec; std_msgs/Header = uint32 seq, time stamp, string frame_id.
//
// Contract
// - Each decoder reads exactly one message from `data[0, size)`. A payload shorter than its
//   layout, an array count that does not fit in what is left, or bytes left over after the
//   last field throw RosDecodeError saying which field and how many bytes; nothing is
//   allocated beyond what the payload really holds.
// - Stamps become int64 ns (sec * 1e9 + nsec); frame ids are kept as written.
// - sensor_msgs/LaserScan keeps the ROS conventions (angles, ranges, invalid readings all
//   stay); angle_max is not stored (Strata derives it from the beam count).
// - nav_msgs/Odometry is reduced to the plane: x, y and the yaw of the orientation quaternion;
//   twist linear.x, linear.y, angular.z; covariances are read past.
// - sensor_msgs/Image: mono8, rgb8, bgr8 (and little-endian mono16, 32FC1, which
//   strata::msg::Image also carries) are copied; other encodings are an error naming them.
// - sensor_msgs/CompressedImage: png/jpeg data decoded with OpenCV (8-bit grey -> mono8,
//   colour -> bgr8 with any alpha dropped, 16-bit grey -> mono16).
#pragma once

#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "strata/messages.h"

namespace strata::drivers {

class RosDecodeError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The ROS types driver.rosbag decodes, with the md5sum of each one's definition (what
// genmsg computes and every publisher puts in its connection header).
struct RosMessageType {
  const char* name;
  const char* md5sum;
};
inline constexpr RosMessageType kRosLaserScan{"sensor_msgs/LaserScan",
                                              "90c7ef2dc6895d81024acba2ac42f369"};
inline constexpr RosMessageType kRosOdometry{"nav_msgs/Odometry",
                                             "cd5e73d190d741a2f92e81eda573aca7"};
inline constexpr RosMessageType kRosTfMessage{"tf2_msgs/TFMessage",
                                              "94810edda583a504dfda3829e70d7eec"};
inline constexpr RosMessageType kRosImage{"sensor_msgs/Image", "060021388200f6f0f447d0fcd9c64743"};
inline constexpr RosMessageType kRosCompressedImage{"sensor_msgs/CompressedImage",
                                                    "8f7a12909da2c9d3332d540a0977563f"};

// One geometry_msgs/TransformStamped.
struct RosTransform {
  Header header;
  std::string child_frame_id;
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
};

// Yaw of a quaternion (rotation about z of its ZYX Euler angles), radians in [-pi, pi].
double yawOf(double x, double y, double z, double w);

void decodeLaserScan(const std::uint8_t* data, std::size_t size, msg::LaserScan& out);
void decodeOdometry(const std::uint8_t* data, std::size_t size, msg::Odometry& out);
// Fills `out` (cleared first) with the message's transforms.
void decodeTfMessage(const std::uint8_t* data, std::size_t size, std::vector<RosTransform>& out);
void decodeImage(const std::uint8_t* data, std::size_t size, msg::CameraImage& out);
void decodeCompressedImage(const std::uint8_t* data, std::size_t size, msg::CameraImage& out);

}  // namespace strata::drivers
