// driver.carmen: a Source that plays back a CARMEN log (plain or gzip) as LaserScan and
// Odometry messages.
//
// Contract
// - configure() opens params.path (through ctx.inputPath); a missing or unreadable file is an
//   InputError naming the path. range_min >= range_max is an InputError.
// - One laser stream is played, chosen by `laser`: "front" (FLASER), "rear" (RLASER),
//   "robotlaser1" (ROBOTLASER1) or "auto" (whichever of those kinds appears first).
// - `scan` (LaserScan, frame `frame_id`, default "base_laser"): one message per line of the
//   chosen stream. ROBOTLASER1 lines carry their geometry and maximum range; FLASER/RLASER
//   lines do not, and get CARMEN's own assumption (guessFlaserGeometry(): first beam at
//   -90 deg, 1 deg spacing for 180/181 beams, 0.5 deg for 360/361) unless `angle_min` / `fov`
//   override it (fov spreads over n - 1 gaps; fov alone centres the scan on the x axis).
//   Readings are copied as they are: those at or above range_max (SICK no-return 81.91)
//   stay in `ranges` as max-range misses, as LaserScan documents. ROBOTLASER1 remissions
//   become `intensities` when there is one per beam.
// - `odom` (Odometry, frame "odom", child "base_link"): one per ODOM line (pose x y theta,
//   vx = tv, wz = rv). With odom_from_laser, ODOM lines are ignored and the odometry pose
//   embedded in each line of the chosen laser stream is emitted instead (FLASER odom_x/y/theta,
//   ROBOTLASER1 robot pose and tv/rv), for logs that have no ODOM lines (MIT CSAIL).
//   odom_from_laser "auto" (the default) reads that from the log: the first ODOM line or chosen
//   laser line decides (an ODOM line first: ODOM lines; a laser line first: the laser lines'
//   odometry, as in a log without ODOM lines), logged once.
// - Stamps are the lines' IPC timestamps (third field from the end), in ns, rounded.
// - Order: messages leave in file order. Some logs (Intel) have stamps that jitter backwards;
//   the file order is the true sequence there, so nothing is reordered: each backwards step
//   on a port is counted ("stamps_backwards") and the first few are logged.
// - Malformed lines are warnings "FILE:LINE: reason" and skipped (counter "malformed_lines",
//   total logged by finish()); with `strict` the first one ends the run with InputError.
//   Unknown message kinds are skipped and counted ("unknown_messages").
// - progress(): fraction of the file's bytes read.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "strata/formats/carmen.h"
#include "strata/messages.h"
#include "strata/stage.h"

namespace strata::drivers {

class CarmenDriver : public Source {
 public:
  static constexpr Port<msg::LaserScan> kScan{"scan"};
  static constexpr Port<msg::Odometry> kOdom{"odom"};

  static StageSpec spec();

  void configure(StageContext& ctx) override;
  bool produce() override;
  double progress() const override;
  void finish() override;

 private:
  enum class Stream { kFront, kRear, kRobotLaser1, kAuto };

  // Emits what `record` produces; returns whether anything was emitted.
  bool handle(const formats::CarmenRecord& record);
  bool isSelectedLaser(formats::CarmenKind kind);
  std::shared_ptr<msg::LaserScan> makeScan(const formats::CarmenRecord& record) const;
  void checkOrder(const char* port, Time stamp, std::optional<Time>& last, std::size_t line);

  StageContext* ctx_ = nullptr;
  std::unique_ptr<formats::CarmenReader> reader_;
  OutputPort<msg::LaserScan> scan_out_;
  OutputPort<msg::Odometry> odom_out_;

  Stream stream_ = Stream::kFront;
  // The laser kind played; set on first sight for kAuto.
  std::optional<formats::CarmenKind> chosen_;
  std::optional<bool> odom_from_laser_;  // unset: "auto", not decided yet
  std::string frame_id_;
  double range_min_ = 0.0;
  std::optional<double> range_max_;
  std::optional<double> angle_min_;
  std::optional<double> fov_;

  std::optional<Time> last_scan_stamp_;
  std::optional<Time> last_odom_stamp_;
  std::size_t scans_ = 0, odoms_ = 0, backwards_ = 0, warnings_logged_ = 0;
  Counter* scans_counter_ = nullptr;
  Counter* odom_counter_ = nullptr;
  Counter* malformed_counter_ = nullptr;
  Counter* unknown_counter_ = nullptr;
  Counter* backwards_counter_ = nullptr;
};

}  // namespace strata::drivers
