// driver.rosbag: a Source that plays a ROS1 bag (format 2.0) as LaserScan, Odometry,
// CameraImage and Transform messages. The file format is read by formats::RosbagReader
// (strata/formats/rosbag.h), messages are decoded by rosbag_decode.h.
//
// Contract
// - configure() opens params.path (through ctx.inputPath) and reads the bag's index (no
//   decompression). A file that is not a usable bag is an InputError naming the path.
// - Topics: scan_topic (sensor_msgs/LaserScan, default "/scan"), odom_topic
//   (nav_msgs/Odometry, "/odom"), tf_topic (tf2_msgs/TFMessage, "/tf") and image_topics
//   (sensor_msgs/Image or sensor_msgs/CompressedImage, default none); "" turns a topic off.
//   Every connection of a played topic must have the expected type and that type's md5sum,
//   else InputError "topic T: expected TYPE (md5sum M), the bag has TYPE2 (md5sum M2)". A
//   topic the params name that the bag lacks is an InputError listing the bag's topics,
//   except a topic left at its default: its port just stays silent (logged once).
// - Outputs, all in bag order (the recorder's order; see RosbagReader), stamped with each
//   message's header stamp:
//     scan  one LaserScan per message, ROS conventions kept (invalid readings stay in ranges);
//     odom  one Odometry per nav_msgs/Odometry message, or, with odom_from_tf, one per
//           odom_frame -> base_frame transform on tf_topic (leading '/' ignored when matching;
//           tf has no velocities, so vx = vy = wz = 0 there). odom_from_tf "auto" uses tf only
//           when odom_topic is not in the bag; true/false force it.
//     image one CameraImage per message of any image topic, frame_id from its header;
//     tf    (optional) one Transform per transform of each tf_topic message.
//   Header stamps can go backwards on a port in bag order (Intel: 631 scans); nothing is
//   reordered: each backwards step is counted ("stamps_backwards") and the first few logged.
// - A message whose payload does not match its type's layout is "FILE: topic T message #K
//   (chunk at offset N): reason" (K counts that topic's messages from 0 in bag order): a
//   warning and the message is skipped (counter "malformed_messages"), or with `strict` an
//   InputError. Damaged bag data (a cut file, corrupt chunks) is reported the same way by the
//   reader (counter "bag_warnings").
// - A port nobody consumes is not decoded.
// - progress(): bytes of the file consumed; summary(): the bag's index, instantly.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "rosbag_decode.h"
#include "strata/formats/rosbag.h"
#include "strata/messages.h"
#include "strata/stage.h"

namespace strata::drivers {

class RosbagDriver : public Source {
 public:
  static constexpr Port<msg::LaserScan> kScan{"scan"};
  static constexpr Port<msg::Odometry> kOdom{"odom"};
  static constexpr Port<msg::CameraImage> kImage{"image"};
  static constexpr Port<msg::Transform> kTf{"tf"};

  static StageSpec spec();

  void configure(StageContext& ctx) override;
  bool produce() override;
  double progress() const override;
  nlohmann::json summary() const override;
  void finish() override;

 private:
  enum class Role { kIgnore, kScan, kOdom, kTf, kImage, kCompressedImage };
  struct Route {
    Role role = Role::kIgnore;
    std::size_t topic = 0;  // slot in topic_names_ / topic_counts_
  };
  // Stamp order on one output port.
  struct Order {
    const char* port;
    std::optional<Time> last;
  };

  // Checks a configured topic and routes its connections; returns whether the bag has it.
  bool route(const std::string& param, const std::string& topic, const std::string& fallback,
             const std::vector<RosMessageType>& accepted, Role role);
  bool handle(const formats::RosbagMessageView& m);
  void malformed(const formats::RosbagMessageView& m, const Route& r, const std::string& reason);
  // Decodes m into a fresh M, checks its stamp's order, counts it and emits it on port; false
  // (nothing decoded) when the port is not wired.
  template <class M, class Decode>
  bool emitDecoded(const formats::RosbagMessageView& m, const OutputPort<M>& port, Order& order,
                   std::size_t& count, Counter& counter, Decode decode);
  void checkOrder(Order& order, Time stamp, const std::string& topic);
  void warnLimited(const std::string& text);

  StageContext* ctx_ = nullptr;
  std::unique_ptr<formats::RosbagReader> reader_;
  OutputPort<msg::LaserScan> scan_out_;
  OutputPort<msg::Odometry> odom_out_;
  OutputPort<msg::CameraImage> image_out_;
  OutputPort<msg::Transform> tf_out_;

  bool strict_ = false;
  bool odom_from_tf_ = false;
  std::string odom_frame_;
  std::string base_frame_;

  std::vector<Route> routes_;  // by RosbagConnection::index
  std::vector<std::string> topic_names_;
  std::vector<std::uint64_t> topic_counts_;
  std::vector<RosTransform> transforms_;  // reused

  Order scan_order_{"scan", std::nullopt};
  Order odom_order_{"odom", std::nullopt};
  Order image_order_{"image", std::nullopt};
  Order tf_order_{"tf", std::nullopt};
  std::size_t scans_ = 0, odoms_ = 0, images_ = 0, transforms_out_ = 0;
  std::size_t backwards_ = 0, malformed_ = 0, warnings_logged_ = 0;
  Counter* scans_counter_ = nullptr;
  Counter* odom_counter_ = nullptr;
  Counter* image_counter_ = nullptr;
  Counter* tf_counter_ = nullptr;
  Counter* malformed_counter_ = nullptr;
  Counter* backwards_counter_ = nullptr;
  Counter* bag_warnings_counter_ = nullptr;
};

}  // namespace strata::drivers
