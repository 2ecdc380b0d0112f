#include "laser_odom_source.h"

#include <map>
#include <optional>

#include "carmen_reader.h"
#include "strata/error.h"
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
      CarmenReader::Options first;
      first.strict = options.strict;
      first.warn = options.warn;
      CarmenReader scan(path, first);
      CarmenRecord r;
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
      laser_ = CarmenKind::kFrontLaser;
    } else if (options.laser == "robotlaser1") {
      laser_ = CarmenKind::kRobotLaser1;
    } else if (options.laser == "auto") {
      laser_ =
          count(CarmenKind::kRobotLaser1) > 0 ? CarmenKind::kRobotLaser1 : CarmenKind::kFrontLaser;
    } else {
      throw InputError("param 'laser': '" + options.laser +
                       "' is not one of auto, front, robotlaser1");
    }
    odom_from_laser_ = count(CarmenKind::kOdom) == 0;

    // The same lines are malformed again; they were reported above, so this pass is quiet.
    reader_ = std::make_unique<CarmenReader>(path, CarmenReader::Options{});
  }

  bool next(Item& item) override {
    if (pending_) {
      item = std::move(*pending_);
      pending_.reset();
      ++handed_out_;
      return true;
    }
    CarmenRecord r;
    while (reader_->next(r)) {
      if (r.kind == CarmenKind::kOdom) {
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
    return count(CarmenKind::kOdom);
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
        {"laser_stream", carmenKindName(laser_)},
        {"scans", total(Port::kScan)},
        {"odometry", total(Port::kOdom)},
        {"odometry_from",
         odom_from_laser_ ? std::string(carmenKindName(laser_)) + " robot poses" : "ODOM lines"},
        {"lines", lines_},
        {"malformed_lines", malformed_}};
    for (const auto& [kind, s] : stats_) {
      j[std::string(carmenKindName(kind)) + "_lines"] = s.count;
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
           std::to_string(total(Port::kScan)) + " " + carmenKindName(laser_) + " scans, " +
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

  std::size_t count(CarmenKind kind) const {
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

  static MessagePtr makeScan(const CarmenRecord& r) {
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

  std::unique_ptr<CarmenReader> reader_;
  std::map<CarmenKind, Stats> stats_;
  std::size_t lines_ = 0, malformed_ = 0;  // of the whole file (first pass)
  std::map<std::string, std::size_t> unknown_;
  std::size_t handed_out_ = 0;
  CarmenKind laser_ = CarmenKind::kFrontLaser;
  bool odom_from_laser_ = false;
  std::optional<Item> pending_;  // the odometry of a laser line, handed out after its scan
};

}  // namespace

std::unique_ptr<LaserOdomSource> openCarmenLaserOdom(const std::filesystem::path& path,
                                                     const LaserOdomOptions& options) {
  return std::make_unique<CarmenLaserOdom>(path, options);
}

}  // namespace strata::drivers
