#include "carmen_driver.h"

#include <spdlog/spdlog.h>

#include <cmath>

#include "strata_drivers_schemas.h"

namespace strata::drivers {
namespace {

// A broken log can hold thousands of bad lines; the first ones say what is wrong, the count
// at the end says how much.
constexpr std::size_t kMaxLoggedWarnings = 20;

}  // namespace

StageSpec CarmenDriver::spec() {
  StageSpec s;
  s.type = "driver.carmen";
  s.summary = "Plays a CARMEN log (.clf/.log, plain or gzip) as laser scans and odometry";
  s.outputs = {
      portSpec(kScan, "one laser stream of the log (param laser)"),
      portSpec(kOdom, "wheel odometry from ODOM lines"),
  };
  s.params_schema = strata_schemas::driver_carmen;
  // The record names the reader plays or skips; gzip logs by name only (the probe reads no
  // compressed data).
  s.probe.param = "path";
  s.probe.line_prefixes = {"FLASER", "RLASER", "ROBOTLASER1", "ODOM", "PARAM", "SYNC"};
  s.probe.extensions = {".clf", ".log", ".gz"};
  return s;
}

void CarmenDriver::configure(StageContext& ctx) {
  ctx_ = &ctx;
  const Params& p = ctx.params();
  const std::string laser = p.get<std::string>("laser");
  if (laser == "front") {
    stream_ = Stream::kFront;
    chosen_ = formats::CarmenKind::kFrontLaser;
  } else if (laser == "rear") {
    stream_ = Stream::kRear;
    chosen_ = formats::CarmenKind::kRearLaser;
  } else if (laser == "robotlaser1") {
    stream_ = Stream::kRobotLaser1;
    chosen_ = formats::CarmenKind::kRobotLaser1;
  } else if (laser == "auto") {
    stream_ = Stream::kAuto;
  } else {
    throw InputError("param 'laser': '" + laser + "' is not one of front, rear, robotlaser1, auto");
  }
  const nlohmann::json& from_laser = p.json().at("odom_from_laser");
  if (from_laser.is_boolean()) {
    odom_from_laser_ = from_laser.get<bool>();
  } else if (from_laser != "auto") {
    throw InputError("param 'odom_from_laser': expected true, false or \"auto\"");
  }
  frame_id_ = p.get<std::string>("frame_id");
  range_min_ = p.get<double>("range_min");
  if (p.has("range_max")) range_max_ = p.get<double>("range_max");
  if (p.has("angle_min")) angle_min_ = p.get<double>("angle_min");
  if (p.has("fov")) fov_ = p.get<double>("fov");
  if (range_max_ && !(*range_max_ > range_min_)) {
    throw InputError("param 'range_max' (" + std::to_string(*range_max_) +
                     ") must be greater than 'range_min' (" + std::to_string(range_min_) + ")");
  }

  scan_out_ = ctx.output(kScan);
  odom_out_ = ctx.output(kOdom);
  scans_counter_ = &ctx.counter("scans");
  odom_counter_ = &ctx.counter("odometry");
  malformed_counter_ = &ctx.counter("malformed_lines");
  unknown_counter_ = &ctx.counter("unknown_messages");
  backwards_counter_ = &ctx.counter("stamps_backwards");

  formats::CarmenReader::Options options;
  options.strict = p.get<bool>("strict");
  options.warn = [this](const std::string& text) {
    malformed_counter_->add();
    if (warnings_logged_ < kMaxLoggedWarnings) {
      ctx_->log().warn("{} (line skipped)", text);
    } else if (warnings_logged_ == kMaxLoggedWarnings) {
      ctx_->log().warn("further malformed lines are counted but not logged");
    }
    ++warnings_logged_;
  };
  reader_ = std::make_unique<formats::CarmenReader>(ctx.inputPath(p.get<std::string>("path")),
                                                    std::move(options));
}

bool CarmenDriver::produce() {
  formats::CarmenRecord record;
  while (reader_->next(record)) {
    if (handle(record)) return true;
  }
  return false;
}

double CarmenDriver::progress() const { return reader_ ? reader_->progress() : -1.0; }

bool CarmenDriver::isSelectedLaser(formats::CarmenKind kind) {
  if (kind == formats::CarmenKind::kOdom) return false;
  if (!chosen_) {
    chosen_ = kind;  // "auto": the first laser kind in the file decides
    ctx_->log().info("laser: auto picked the {} stream", formats::carmenKindName(kind));
  }
  return kind == *chosen_;
}

void CarmenDriver::checkOrder(const char* port, Time stamp, std::optional<Time>& last,
                              std::size_t line) {
  if (last && stamp < *last) {
    ++backwards_;
    backwards_counter_->add();
    if (backwards_ <= 5) {
      ctx_->log().warn("{}:{}: {} stamp goes back {:.6f} s; kept in file order",
                       reader_->path().string(), line, port, toSeconds(*last - stamp));
    }
  }
  last = stamp;
}

std::shared_ptr<msg::LaserScan> CarmenDriver::makeScan(const formats::CarmenRecord& r) const {
  auto scan = std::make_shared<msg::LaserScan>();
  scan->header.stamp = r.stamp;
  scan->header.frame_id = frame_id_;
  const std::size_t n = r.ranges.size();
  double angle_min = r.config.start_angle;
  double increment = r.config.angular_resolution;
  if (!r.has_config && (angle_min_ || fov_)) {
    // The line has no geometry; the user's overrides replace CARMEN's guess.
    if (fov_) increment = n > 1 ? *fov_ / static_cast<double>(n - 1) : 0.0;
    angle_min = angle_min_ ? *angle_min_ : (fov_ ? -*fov_ / 2.0 : angle_min);
  }
  scan->angle_min = static_cast<float>(angle_min);
  scan->angle_increment = static_cast<float>(increment);
  scan->range_min = static_cast<float>(range_min_);
  scan->range_max = static_cast<float>(range_max_ ? *range_max_ : r.config.max_range);
  scan->ranges = r.ranges;
  if (!r.remissions.empty() && r.remissions.size() == n) scan->intensities = r.remissions;
  return scan;
}

bool CarmenDriver::handle(const formats::CarmenRecord& r) {
  bool emitted = false;
  if (!odom_from_laser_ && (r.kind == formats::CarmenKind::kOdom || isSelectedLaser(r.kind))) {
    // "auto": the log's first odometry-carrying line says where its odometry is.
    odom_from_laser_ = r.kind != formats::CarmenKind::kOdom;
    ctx_->log().info("odom_from_laser auto: {}", *odom_from_laser_
                                                     ? "the laser lines come first: odometry from "
                                                       "them (ODOM lines, if any, ignored)"
                                                     : "odometry from the ODOM lines");
  }
  if (r.kind == formats::CarmenKind::kOdom) {
    if (*odom_from_laser_) return false;
    checkOrder("odom", r.stamp, last_odom_stamp_, r.line);
    auto odom = std::make_shared<msg::Odometry>();
    odom->header.stamp = r.stamp;
    odom->header.frame_id = "odom";
    odom->child_frame_id = "base_link";
    odom->pose = {r.odom.x, r.odom.y, normalizeAngle(r.odom.theta)};
    odom->vx = r.tv;
    odom->wz = r.rv;
    ++odoms_;
    odom_counter_->add();
    if (odom_out_.connected()) {
      odom_out_.emit(std::move(odom));
      emitted = true;
    }
    return emitted;
  }
  if (!isSelectedLaser(r.kind)) return false;
  checkOrder("scan", r.stamp, last_scan_stamp_, r.line);
  ++scans_;
  scans_counter_->add();
  if (scan_out_.connected()) {
    scan_out_.emit(makeScan(r));
    emitted = true;
  }
  if (*odom_from_laser_) {
    checkOrder("odom", r.stamp, last_odom_stamp_, r.line);
    auto odom = std::make_shared<msg::Odometry>();
    odom->header.stamp = r.stamp;
    odom->header.frame_id = "odom";
    odom->child_frame_id = "base_link";
    odom->pose = {r.robot_pose.x, r.robot_pose.y, normalizeAngle(r.robot_pose.theta)};
    odom->vx = r.tv;  // ROBOTLASER1 only; FLASER carries no velocity
    odom->wz = r.rv;
    ++odoms_;
    odom_counter_->add();
    if (odom_out_.connected()) {
      odom_out_.emit(std::move(odom));
      emitted = true;
    }
  }
  return emitted;
}

void CarmenDriver::finish() {
  if (!reader_) return;
  unknown_counter_->add(static_cast<std::int64_t>(reader_->unknownTotal()));
  std::string unknown;
  for (const auto& [name, count] : reader_->unknownKinds()) {
    unknown += (unknown.empty() ? "" : ", ") + name + " x" + std::to_string(count);
  }
  ctx_->log().info("{}: {} lines, {} scans, {} odometry messages{}{}", reader_->path().string(),
                   reader_->linesRead(), scans_, odoms_,
                   unknown.empty() ? "" : "; skipped unknown kinds: ", unknown);
  if (reader_->malformed() > 0) {
    ctx_->log().warn("{}: {} malformed lines skipped", reader_->path().string(),
                     reader_->malformed());
  }
  if (backwards_ > 0) {
    ctx_->log().warn("{}: {} stamps went backwards (kept in file order)", reader_->path().string(),
                     backwards_);
  }
  if (odoms_ == 0 && odom_out_.connected()) {
    // MIT CSAIL, for one, has only FLASER lines; their odometry poses are still usable.
    ctx_->log().warn(
        "{}: no ODOM lines, so no odometry was emitted{}", reader_->path().string(),
        odom_from_laser_.value_or(false) ? ""
                                         : "; odom_from_laser: true takes it from the laser lines");
  }
  if (scans_ == 0) {
    ctx_->log().warn("{}: no scans of the chosen laser stream", reader_->path().string());
  }
}

}  // namespace strata::drivers
