#include "laser_odom_source.h"

#include <map>
#include <optional>

#include "rosbag_decode.h"
#include "strata/error.h"
#include "strata/formats/carmen.h"
#include "strata/formats/rosbag.h"
#include "strata/messages.h"

namespace strata::drivers {
namespace {

class CarmenLaserOdom : public LaserOdomSource {
 public:
  CarmenLaserOdom(const std::filesystem::path& path, const LaserOdomOptions& options) {
    // Pass 1: what the log holds. "auto" must know whether any ROBOTLASER1 line exists before
    // the first scan is played, and the totals let the dataset driver merge without reading
    // ahead to the end.
    // Malformed lines are reported from this pass: it sees every line, while playing may stop
    // before the end once every port has had its last message. A strict run fails here,
    // before any message flows.
    {
      formats::CarmenReader::Options first;
      first.strict = options.strict;
      first.warn = options.warn;
      formats::CarmenReader scan(path, first);
      formats::CarmenRecord r;
      while (scan.next(r)) {
        Stats& s = stats_[r.kind];
        if (s.count++ == 0) s.first = r.stamp;
        s.last = r.stamp;
      }
      lines_ = scan.linesRead();
      malformed_ = scan.malformed();
      unknown_ = scan.unknownKinds();
    }
    if (options.laser == "front") {
      laser_ = formats::CarmenKind::kFrontLaser;
    } else if (options.laser == "robotlaser1") {
      laser_ = formats::CarmenKind::kRobotLaser1;
    } else if (options.laser == "auto") {
      laser_ = count(formats::CarmenKind::kRobotLaser1) > 0 ? formats::CarmenKind::kRobotLaser1
                                                            : formats::CarmenKind::kFrontLaser;
    } else {
      throw InputError("param 'laser': '" + options.laser +
                       "' is not one of auto, front, robotlaser1");
    }
    odom_from_laser_ = count(formats::CarmenKind::kOdom) == 0;

    // The same lines are malformed again; they were reported above, so this pass is quiet.
    reader_ = std::make_unique<formats::CarmenReader>(path, formats::CarmenReader::Options{});
  }

  bool next(Item& item) override {
    if (pending_) {
      item = std::move(*pending_);
      pending_.reset();
      ++handed_out_;
      return true;
    }
    formats::CarmenRecord r;
    while (reader_->next(r)) {
      if (r.kind == formats::CarmenKind::kOdom) {
        if (odom_from_laser_) continue;  // cannot happen: no ODOM lines; kept for clarity
        item = {Port::kOdom, makeOdom(r.stamp, r.odom, r.tv, r.rv), r.line};
        ++handed_out_;
        return true;
      }
      if (r.kind != laser_) continue;
      item = {Port::kScan, makeScan(r), r.line};
      if (odom_from_laser_) {
        pending_ = Item{Port::kOdom, makeOdom(r.stamp, r.robot_pose, r.tv, r.rv), r.line};
      }
      ++handed_out_;
      return true;
    }
    return false;
  }

  std::size_t total(Port port) const override {
    if (port == Port::kScan || odom_from_laser_) return count(laser_);
    return count(formats::CarmenKind::kOdom);
  }
  double progress() const override {
    // Playing stops reading once every message is out; what is left is no message of ours.
    if (handed_out_ >= total(Port::kScan) + total(Port::kOdom)) return 1.0;
    return reader_->progress();
  }
  const std::filesystem::path& path() const override { return reader_->path(); }

  nlohmann::json summary() const override {
    nlohmann::json j = {
        {"file", path().string()},
        {"format", std::string("CARMEN log") + (reader_->gzipped() ? " (gzip)" : "")},
        {"laser_stream", formats::carmenKindName(laser_)},
        {"scans", total(Port::kScan)},
        {"odometry", total(Port::kOdom)},
        {"odometry_from", odom_from_laser_
                              ? std::string(formats::carmenKindName(laser_)) + " robot poses"
                              : "ODOM lines"},
        {"lines", lines_},
        {"malformed_lines", malformed_}};
    for (const auto& [kind, s] : stats_) {
      j[std::string(formats::carmenKindName(kind)) + "_lines"] = s.count;
    }
    const auto it = stats_.find(laser_);
    if (it != stats_.end()) {
      j["start"] = toSeconds(it->second.first);
      j["end"] = toSeconds(it->second.last);
    }
    return j;
  }

  std::string report() const override {
    std::string unknown;
    for (const auto& [name, n] : unknown_) {
      unknown +=
          (unknown.empty() ? "; skipped unknown kinds: " : ", ") + name + " x" + std::to_string(n);
    }
    return path().string() + ": " + std::to_string(lines_) + " lines, " +
           std::to_string(total(Port::kScan)) + " " + formats::carmenKindName(laser_) + " scans, " +
           std::to_string(total(Port::kOdom)) + " odometry messages" +
           (odom_from_laser_ ? " (from the laser lines: the log has no ODOM lines)" : "") +
           (malformed_ > 0 ? ", " + std::to_string(malformed_) + " malformed lines skipped" : "") +
           unknown;
  }

 private:
  struct Stats {
    std::size_t count = 0;
    Time first = 0, last = 0;
  };

  std::size_t count(formats::CarmenKind kind) const {
    const auto it = stats_.find(kind);
    return it == stats_.end() ? 0 : it->second.count;
  }

  static MessagePtr makeOdom(Time stamp, const Pose2d& pose, double tv, double rv) {
    auto odom = std::make_shared<msg::Odometry>();
    odom->header.stamp = stamp;
    odom->header.frame_id = "odom";
    odom->child_frame_id = "base_link";
    odom->pose = {pose.x, pose.y, normalizeAngle(pose.theta)};
    odom->vx = tv;
    odom->wz = rv;
    return odom;
  }

  static MessagePtr makeScan(const formats::CarmenRecord& r) {
    // The same conversion as driver.carmen with its default params: the dataset folder
    // format fixes the frame and takes the geometry from the log.
    auto scan = std::make_shared<msg::LaserScan>();
    scan->header.stamp = r.stamp;
    scan->header.frame_id = "base_laser";
    scan->angle_min = static_cast<float>(r.config.start_angle);
    scan->angle_increment = static_cast<float>(r.config.angular_resolution);
    scan->range_min = 0.f;
    scan->range_max = static_cast<float>(r.config.max_range);
    scan->ranges = r.ranges;
    if (!r.remissions.empty() && r.remissions.size() == r.ranges.size()) {
      scan->intensities = r.remissions;
    }
    return scan;
  }

  std::unique_ptr<formats::CarmenReader> reader_;
  std::map<formats::CarmenKind, Stats> stats_;
  std::size_t lines_ = 0, malformed_ = 0;  // of the whole file (first pass)
  std::map<std::string, std::size_t> unknown_;
  std::size_t handed_out_ = 0;
  formats::CarmenKind laser_ = formats::CarmenKind::kFrontLaser;
  bool odom_from_laser_ = false;
  std::optional<Item> pending_;  // the odometry of a laser line, handed out after its scan
};

// A ROS1 bag read with RosbagReader: sensor_msgs/LaserScan on /scan, nav_msgs/Odometry on
// /odom, decoded with rosbag_decode.h, stamped with their header stamps, in bag order.
class RosbagLaserOdom : public LaserOdomSource {
 public:
  RosbagLaserOdom(const std::filesystem::path& path, const LaserOdomOptions& options)
      : strict_(options.strict), warn_(options.warn) {
    formats::RosbagReader::Options o;
    o.strict = options.strict;
    o.warn = options.warn;
    reader_ = std::make_unique<formats::RosbagReader>(path, std::move(o));
    const struct {
      const char* topic;
      RosMessageType type;
      Port port;
    } wanted[] = {{kScanTopic, kRosLaserScan, Port::kScan},
                  {kOdomTopic, kRosOdometry, Port::kOdom}};
    routes_.assign(reader_->connections().size(), -1);
    for (const auto& w : wanted) {
      for (const formats::RosbagConnection* c : reader_->connectionsOf(w.topic)) {
        if (c->type != w.type.name || c->md5sum != w.type.md5sum) {
          throw InputError(path.string() + ": topic '" + w.topic + "': expected " + w.type.name +
                           " (md5sum " + w.type.md5sum + "), the bag has " +
                           (c->type.empty() ? "no type" : c->type) + " (md5sum " +
                           (c->md5sum.empty() ? "none" : c->md5sum) + ")");
        }
        routes_[c->index] = static_cast<int>(w.port);
        // A count of zero means the index does not know (a bag rebuilt by scanning).
        std::size_t& total = totals_[static_cast<int>(w.port)];
        total = c->messages == 0 || total == kUnknownTotal ? kUnknownTotal : total + c->messages;
      }
    }
  }

  bool next(Item& item) override {
    formats::RosbagMessageView m;
    while (reader_->next(m)) {
      const std::size_t conn = m.connection->index;
      if (conn >= routes_.size() || routes_[conn] < 0) continue;
      const Port port = static_cast<Port>(routes_[conn]);
      const std::size_t k = seen_[routes_[conn]]++;
      try {
        if (port == Port::kScan) {
          auto scan = std::make_shared<msg::LaserScan>();
          decodeLaserScan(m.data, m.size, *scan);
          item = {port, std::move(scan), k};
        } else {
          auto odom = std::make_shared<msg::Odometry>();
          decodeOdometry(m.data, m.size, *odom);
          item = {port, std::move(odom), k};
        }
        return true;
      } catch (const RosDecodeError& e) {
        const std::string text = path().string() + ": topic " + m.connection->topic + " message #" +
                                 std::to_string(k) + " (chunk at offset " +
                                 std::to_string(m.chunk_offset) + "): " + e.what();
        if (strict_) throw InputError(text);
        ++malformed_;
        if (warn_) warn_(text);
      }
    }
    return false;
  }

  std::size_t total(Port port) const override { return totals_[static_cast<int>(port)]; }
  double progress() const override {
    // As for CARMEN logs: once every scan and odometry message is out, what remains (tf,
    // images) is nothing this source plays.
    if (seen_[0] >= totals_[0] && seen_[1] >= totals_[1]) return 1.0;
    return reader_->progress();
  }
  const std::filesystem::path& path() const override { return reader_->path(); }

  nlohmann::json summary() const override {
    auto count = [](std::size_t n) -> nlohmann::json {
      return n == kUnknownTotal ? nlohmann::json("unknown") : nlohmann::json(n);
    };
    nlohmann::json j = {{"file", path().string()},
                        {"format", "ROS bag 2.0"},
                        {"compression", reader_->compression()},
                        {"scan_topic", kScanTopic},
                        {"odom_topic", kOdomTopic},
                        {"scans", count(totals_[0])},
                        {"odometry", count(totals_[1])}};
    if (reader_->start() != 0 || reader_->end() != 0) {
      j["start"] = toSeconds(reader_->start());
      j["end"] = toSeconds(reader_->end());
    }
    return j;
  }

  std::string report() const override {
    return path().string() + ": " + std::to_string(seen_[0]) + " " + kScanTopic + " and " +
           std::to_string(seen_[1]) + " " + kOdomTopic + " messages read" +
           (malformed_ > 0 ? ", " + std::to_string(malformed_) + " malformed skipped" : "");
  }

 private:
  static constexpr const char* kScanTopic = "/scan";
  static constexpr const char* kOdomTopic = "/odom";

  std::unique_ptr<formats::RosbagReader> reader_;
  bool strict_ = false;
  std::function<void(const std::string&)> warn_;
  std::vector<int> routes_;  // by connection index: the Port, or -1
  std::size_t totals_[2] = {0, 0};
  std::size_t seen_[2] = {0, 0};
  std::size_t malformed_ = 0;
};

}  // namespace

std::unique_ptr<LaserOdomSource> openRosbagLaserOdom(const std::filesystem::path& path,
                                                     const LaserOdomOptions& options) {
  return std::make_unique<RosbagLaserOdom>(path, options);
}

std::unique_ptr<LaserOdomSource> openCarmenLaserOdom(const std::filesystem::path& path,
                                                     const LaserOdomOptions& options) {
  return std::make_unique<CarmenLaserOdom>(path, options);
}

}  // namespace strata::drivers
