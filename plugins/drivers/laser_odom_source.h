// LaserOdomSource: the laser + odometry part of a dataset folder, whatever file holds it.
//
// driver.dataset reads its scans and odometry through this interface so that the file format
// (scan.clf today, scan.bag once the ROS bag reader is wired in) is one small class and the
// merging of streams is written once.
//
// Contract of every implementation
// - Opening reads the whole file's index (or makes one pass over it) so that total() is known
//   before the first next(): the dataset driver uses the totals to decide when a port has
//   nothing more coming, without reading the whole file ahead. kUnknownTotal (a bag without
//   usable index counts) makes it read ahead until the port's next message or the end.
// - next() hands out messages in file order, each tagged with its port; each port's messages
//   are exactly total(port) of them. Stamps are the file's; nothing is reordered (a log whose
//   stamps jitter backwards is played in file order, as driver.carmen does).
// - Bad input is a strata::InputError naming the file (and line where there is one).
//
// CarmenLaserOdom (openCarmenLaserOdom): a CARMEN log read with formats::CarmenReader
// (strata/formats/carmen.h).
// - laser "front" plays FLASER lines, "robotlaser1" ROBOTLASER1 lines, "auto" ROBOTLASER1 if
//   the log has any, else FLASER. Scans get frame id "base_laser", the line's geometry
//   (ROBOTLASER1) or CARMEN's guess for FLASER (guessFlaserGeometry()), range_min 0 and
//   range_max from the line; readings are copied unchanged.
// - Odometry (frame "odom", child "base_link", vx = tv, wz = rv) comes from ODOM lines; a log
//   without any (MIT CSAIL) gets it from the robot pose inside each played laser line.
// - Malformed lines are found by the first pass, at open: with `strict` the first one is an
//   InputError then; otherwise each is reported once through `warn` and skipped (playing
//   skips the same lines silently).
//
// RosbagLaserOdom (openRosbagLaserOdom): a ROS1 bag read with formats::RosbagReader
// (strata/formats/rosbag.h) and driver.rosbag's decoders: sensor_msgs/LaserScan on /scan,
// nav_msgs/Odometry on /odom, stamped with their header stamps, frames as written; `laser`
// does not apply. A topic of another type (or md5sum) is an InputError; a missing topic
// leaves its port silent. A message that does not decode is warned about and skipped
// (InputError with `strict`), as is damaged bag data.
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "strata/message.h"

namespace strata::drivers {

class LaserOdomSource {
 public:
  enum class Port { kScan = 0, kOdom = 1 };
  struct Item {
    Port port = Port::kScan;
    MessagePtr message;
    std::size_t line = 0;  // where in the file it came from (line, or message index), for logs
  };

  static constexpr std::size_t kUnknownTotal = static_cast<std::size_t>(-1);

  virtual ~LaserOdomSource() = default;
  virtual bool next(Item& item) = 0;
  virtual std::size_t total(Port port) const = 0;
  // Fraction of the file consumed by next(), in [0, 1].
  virtual double progress() const = 0;
  virtual const std::filesystem::path& path() const = 0;
  // What the file holds, for Source::summary(): format, chosen streams, counts, time span.
  virtual nlohmann::json summary() const = 0;
  // One line for the log once playing is over (lines read, skipped kinds, malformed lines).
  virtual std::string report() const = 0;
};

struct LaserOdomOptions {
  std::string laser = "auto";  // "auto", "front", "robotlaser1"
  bool strict = false;
  std::function<void(const std::string&)> warn;  // malformed lines, "FILE:LINE: reason"
};

std::unique_ptr<LaserOdomSource> openCarmenLaserOdom(const std::filesystem::path& path,
                                                     const LaserOdomOptions& options);
std::unique_ptr<LaserOdomSource> openRosbagLaserOdom(const std::filesystem::path& path,
                                                     const LaserOdomOptions& options);

}  // namespace strata::drivers
