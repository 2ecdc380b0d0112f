#include "scan_matching_stage.h"

#include <spdlog/logger.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "branch_and_bound_matcher.h"
#include "strata_slam_schemas.h"

namespace strata::slam {

namespace {

// The order test of odom_lookup auto (see the contract): the odometry readings it keeps at most,
// the path (metres, plus 0.3 m per radian) the robot must have moved before it decides, and
// how much shorter one order's path must be than the other's to be taken as the true order.
constexpr std::size_t kOrderRecord = 2000;
constexpr double kOrderMinPath = 0.5;
constexpr double kOrderShorter = 0.9;
// Smoothing stops where odometry in stamp order steps back (more than 120 degrees off the
// previous step, both longer than kBackStepFloor metres) at more than kBackStepShare of its
// steps, once kBackStepMinSteps were seen.
constexpr double kBackStepFloor = 0.005;
constexpr double kBackStepShare = 0.02;
constexpr std::int64_t kBackStepMinSteps = 100;

// Both stages' ports: scans and odometry in, one pose per scan out.
StageSpec scanMatchingSpec(const char* type, const char* summary, const char* schema) {
  StageSpec s;
  s.type = type;
  s.summary = summary;
  s.inputs = {
      portSpec(ScanMatchingStage::kScan, true, "laser scans to match"),
      portSpec(ScanMatchingStage::kOdom, true, "wheel odometry: the motion prior"),
  };
  s.outputs = {portSpec(ScanMatchingStage::kPose,
                        "robot pose in frame map, one per scan, stamped with the scan's stamp")};
  s.params_schema = schema;
  return s;
}

}  // namespace

StageSpec CorrelativeStage::spec() {
  return scanMatchingSpec(
      "slam.correlative",
      "Real-time correlative scan matching (Olson 2009) against a local map of recent scans",
      strata_schemas::slam_correlative);
}

StageSpec IcpStage::spec() {
  return scanMatchingSpec(
      "slam.icp", "Point-to-line ICP against a local map of recent scans, seeded by odometry",
      strata_schemas::slam_icp);
}

ScanMatchingOptions scanMatchingOptions(const Params& p) {
  ScanMatchingOptions o;
  o.scan = scanPointsOptions(p);
  const std::string lookup = p.get<std::string>("odom_lookup");
  if (lookup == "arrival") {
    o.odom_lookup = OdomLookup::kArrival;
  } else if (lookup == "stamp") {
    o.odom_lookup = OdomLookup::kStamp;
  } else if (lookup != "auto") {
    throw InputError("param 'odom_lookup': expected 'auto', 'stamp' or 'arrival', got '" +
                     lookup + "'");
  }
  const auto jump = p.get<std::vector<double>>("odometry_jump");
  if (jump.size() != 4) {
    throw InputError("param 'odometry_jump': expected [metres, m/s, radians, rad/s]");
  }
  for (int i = 0; i < 4; ++i) o.odometry_jump[i] = jump[static_cast<std::size_t>(i)];
  o.voxel_size = p.get<double>("voxel_size");
  o.adaptive_min_points = p.get<int>("adaptive_min_points");
  o.adaptive_max_voxel = p.get<double>("adaptive_max_voxel");
  o.keyframe_min_points = p.get<int>("keyframe_min_points");
  o.min_points = p.get<int>("min_points");
  readPair(p, "motion_sigma_xy", o.motion_sigma_xy);
  readPair(p, "motion_sigma_theta", o.motion_sigma_theta);
  o.motion_sigma_theta_per_metre = p.get<double>("motion_sigma_theta_per_metre");
  o.motion_sigma_interval = p.get<double>("motion_sigma_interval");
  if (o.motion_sigma_xy[0] <= 0.0 || o.motion_sigma_theta[0] <= 0.0) {
    throw InputError("params 'motion_sigma_xy' and 'motion_sigma_theta': the base must be > 0");
  }
  o.map.max_keyframes = p.get<int>("map_keyframes");
  o.map.keyframe_distance = p.get<double>("keyframe_distance");
  o.map.keyframe_angle = p.get<double>("keyframe_angle");
  o.max_pending_scans = p.get<int>("max_pending_scans");
  o.max_scan_lead = fromSeconds(p.get<double>("max_scan_lead"));
  o.max_scan_lag = fromSeconds(p.get<double>("max_scan_lag"));
  o.odom_smoothing = fromSeconds(p.get<double>("odom_smoothing"));
  o.reorder_window = fromSeconds(p.get<double>("reorder_window"));
  o.jitter_sigma_xy = p.get<double>("jitter_sigma_xy");
  o.jitter_sigma_theta = p.get<double>("jitter_sigma_theta");
  o.max_consecutive_rejections = p.get<int>("max_consecutive_rejections");
  o.prediction_tie = p.get<double>("prediction_tie");
  o.relocalise_after = p.get<int>("relocalise_after");
  const auto window = p.get<std::vector<double>>("relocalise_window");
  if (window.size() != 2 || window[0] <= 0.0 || window[1] <= 0.0) {
    throw InputError("param 'relocalise_window': expected [metres > 0, radians > 0]");
  }
  o.relocalise_window[0] = window[0];
  o.relocalise_window[1] = window[1];
  o.relocalise_min_score = p.get<double>("relocalise_min_score");
  o.divergence_warn_share = p.get<double>("divergence_warn_share");
  o.odd_warn_share = p.get<double>("odd_warn_share");
  return o;
}

CorrelativeOptions correlativeOptions(const Params& p) {
  CorrelativeOptions o;
  o.linear_window = p.get<double>("linear_window");
  o.angular_window = p.get<double>("angular_window");
  o.angular_step = p.get<double>("angular_step");
  o.window_sigmas = p.get<double>("window_sigmas");
  o.refine = p.get<bool>("refine");
  o.refine_iterations = p.get<int>("refine_iterations");
  o.min_score = p.get<double>("min_score");
  o.min_overlap = p.get<double>("min_overlap");
  o.recovery_linear_window = p.get<double>("recovery_linear_window");
  o.recovery_angular_window = p.get<double>("recovery_angular_window");
  return o;
}

IcpOptions icpOptions(const Params& p) {
  IcpOptions o;
  o.max_iterations = p.get<int>("max_iterations");
  o.max_correspondence_distance = p.get<double>("max_correspondence_distance");
  o.min_correspondence_distance = p.get<double>("min_correspondence_distance");
  o.gate_shrink = p.get<double>("gate_shrink");
  o.huber_delta = p.get<double>("huber_delta");
  o.inlier_distance = p.get<double>("inlier_distance");
  o.min_inlier_fraction = p.get<double>("min_inlier_fraction");
  o.restarts = p.get<int>("restarts");
  o.start_angles = p.get<int>("start_angles");
  o.max_prior_sigmas = p.get<double>("max_prior_sigmas");
  o.restart_angle = p.get<double>("restart_angle");
  if (o.min_correspondence_distance > o.max_correspondence_distance) {
    throw InputError(
        "param 'min_correspondence_distance' must not exceed 'max_correspondence_distance'");
  }
  return o;
}

void ScanMatchingStage::configure(StageContext& ctx) {
  ctx_ = &ctx;
  options_ = scanMatchingOptions(ctx.params());
  configureMatcher(ctx.params(), options_.map);
  map_ = std::make_unique<LocalMap2D>(options_.map);
  scan_in_ = ctx.input(kScan);
  odom_in_ = ctx.input(kOdom);
  pose_out_ = ctx.output(kPose);
  scans_ = &ctx.counter("scans");
  too_few_ = &ctx.counter("scans_too_few_points");
  rejected_ = &ctx.counter("matches_rejected");
  clamped_ = &ctx.counter("scans_odometry_clamped");
  keyframes_ = &ctx.counter("keyframes");
  resets_ = &ctx.counter("local_map_resets");
  jitter_ = &ctx.counter("scan_stamps_jittered");
  odom_out_of_order_ = &ctx.counter("odom_out_of_order");
  stale_ = &ctx.counter("odometry_stale");
  jumps_ = &ctx.counter("odometry_jumps");
  switched_ = &ctx.counter("odom_lookup_switched");
  checked_ = &ctx.counter("predictions_checked");
  won_[0] = &ctx.counter("prediction_odometry");
  won_[1] = &ctx.counter("prediction_velocity");
  won_[2] = &ctx.counter("prediction_previous");
  relocalisations_ = &ctx.counter("relocalisations");
  reordered_ = &ctx.counter("messages_reordered");
  arrival_ = options_.odom_lookup == OdomLookup::kArrival;
  if (options_.odom_smoothing > 0) {
    const double* j = options_.odometry_jump;
    smoother_.emplace(options_.odom_smoothing, std::array<double, 4>{j[0], j[1], j[2], j[3]});
  }
}

void ScanMatchingStage::process(const Input& input) {
  if (arrival_ && (order_decided_ || options_.odom_lookup != OdomLookup::kAuto)) {
    if (auto odom = input.get(odom_in_)) {
      arrived_odom_ = odom->pose;
    } else if (auto scan = input.get(scan_in_)) {
      if (!arrived_odom_) clamped_->add();  // no odometry yet: the scan alone places it
      processScan(*scan, arrived_odom_, false, !arrived_odom_);
    }
    return;
  }
  Ptr<msg::Odometry> odom = input.get(odom_in_);
  Ptr<msg::LaserScan> scan = odom ? nullptr : input.get(scan_in_);
  if (!odom && !scan) return;
  const Time stamp = odom ? odom->header.stamp : scan->header.stamp;
  if (odom && options_.odom_lookup == OdomLookup::kAuto && !order_decided_ &&
      order_record_.size() < kOrderRecord) {
    order_record_.emplace_back(stamp, odom->pose);
  }
  // How late messages come tells how long to hold each: the most a message arrived behind the
  // newest stamp of its stream, up to reorder_window (a stream in order holds nothing).
  Stream& stream = odom ? odom_stream_ : scan_stream_;
  if (stream.newest && stamp < *stream.newest &&
      *stream.newest - stamp <= options_.reorder_window) {
    stream.hold = std::max(stream.hold, *stream.newest - stamp);
  }
  stream.newest = stream.newest ? std::max(*stream.newest, stamp) : stamp;
  if (arrival_) {
    // The arrival lookup until the order test decides (see the contract): the odometry also
    // joins the buffer, for the stamp lookup should the test trust the stamps.
    if (odom) {
      takeOdometry(stamp, arrivals_, *odom);
    } else {
      if (!arrived_odom_) clamped_->add();
      processScan(*scan, arrived_odom_, false, !arrived_odom_);
    }
    ++arrivals_;
    autoLookup();
    return;
  }
  if (!stamps_trusted_ && options_.odom_lookup != OdomLookup::kStamp) {
    // Until the stamps are known to be true, messages keep their arrival order (Intel's stamps
    // are jittered, its order true): odometry behind the newest is dropped, late scans are
    // held at the previous lookup time (drain()).
    if (scan) {
      pending_.push_back({scan, odom_stream_.newest});
    } else {
      takeOdometry(stamp, arrivals_, *odom);
    }
  } else {
    stream.held.emplace(std::make_pair(stamp, arrivals_),
                        Held{std::move(odom), scan, odom_stream_.newest});
  }
  ++arrivals_;
  release(false);
  drain(false);
  autoLookup();
}

void ScanMatchingStage::release(bool all) {
  for (Stream* stream : {&odom_stream_, &scan_stream_}) {
    auto& held = stream->held;
    while (!held.empty() && (all || held.begin()->first.first + stream->hold <= *stream->newest)) {
      const auto [stamp, seq] = held.begin()->first;
      const Held h = std::move(held.begin()->second);
      held.erase(held.begin());
      if (stream->released_max && seq < *stream->released_max) {
        reordered_->add();  // taken out of arrival order
      } else {
        stream->released_max = seq;
      }
      if (h.scan) {
        // The odometry seen so far tells how late the scan really is: see drain().
        pending_.push_back({h.scan, h.odom_seen});
        continue;
      }
      takeOdometry(stamp, seq, *h.odom);
    }
  }
}

void ScanMatchingStage::takeOdometry(Time stamp, std::uint64_t seq, const msg::Odometry& odom) {
  if (!arrived_odom_ || seq > arrived_seq_) {
    arrived_odom_ = odom.pose;
    arrived_seq_ = seq;
  }
  if (!odom_.add(stamp, odom.pose)) {
    odom_out_of_order_->add();
    return;
  }
  if (!smoother_) return;
  smoother_->add(stamp, odom.pose);
  // Smoothing re-times odometry whose order is true. Readings out of their true order (stamps
  // that jitter: Intel's, taken in stamp order where its order was lost) step back along the
  // path they drew; where they do at more than kBackStepShare of the steps, smoothing stops
  // for the rest of the run (see the contract).
  if (last_taken_) {
    const double dx = odom.pose.x - last_taken_->x, dy = odom.pose.y - last_taken_->y;
    const double step = std::hypot(dx, dy);
    if (step > kBackStepFloor) {
      const double prev = std::hypot(last_step_[0], last_step_[1]);
      if (prev > kBackStepFloor) {
        ++steps_;
        if (dx * last_step_[0] + dy * last_step_[1] < -0.5 * step * prev) ++back_steps_;
      }
      last_step_[0] = dx;
      last_step_[1] = dy;
    }
  }
  last_taken_ = odom.pose;
  if (steps_ >= kBackStepMinSteps &&
      static_cast<double>(back_steps_) > kBackStepShare * static_cast<double>(steps_)) {
    smoother_.reset();
    ctx_->log().info(
        "odometry in stamp order stepped back along its path at {} of {} steps: its readings are "
        "out of their true order, and odom_smoothing stops here (the odometry is interpolated at "
        "each scan's stamp)",
        back_steps_, steps_);
  }
}

namespace {

// The order test: the path odometry draws through its readings in the given order, metres plus
// the smoother's kTurnLength per radian turned. Taken in their true order, the readings draw the
// robot's path; out of it, a zig-zag back and forth along it.
double pathLength(const std::vector<std::pair<Time, Pose2d>>& readings) {
  double length = 0.0;
  for (std::size_t i = 1; i < readings.size(); ++i) {
    const Pose2d& a = readings[i - 1].second;
    const Pose2d& b = readings[i].second;
    length += std::hypot(b.x - a.x, b.y - a.y) +
              OdometrySmoother::kTurnLength * std::abs(normalizeAngle(b.theta - a.theta));
  }
  return length;
}

}  // namespace

void ScanMatchingStage::autoLookup() {
  if (options_.odom_lookup != OdomLookup::kAuto || order_decided_) return;
  const std::int64_t scans = scans_->value();
  const std::int64_t out_of_step = jitter_->value() + odom_out_of_order_->value();
  if (!arrival_ && (scans < 5 || out_of_step < 5 || out_of_step * 100 < scans)) return;
  // The log is out of step: either its stamps are wrong and its order true (Intel), or its
  // stamps true and its order not (messages reordered on the way). The odometry itself tells
  // which: the order that draws the shorter path is the true one. Tested every 10 readings
  // until the robot has moved enough to tell (kOrderMinPath), at most kOrderRecord readings.
  const bool full = order_record_.size() >= kOrderRecord;
  if (!full && order_tested_at_ > 0 && order_record_.size() < order_tested_at_ + 10) return;
  order_tested_at_ = order_record_.size();
  std::vector<std::pair<Time, Pose2d>> by_stamp = order_record_;
  std::stable_sort(by_stamp.begin(), by_stamp.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  const double in_arrival = pathLength(order_record_);
  const double in_stamp = pathLength(by_stamp);
  // Odometry in stamp order already: it cannot tell, and the scans' stamps are what is off.
  const bool in_order =
      std::is_sorted(order_record_.begin(), order_record_.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
  const bool stamps_true = in_stamp < kOrderShorter * in_arrival;
  const bool order_true = in_order || in_arrival < kOrderShorter * in_stamp;
  if (!full && !in_order && (in_arrival < kOrderMinPath || (!stamps_true && !order_true))) {
    // Not yet enough evidence either way: the arrival lookup meanwhile, as for a log whose
    // stamps jitter (the likelier of the two: recorders keep the order they received).
    if (!arrival_) {
      switchToArrival();
      ctx_->log().info(
          "odom_lookup auto: {} of the first {} scans had jittered stamps and {} "
          "odometry messages arrived out of stamp order; each scan takes the last "
          "odometry received before it until the odometry tells which order is "
          "true (it has drawn {:.2f} m so far)",
          jitter_->value(), scans, odom_out_of_order_->value(), in_arrival);
    }
    return;
  }
  order_decided_ = true;
  order_record_ = {};
  if (stamps_true) {
    arrival_ = false;  // back from the interim arrival lookup, if it was in force
    stamps_trusted_ = true;
    ctx_->log().info(
        "odom_lookup auto: messages arrive out of stamp order (odometry draws a {:.2f} m path "
        "in arrival order, {:.2f} m in stamp order): the stamps are taken as true; scans and "
        "odometry are put back in stamp order (held up to {:.3f} s, reorder_window) and each "
        "scan takes the odometry at its stamp",
        in_arrival, in_stamp, toSeconds(std::max(odom_stream_.hold, scan_stream_.hold)));
    return;
  }
  if (!arrival_) switchToArrival();
  ctx_->log().info(
      "odom_lookup auto: {} of the first {} scans had jittered stamps and {} "
      "odometry messages arrived out of stamp order, while the odometry in arrival "
      "order draws the shorter path ({:.2f} m against {:.2f} m in stamp order): "
      "from here on each scan takes the last odometry received before it "
      "(odom_lookup: arrival)",
      jitter_->value(), scans, odom_out_of_order_->value(), in_arrival, in_stamp);
}

void ScanMatchingStage::switchToArrival() {
  // Only odometry is held (scans keep their arrival order until the stamps are trusted): all
  // of it joins the buffer, and the scans waiting take the stamp lookup.
  release(true);
  drain(true);
  arrival_ = true;
  switched_->add();
}

void ScanMatchingStage::finish() {
  release(true);
  drain(true);
  if (ctx_ == nullptr) return;
  report();
  if (options_.odom_lookup != OdomLookup::kStamp) return;
  const std::int64_t scans = scans_->value();
  const std::int64_t out_of_step = jitter_->value() + odom_out_of_order_->value();
  if (out_of_step >= 5 && out_of_step * 100 >= scans) {
    ctx_->log().warn(
        "{} of {} scans had jittered stamps and {} odometry messages arrived out of stamp "
        "order: if the log's message order is true and its stamps are not, set odom_lookup: "
        "arrival (each scan then takes the last odometry received before it)",
        jitter_->value(), scans, odom_out_of_order_->value());
  }
}

void ScanMatchingStage::drain(bool force) {
  while (!pending_.empty()) {
    const Ptr<msg::LaserScan> scan = pending_.front().scan;
    // The scans arrive in their true order even where their stamps jitter (Intel), and the
    // odometry prediction must follow that order, or it counts motion twice: once in the
    // jump a late stamp makes, again when the next stamps fall back. So:
    // - a stamp more than max_scan_lead ahead of the odometry that had arrived with the scan
    //   is late by jitter: odometry is looked up at that newest odometry instead;
    // - a stamp before the previous scan's lookup time is held at that time: the scan is
    //   predicted where the previous one was, and the matcher absorbs one scan's motion.
    Time stamp = scan->header.stamp;
    const std::optional<Time> arrival = pending_.front().odom_at_arrival;
    if (arrival && !stamps_trusted_ &&
        (stamp > *arrival + options_.max_scan_lead || stamp < *arrival - options_.max_scan_lag)) {
      stamp = *arrival;
    }
    if (last_lookup_ && stamp < *last_lookup_) stamp = *last_lookup_;
    const bool jittered = stamp != scan->header.stamp;
    if (jittered && scan != counted_jitter_) {
      counted_jitter_ = scan;
      jitter_->add();
    }
    const bool overflow = static_cast<int>(pending_.size()) > options_.max_pending_scans;
    if (odom_.empty()) {
      if (!force && !overflow) return;
      // No odometry at all: the scan alone places it (predictions checked against the scan).
      clamped_->add();
      processScan(*scan, std::nullopt, jittered, true);
    } else if (stamp > odom_.newest()) {
      if (!force && !overflow) return;
      clamped_->add();
      processScan(*scan, odomAt(odom_.newest()), jittered, true);
    } else if (stamp < odom_.oldest()) {
      clamped_->add();
      processScan(*scan, odomAt(odom_.oldest()), jittered, true);
    } else {
      // Smoothing fits the odometry up to a window past the stamp: wait for it.
      if (smoother_ && stamp > odom_.newest() - smoother_->window() && !force && !overflow) return;
      processScan(*scan, odomAt(stamp), jittered, false);
    }
    last_lookup_ = stamp;
    pending_.pop_front();
  }
  // Keep a few seconds of odometry behind the scans: Intel's stamps jitter back by up to 0.6 s.
  if (!odom_.empty() && odom_.newest() - odom_.oldest() > 60 * kNanosPerSecond) {
    odom_.trimBefore(odom_.newest() - 30 * kNanosPerSecond);
    if (smoother_) smoother_->trimBefore(odom_.newest() - 30 * kNanosPerSecond);
  }
}

Pose2d ScanMatchingStage::odomAt(Time stamp) const {
  return smoother_ ? smoother_->at(stamp) : *odom_.at(stamp);
}

namespace {

// The motion `m` scaled by `r` (a constant-velocity extrapolation over r times its duration).
Pose2d scaled(const Pose2d& m, double r) { return Pose2d{m.x * r, m.y * r, m.theta * r}; }

enum Prediction { kOdometry = 0, kVelocity = 1, kPrevious = 2 };
const char* const kPredictionNames[] = {"odometry", "velocity", "previous pose"};

}  // namespace

void ScanMatchingStage::processScan(const msg::LaserScan& scan, const std::optional<Pose2d>& odom,
                                    bool jittered, bool clamped) {
  scans_->add();
  beam_spacing_ = std::abs(static_cast<double>(scan.angle_increment));
  const Points2d points = scanToPoints(scan, options_.scan);
  const Points2d filtered = adaptiveVoxelFilter(points, options_.voxel_size,
                                                options_.adaptive_max_voxel,
                                                static_cast<std::size_t>(options_.adaptive_min_points));
  if (!odom && !warned_no_odometry_) {
    warned_no_odometry_ = true;
    ctx_->log().warn(
        "scan at {:.6f}: no odometry received; scans are placed by scan matching "
        "alone (constant-velocity and previous-pose predictions) until it comes",
        toSeconds(scan.header.stamp));
  }
  const Pose2d odom_pose = odom.value_or(last_odom_.value_or(Pose2d{}));
  const Pose2d delta = last_odom_ ? last_odom_->inverse() * odom_pose : Pose2d{};
  // Stale odometry (see the contract): not one bit changed since the previous scan. A scan
  // whose stamp jittered has its own rule (unaccounted_ below).
  const bool stale = odom && !jittered && last_odom_ && odom->x == last_odom_->x &&
                     odom->y == last_odom_->y && odom->theta == last_odom_->theta;
  // Motion that jittered scans showed but odometry did not (see the contract): the odometry
  // delta of the next well-stamped scan contains it, and must not add it again.
  const Pose2d unseen = jittered ? Pose2d{} : unaccounted_;
  // After stale odometry, the delta since the last fresh reading is predicted from the pose
  // of that reading's scan: the matches during the stall do not count the motion twice.
  const Pose2d moved = ref_odom_ && !stale ? ref_odom_->inverse() * odom_pose : delta;
  const double since =
      ref_stamp_ ? std::max(0.0, toSeconds(scan.header.stamp - *ref_stamp_)) : 0.0;
  const bool jump =
      odom && ref_odom_ && !stale &&
      isOdometryJump(std::hypot(moved.x, moved.y), moved.theta, since, options_.odometry_jump);
  if (jump) jumps_->add();
  // A gap in time: the scan comes more than 3 usual intervals after the previous one.
  const double dt = last_stamp_ ? toSeconds(scan.header.stamp - *last_stamp_) : 0.0;
  const bool gap = interval_ema_ > 0.0 && dt > 3.0 * interval_ema_;
  if (dt > 1e-3) interval_ema_ = interval_ema_ > 0.0 ? 0.9 * interval_ema_ + 0.1 * dt : dt;
  const bool odd = !odom || stale || jump || clamped || gap;

  // The predictions (see the contract), in the order in which they win ties.
  std::vector<std::pair<Prediction, MotionPrior>> predictions;
  if (last_pose_) {
    // The bases as a random walk over the time between scans (see the contract).
    const double interval = std::max(interval_ema_, dt);
    const double base_scale =
        interval > 0.0 ? std::sqrt(std::min(1.0, interval / options_.motion_sigma_interval)) : 1.0;
    const auto motionPrior = [&](const Pose2d& prediction, const Pose2d& motion) {
      MotionPrior p;
      p.prediction = prediction;
      p.sigma_xy = base_scale * options_.motion_sigma_xy[0] +
                   options_.motion_sigma_xy[1] * std::hypot(motion.x, motion.y);
      p.sigma_theta = base_scale * options_.motion_sigma_theta[0] +
                      options_.motion_sigma_theta[1] * std::abs(motion.theta) +
                      options_.motion_sigma_theta_per_metre * std::hypot(motion.x, motion.y);
      if (jittered) {
        // The odometry delta of a scan whose stamp was jittered is a guess: let the scan speak.
        p.sigma_xy = std::max(p.sigma_xy, options_.jitter_sigma_xy);
        p.sigma_theta = std::max(p.sigma_theta, options_.jitter_sigma_theta);
      }
      return p;
    };
    MotionPrior from_odometry = motionPrior(stale       ? *last_pose_
                                            : ref_pose_ ? *ref_pose_ * (unseen.inverse() * moved)
                                                        : odom_pose,
                                            moved);
    // Constant velocity over the time since the previous scan (the ratio of the intervals, at
    // most 3; 1 where the stamps cannot say: bursts, jitter).
    double ratio = 1.0;
    if (last_motion_dt_ > kNanosPerSecond / 1000 && dt > 1e-3) {
      ratio = std::min(3.0, dt / toSeconds(last_motion_dt_));
    }
    const Pose2d velocity = last_motion_ ? scaled(*last_motion_, ratio) : Pose2d{};
    // The previous pose is off by as much as the robot may have moved: the whole motion is 1 sigma.
    MotionPrior from_velocity = motionPrior(*last_pose_ * velocity, velocity);
    MotionPrior from_previous = from_velocity;
    from_previous.prediction = *last_pose_;
    from_previous.sigma_xy += std::hypot(velocity.x, velocity.y);
    from_previous.sigma_theta += std::abs(velocity.theta);
    if (!odom) {
      predictions = {{kVelocity, from_velocity}, {kPrevious, from_previous}};
    } else if (stale) {
      predictions = {{kPrevious, from_odometry}, {kVelocity, from_velocity}};
    } else {
      predictions = {
          {kOdometry, from_odometry}, {kVelocity, from_velocity}, {kPrevious, from_previous}};
    }
  } else {
    MotionPrior first;
    first.prediction = odom_pose;
    predictions = {{kOdometry, first}};
  }
  if (stale) stale_->add();

  auto out = std::make_shared<msg::Pose2D>();
  out->header.stamp = scan.header.stamp;
  out->header.frame_id = "map";
  out->pose = predictions.front().second.prediction;
  MotionPrior chosen = predictions.front().second;
  Prediction winner = predictions.front().first;
  bool matched = false;   // the scan confirmed its pose (or defines the map)
  bool inserted = false;  // the pose may go into the local map
  if (static_cast<int>(filtered.size()) < options_.min_points) {
    too_few_->add();
  } else if (map_->empty()) {
    matched = inserted = true;  // the first scan defines the map
  } else {
    std::optional<MatchResult> best;
    std::vector<Pose2d> tried;
    int checked = 0;
    for (const auto& [kind, prior] : predictions) {
      // The first prediction answers alone when odometry looks ordinary. (Where its match is
      // rejected, the others are no better informed: on MIT CSAIL the constant-velocity one then
      // found a wall 0.12 m off; the recovery below is the answer to a rejection.)
      if (checked == 1 && !odd) break;
      const bool duplicate = std::any_of(tried.begin(), tried.end(), [&](const Pose2d& t) {
        return std::hypot(t.x - prior.prediction.x, t.y - prior.prediction.y) < 0.01 &&
               std::abs(normalizeAngle(t.theta - prior.prediction.theta)) < 0.01;
      });
      if (duplicate) continue;
      tried.push_back(prior.prediction);
      ++checked;
      MatchResult m = match(filtered, prior, *map_);
      // Among rejected matches none is better: the first prediction stands (the most informed).
      const bool better = !best || (m.ok && !best->ok) ||
                          (m.ok && best->ok && m.score > best->score + options_.prediction_tie);
      if (better) {
        best = std::move(m);
        winner = kind;
        chosen = prior;
      }
    }
    if (checked > 1) {
      checked_->add();
      won_[winner]->add();
    }
    if (jump && jumps_->value() <= 3) {
      ctx_->log().warn(
          "scan at {:.6f}: odometry jumped by ({:.3f} m, {:.3f} m, {:.3f} rad) since "
          "the last reading; the scan chose the {} prediction",
          toSeconds(scan.header.stamp), moved.x, moved.y, moved.theta, kPredictionNames[winner]);
    }
    out->pose = chosen.prediction;
    if (best->ok) {
      out->pose = best->pose;
      out->covariance = best->covariance;
      matched = inserted = true;
      consecutive_rejections_ = 0;
    } else {
      rejected_->add();
      ++consecutive_rejections_;
      if (consecutive_rejections_ >= options_.relocalise_after) {
        if (auto r = relocalise(filtered, chosen)) {
          relocalisations_->add();
          out->pose = r->pose;
          out->covariance = r->covariance;
          matched = inserted = true;
          consecutive_rejections_ = 0;
        }
      }
      if (!matched && consecutive_rejections_ >= options_.max_consecutive_rejections) {
        map_->clear();
        resets_->add();
        consecutive_rejections_ = 0;
        inserted = true;  // the scan at its prediction starts the new map
        ctx_->log().warn(
            "scan at {:.6f}: {} matches in a row rejected and no relocalisation "
            "within +-{} m: the local map restarts here",
            toSeconds(scan.header.stamp), options_.max_consecutive_rejections,
            options_.relocalise_window[0]);
      }
      if (rejected_->value() <= 5) {
        ctx_->log().debug("scan at {:.6f}: match rejected ({}), {}", toSeconds(scan.header.stamp),
                          best->failure, matched ? "relocalised" : "using the prediction");
      }
    }
  }
  if (inserted && map_->accepts(out->pose)) {
    Points2d kept = points;
    Points2d normals =
        estimateNormals(kept, options_.normal_max_neighbor_distance, options_.normal_half_window);
    // A dense scan (1081 beams at a few metres) would crowd the map: thinned, in beam order,
    // with its normals; a sparse one (Intel's 180 beams, MIT CSAIL's 361) stays whole.
    adaptiveThin(kept, normals, options_.adaptive_max_voxel,
                 static_cast<std::size_t>(options_.keyframe_min_points));
    if (map_->insert(out->pose, kept, normals)) keyframes_->add();
  }
  if (last_pose_) {
    const Pose2d step = last_pose_->inverse() * out->pose;
    const double d = std::hypot(step.x, step.y);
    distance_ += d;
    if (!matched) distance_unmatched_ += d;
    last_motion_ = step;
    last_motion_dt_ = last_stamp_ ? scan.header.stamp - *last_stamp_ : 0;
  }
  if (jittered && last_pose_ && winner == kOdometry && !jump) {
    unaccounted_ = unaccounted_ * (delta.inverse() * (last_pose_->inverse() * out->pose));
  } else {
    unaccounted_ = Pose2d{};
  }
  last_stamp_ = scan.header.stamp;
  if (odom) last_odom_ = odom;
  last_pose_ = out->pose;
  if (odom && !stale) {
    ref_odom_ = odom;
    ref_pose_ = out->pose;
    ref_stamp_ = scan.header.stamp;
  }
  pose_out_.emit(std::move(out));
}

std::optional<MatchResult> ScanMatchingStage::relocalise(const Points2d& points,
                                                         const MotionPrior& prior) {
  double reach = 0.0;
  for (const auto& p : points) reach = std::max(reach, p.norm());
  const double window = options_.relocalise_window[0];
  const Eigen::Vector2d centre(prior.prediction.x, prior.prediction.y);
  const Points2d map_points = map_->pointsNear(centre, window + reach + 1.0);
  if (map_points.empty()) return std::nullopt;
  LikelihoodField2D field;
  const double res = map_->options().resolution;
  field.build(map_points, res, map_->options().sigma, 1, window + 1.0);
  // Levels: the coarsest cell spans about the window.
  int levels = 1;
  while ((1 << (levels - 1)) * res < window && levels < 8) ++levels;
  const PrecomputationStack stack(field, levels);
  BranchAndBoundOptions search;
  search.linear_window = window;
  search.angular_window = options_.relocalise_window[1];
  search.min_score = options_.relocalise_min_score;
  const auto found = branchAndBoundMatch(points, prior.prediction, stack, search);
  if (!found) return std::nullopt;
  MotionPrior refine;
  refine.prediction = found->pose;
  refine.sigma_xy = options_.motion_sigma_xy[0];
  refine.sigma_theta = options_.motion_sigma_theta[0];
  MatchResult m = match(points, refine, *map_);
  if (!m.ok) return std::nullopt;
  return m;
}

void ScanMatchingStage::report() {
  const double share = distance_ > 0.0 ? distance_unmatched_ / distance_ : 0.0;
  const double odd = scans_->value() > 0 ? static_cast<double>(checked_->value()) /
                                               static_cast<double>(scans_->value())
                                         : 0.0;
  ctx_->metric("unmatched_share", share);
  ctx_->metric("odd_odometry_share", odd);
  ctx_->metric("relocalisations", static_cast<double>(relocalisations_->value()));
  ctx_->log().info(
      "{} scans: {} matches rejected, {} relocalised, {} local-map restarts, {} with "
      "too few points; {:.1f} % of the {:.1f} m driven rests on predictions the scan "
      "did not confirm",
      scans_->value(), rejected_->value(), relocalisations_->value(), resets_->value(),
      too_few_->value(), 100.0 * share, distance_);
  if (share > options_.divergence_warn_share || resets_->value() > 0) {
    ctx_->log().warn(
        "the trajectory may have diverged: {:.1f} % of the distance driven was not "
        "confirmed by a scan match (warning level {:.1f} %, divergence_warn_share) "
        "and the local map restarted {} times",
        100.0 * share, 100.0 * options_.divergence_warn_share, resets_->value());
  }
  if (odd > options_.odd_warn_share) {
    ctx_->log().warn(
        "odometry looked odd (stale, jumping, missing, late) at {:.1f} % of the scans "
        "(warning level {:.1f} %, odd_warn_share): there the scans alone placed the "
        "robot, and the trajectory may have diverged; a log whose messages are out of "
        "order (more than odom_lookup can tell from jittered stamps) looks like this",
        100.0 * odd, 100.0 * options_.odd_warn_share);
  }
}

void CorrelativeStage::configureMatcher(const Params& params, LocalMapOptions& map) {
  const CorrelativeOptions o = correlativeOptions(params);
  map.resolution = params.get<double>("resolution");
  map.sigma = params.get<double>("likelihood_sigma");
  map.coarse_factor = params.get<int>("coarse_factor");
  // The field must reach past the map points by the search window, or candidates at the
  // window's edge would score against the void.
  map.margin = std::max(o.linear_window, o.recovery_linear_window) + 0.5;
  matcher_ = CorrelativeMatcher(o);
}

MatchResult CorrelativeStage::match(const Points2d& points, const MotionPrior& prior,
                                    LocalMap2D& map) {
  return matcher_.match(points, prior, map.field());
}

void IcpStage::configureMatcher(const Params& params, LocalMapOptions& map) {
  const IcpOptions o = icpOptions(params);
  map.neighbor_cell = 0.1;  // see LocalMapOptions
  map.thin_cell = params.get<double>("thin_cell");
  matcher_ = IcpMatcher(o);
  // The seed search (see the contract): the correlative matcher's defaults, on the local
  // map's likelihood field at its defaults.
  const CorrelativeOptions seed;
  map.field = true;
  map.margin = std::max(seed.linear_window, seed.recovery_linear_window) + 0.5;
  seeder_ = CorrelativeMatcher(seed);
}

MatchResult IcpStage::match(const Points2d& points, const MotionPrior& prior, LocalMap2D& map) {
  const PointGrid2D& grid = map.pointGrid();
  MatchResult icp = matcher_.match(points, prior, grid, map.mapNormals(), beamSpacing());
  const bool wide = prior.sigma_xy > kSeedSigmaXy;
  if (icp.ok && !wide) return icp;
  // ICP's basin is narrower than the prior, or ICP failed: an exhaustive correlative search
  // over the prior's window seeds it again, and the better of the two ICP matches is kept.
  const MatchResult seed = seeder_.match(points, prior, map.field());
  if (!seed.ok) return icp;
  MotionPrior tight = prior;
  tight.prediction = seed.pose;
  tight.sigma_xy = std::min(prior.sigma_xy, kSeedSigmaXy / 2.0);
  tight.sigma_theta = std::min(prior.sigma_theta, kSeedSigmaTheta);
  MatchResult seeded = matcher_.match(points, tight, grid, map.mapNormals(), beamSpacing());
  if (!seeded.ok) return icp;
  return !icp.ok || seeded.score > icp.score ? seeded : icp;
}

}  // namespace strata::slam
