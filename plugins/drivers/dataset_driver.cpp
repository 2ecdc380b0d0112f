#include "dataset_driver.h"

#include <spdlog/spdlog.h>

#include <algorithm>

#include "stereo_sequence_driver.h"
#include "true_depth.h"
#include "strata_drivers_schemas.h"

namespace strata::drivers {
namespace {

namespace fs = std::filesystem;

// By Stream.
constexpr const char* kStreamNames[] = {DatasetDriver::kOdom.name, DatasetDriver::kScan.name,
                                        DatasetDriver::kStereo.name, DatasetDriver::kTruth.name,
                                        DatasetDriver::kTrueDepth.name};
constexpr const char* kStreamTypes[] = {msg::Odometry::kTypeName, msg::LaserScan::kTypeName,
                                        msg::StereoFrame::kTypeName, msg::Pose2D::kTypeName,
                                        msg::DepthImage::kTypeName};
// As in driver.carmen: the first few problems say what is wrong, a count says how much.
constexpr std::size_t kMaxLoggedWarnings = 20;

LaserOdomSource::Port laserPort(int stream) {
  return stream == 0 ? LaserOdomSource::Port::kOdom : LaserOdomSource::Port::kScan;
}
int laserStream(LaserOdomSource::Port port) { return port == LaserOdomSource::Port::kOdom ? 0 : 1; }

}  // namespace

StageSpec DatasetDriver::spec() {
  StageSpec s;
  s.type = "driver.dataset";
  s.summary =
      "Plays a dataset folder: scans, odometry, stereo frames and true poses in stamp order";
  s.outputs = {
      portSpec(kScan, "laser scans from scan.clf (param laser) or scan.bag (/scan)"),
      portSpec(kOdom, "wheel odometry from scan.clf or scan.bag (/odom)"),
      portSpec(kStereo, "stereo/ frames (mono8) with calibration.yaml; silent without stereo/"),
      portSpec(kTruth, "true poses from trajectory.txt (frame map); silent without it"),
      portSpec(kTrueDepth,
               "true depth of each played stereo frame from stereo/disparity/ (as strata sim "
               "writes it), for ablations; silent without it"),
  };
  s.params_schema = strata_schemas::driver_dataset;
  s.probe.param = "path";
  s.probe.folder_entries = {"scan.clf", "scan.bag"};
  return s;
}

void DatasetDriver::configure(StageContext& ctx) {
  ctx_ = &ctx;
  const Params& p = ctx.params();
  folder_ = ctx.inputPath(p.get<std::string>("path"));
  std::error_code ec;
  if (!fs::is_directory(folder_, ec)) {
    throw InputError("dataset folder '" + folder_.string() + "' " +
                     (fs::exists(folder_, ec) ? "is not a folder" : "does not exist"));
  }

  odom_out_ = ctx.output(kOdom);
  scan_out_ = ctx.output(kScan);
  stereo_out_ = ctx.output(kStereo);
  truth_out_ = ctx.output(kTruth);
  true_depth_out_ = ctx.output(kTrueDepth);
  connected_ = {odom_out_.connected(), scan_out_.connected(), stereo_out_.connected(),
                truth_out_.connected(), true_depth_out_.connected()};
  const char* counter_names[] = {"odometry", "scans", "stereo_frames", "truth_poses",
                                 "true_depth_frames"};
  for (int s = 0; s < kStreams; ++s) counters_[s] = &ctx.counter(counter_names[s]);
  backwards_counter_ = &ctx.counter("stamps_backwards");
  malformed_counter_ = &ctx.counter("malformed_lines");

  // Laser and odometry.
  const fs::path clf = folder_ / "scan.clf";
  const fs::path bag = folder_ / "scan.bag";
  const bool have_clf = fs::exists(clf, ec), have_bag = fs::exists(bag, ec);
  if (!have_clf && !have_bag) {
    throw InputError("dataset folder '" + folder_.string() +
                     "' has neither scan.clf (CARMEN log) nor scan.bag (ROS1 bag): one of them "
                     "must hold the laser scans and odometry");
  }
  if (have_clf) {
    if (have_bag)
      ctx.log().warn("{} has both scan.clf and scan.bag; using scan.clf", folder_.string());
    LaserOdomOptions options;
    options.laser = p.get<std::string>("laser");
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
    laser_ = openCarmenLaserOdom(clf, options);
  } else {
    LaserOdomOptions options;
    options.strict = p.get<bool>("strict");
    options.warn = [this](const std::string& text) {
      malformed_counter_->add();
      if (warnings_logged_ < kMaxLoggedWarnings) ctx_->log().warn("{}", text);
      ++warnings_logged_;
    };
    laser_ = openRosbagLaserOdom(bag, options);
  }

  // Stereo.
  const fs::path stereo_dir = folder_ / "stereo";
  if (!p.get<bool>("stereo")) {
    ctx.log().info("stereo: false, so the stereo port stays silent");
  } else if (!fs::is_directory(stereo_dir, ec)) {
    ctx.log().info("{} has no stereo/ folder, so the stereo port stays silent", folder_.string());
  } else {
    stereo_ = std::make_unique<StereoSequence>(stereo_dir);
    // Param `calibration`: another calibration.yaml (one `strata calibrate` wrote) in place of
    // the dataset's own.
    const std::string given = p.get<std::string>("calibration");
    calibration_ = formats::loadCalibration(
        findCalibration(stereo_dir, given.empty() ? fs::path() : ctx.inputPath(given)));
    for (const std::string& w : calibration_.unknown_keys) ctx.log().warn("{}", w);
    stereo_->checkSize(calibration_);
    stereo_frames_ = selectFrames(stereo_->size(), 0, p.get<std::int64_t>("stereo_stride"), -1);
    has_true_depth_ = fs::is_directory(stereo_dir / "disparity", ec);
    if (connected_[kTrueDepthStream] && !has_true_depth_) {
      ctx.log().info("{} has no disparity/ folder, so the true_depth port stays silent",
                     stereo_dir.string());
    }
  }

  // Ground truth.
  const fs::path trajectory = folder_ / "trajectory.txt";
  if (fs::exists(trajectory, ec)) {
    truth_ = formats::loadTumTrajectory(trajectory, formats::StampOrder::kNonDecreasing);
    has_truth_ = true;
  }
}

void DatasetDriver::fillLaser(Stream stream) {
  const int i = stream;
  auto& queue = laser_queue_[i];
  while (queue.empty() && !laser_done_ && laser_read_[i] < laser_->total(laserPort(i))) {
    LaserOdomSource::Item item;
    if (!laser_->next(item)) {
      laser_done_ = true;
      break;
    }
    const int s = laserStream(item.port);
    ++laser_read_[s];
    // A port nobody wired is read past, never queued.
    if (connected_[s]) laser_queue_[s].push_back(std::move(item));
  }
}

std::optional<Time> DatasetDriver::head(Stream s) {
  if (!connected_[s]) return std::nullopt;
  switch (s) {
    case kOdomStream:
    case kScanStream:
      if (!laser_) return std::nullopt;
      fillLaser(s);
      if (laser_queue_[s].empty()) return std::nullopt;
      return laser_queue_[s].front().message->header.stamp;
    case kStereoStream:
      if (!stereo_ || stereo_next_ >= stereo_frames_.size()) return std::nullopt;
      return stereo_->stamp(stereo_frames_[stereo_next_]);
    case kTruthStream:
      if (truth_next_ >= truth_.size()) return std::nullopt;
      return truth_[truth_next_].stamp;
    case kTrueDepthStream:
      if (!has_true_depth_ || true_depth_next_ >= stereo_frames_.size()) return std::nullopt;
      return stereo_->stamp(stereo_frames_[true_depth_next_]);
    default:
      return std::nullopt;
  }
}

void DatasetDriver::checkOrder(Stream s, Time stamp, std::size_t line) {
  if (last_stamp_[s] && stamp < *last_stamp_[s]) {
    ++backwards_;
    backwards_counter_->add();
    if (backwards_ <= 5) {
      ctx_->log().warn("{}:{}: {} stamp goes back {:.6f} s; kept in file order",
                       laser_->path().string(), line, kStreamNames[s],
                       toSeconds(*last_stamp_[s] - stamp));
    }
  }
  if (!last_stamp_[s]) first_stamp_[s] = stamp;
  last_stamp_[s] = stamp;
}

void DatasetDriver::emit(Stream s) {
  switch (s) {
    case kOdomStream:
    case kScanStream: {
      LaserOdomSource::Item item = std::move(laser_queue_[s].front());
      laser_queue_[s].pop_front();
      checkOrder(s, item.message->header.stamp, item.line);
      if (s == kOdomStream) {
        odom_out_.emit(std::static_pointer_cast<const msg::Odometry>(item.message));
      } else {
        scan_out_.emit(std::static_pointer_cast<const msg::LaserScan>(item.message));
      }
      break;
    }
    case kStereoStream: {
      const std::size_t frame = stereo_frames_[stereo_next_++];
      auto f = makeStereoFrame(*stereo_, frame, false, calibration_.stereo);
      checkOrder(s, f->header.stamp, frame + 1);
      stereo_out_.emit(std::move(f));
      break;
    }
    case kTruthStream: {
      const formats::TumPose& t = truth_[truth_next_++];
      auto pose = std::make_shared<msg::Pose2D>();
      pose->header.stamp = t.stamp;
      pose->header.frame_id = "map";
      pose->child_frame_id = "base_link";
      pose->pose = t.planar();
      checkOrder(s, t.stamp, t.line);
      truth_out_.emit(std::move(pose));
      break;
    }
    case kTrueDepthStream: {
      const std::size_t frame = stereo_frames_[true_depth_next_++];
      auto depth = readTrueDepth(trueDisparityPath(stereo_->leftPath(frame)),
                                 calibration_.stereo, stereo_->stamp(frame));
      checkOrder(s, depth->header.stamp, frame + 1);
      true_depth_out_.emit(std::move(depth));
      break;
    }
    default:
      return;
  }
  ++emitted_[s];
  counters_[s]->add();
}

bool DatasetDriver::produce() {
  std::optional<Stream> best;
  Time best_stamp = 0;
  for (int i = 0; i < kStreams; ++i) {
    const Stream s = static_cast<Stream>(i);
    const std::optional<Time> t = head(s);
    // Strictly earlier wins, so equal stamps leave in Stream order.
    if (t && (!best || *t < best_stamp)) {
      best = s;
      best_stamp = *t;
    }
  }
  if (!best) return false;
  emit(*best);
  return true;
}

double DatasetDriver::progress() const {
  if (!laser_) return -1.0;
  double p = laser_->progress();
  if (stereo_ && connected_[kStereoStream] && !stereo_frames_.empty()) {
    p = std::min(p, double(stereo_next_) / double(stereo_frames_.size()));
  }
  return p;
}

nlohmann::json DatasetDriver::summary() const {
  if (!laser_) return nullptr;
  nlohmann::json j = {{"format", "dataset folder"}, {"path", folder_.string()}};
  j["laser"] = laser_->summary();
  if (stereo_) {
    j["stereo"] = stereoSummary(*stereo_, stereo_frames_, calibration_);
  } else {
    j["stereo"] = "none";
  }
  if (has_truth_) {
    nlohmann::json t = {{"file", (folder_ / "trajectory.txt").string()}, {"poses", truth_.size()}};
    if (!truth_.empty()) {
      t["start"] = toSeconds(truth_.front().stamp);
      t["end"] = toSeconds(truth_.back().stamp);
    }
    j["truth"] = t;
  } else {
    j["truth"] = "none";
  }
  // What each port carries over the whole input (not only what was played).
  nlohmann::json streams = nlohmann::json::array();
  const std::size_t totals[] = {laser_->total(LaserOdomSource::Port::kOdom),
                                laser_->total(LaserOdomSource::Port::kScan), stereo_frames_.size(),
                                truth_.size(), has_true_depth_ ? stereo_frames_.size() : 0};
  for (int s = 0; s < kStreams; ++s) {
    const nlohmann::json n = totals[s] == LaserOdomSource::kUnknownTotal
                                 ? nlohmann::json("unknown")
                                 : nlohmann::json(totals[s]);
    streams.push_back({{"port", kStreamNames[s]}, {"type", kStreamTypes[s]}, {"messages", n}});
  }
  j["streams"] = streams;
  return j;
}

void DatasetDriver::finish() {
  if (!laser_) return;
  ctx_->log().info("{}", laser_->report());
  ctx_->log().info(
      "{}: emitted {} odometry, {} scans, {} stereo frames, {} true poses, {} true depth images",
      folder_.string(), emitted_[kOdomStream], emitted_[kScanStream], emitted_[kStereoStream],
      emitted_[kTruthStream], emitted_[kTrueDepthStream]);
  if (backwards_ > 0) {
    ctx_->log().warn("{}: {} stamps went backwards (kept in file order)", folder_.string(),
                     backwards_);
  }
  if (emitted_[kScanStream] == 0 && connected_[kScanStream]) {
    ctx_->log().warn("{}: no scans of the chosen laser stream", laser_->path().string());
  }
}

}  // namespace strata::drivers
