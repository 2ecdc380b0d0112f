// slam.correlative and slam.icp: stages that estimate the robot's pose at every laser scan by
// matching it against a local map of recent scans, with odometry as the motion prior.
//
// Contract (both stages)
// - Inputs: `scan` (LaserScan, required), `odom` (Odometry, required). Output: `pose` (Pose2D,
//   frame "map", child "base_link"), exactly one per scan, in the order the scans are taken
//   (arrival order, or stamp order where the stage reorders: below), stamped with the scan's
//   stamp, with the matcher's covariance (zeros when there is none).
// - Reordering (odom_lookup "stamp", and "auto" once its order test trusts the stamps: below):
//   scans and odometry are taken in stamp order, each held until the newest stamp of its
//   stream is the stream's hold past its own; the hold is the most a message of the stream so
//   far came behind that stream's newest stamp (at most reorder_window; counter
//   "messages_reordered": those taken out of arrival order). A log in order holds nothing and
//   is taken as it arrives; a message later than the hold is taken when it comes, by the rules
//   below. Until its order test decides, "auto" keeps the arrival order.
// - The map frame is the odometry frame at the first scan (without odometry: the first scan's
//   pose is the origin): the first pose equals the first
//   odometry pose, and the first scan starts the local map.
// - Odometry: every odom message goes into a PoseBuffer; the odometry pose at a scan's stamp is
//   interpolated from it. A scan whose stamp is later than the newest odometry waits (in
//   arrival order) until odometry reaches it; at finish(), or when more than max_pending_scans
//   wait, the oldest is placed with the newest odometry (counter
//   "scans_odometry_clamped"). A stamp older than the buffer is clamped to the oldest pose
//   (same counter). Scan stamps may jitter (Intel's bag: back by up to 0.6 s, bursts of
//   stamps 1 ms apart) while the scans' order is the true one. The odometry lookup time is
//   the scan's stamp, except (counter "scan_stamps_jittered"): a stamp more than
//   max_scan_lead ahead of, or more than max_scan_lag behind, the newest odometry that had
//   arrived with the scan is replaced by that odometry's stamp, and a lookup time is never earlier
//   than the previous scan's. The pose is still stamped with the scan's own stamp. The motion prior
//   of such a scan is widened to at least jitter_sigma_xy / jitter_sigma_theta, and the motion it
//   was matched with beyond its odometry delta is taken out of the next well-stamped scan's delta,
//   which contains it, so that it is not counted twice. Odometry that goes backwards past the
//   reorder hold is dropped by the buffer (counter "odom_out_of_order").
// - Per scan: prediction = previous pose * (odometry at previous scan)^-1 * (odometry now) (see
//   stale odometry for the exception). The
//   scan's valid beams within [min_range, max_range] become points in the base frame
//   (laser_pose), thinned by a voxel filter of voxel_size, coarsened up to adaptive_max_voxel
//   while at least adaptive_min_points remain (adaptiveVoxelFilter: a dense scan costs what a
//   sparse one does). A keyframe keeps its points in beam order, thinned only when it has more
//   than keyframe_min_points (adaptiveThin: the first point per cell, at least that many left).
//   Fewer than min_points points: the prediction is the pose (counter "scans_too_few_points").
//   Otherwise the matcher runs; a rejected match also falls back to the prediction (counter
//   "matches_rejected"). Matched scans are offered to the local map (LocalMap2D's keyframe policy;
//   counter "keyframes"). After max_consecutive_rejections rejected matches in a row, the local map
//   restarts from the current scan at its predicted pose (counter "local_map_resets"): a map the
//   robot has left, or that a bad match spoiled, would otherwise reject every scan from then on.
// - odom_lookup "arrival" (for logs whose stamps cannot be trusted but whose order can, as
//   Intel's: its scan and odometry stamps both jitter, while in bag order each scan follows
//   its odometry message within a millisecond): the odometry of a scan is the last odometry
//   message received before it, whatever the stamps say; no scan waits, and none of the
//   stamp rules above applies. The pose is still stamped with the scan's own stamp.
//   With odom_lookup "stamp", a run in which at least 1 % of the scans (and 5 or more) had
//   jittered stamps or odometry arrived out of stamp order ends with a warning that names
//   odom_lookup "arrival" (on Intel, where it fires: 0.126 m on the relations with "stamp", 0.119 m
//   with "arrival").
// - odom_lookup "auto" (the default: what a log needs is read from the log): "stamp" until the
//   same test holds for the scans so far (at least 5 scans, at least 5 out of step, at least 1 %
//   of them). Then the odometry is asked which order is true, the log's arrival order (its
//   stamps jitter: Intel) or its stamp order (messages reordered on the way): its readings so
//   far, kept in arrival order, draw one path in arrival order and another in stamp order
//   (metres plus 0.3 m per radian), and readings out of their true order step back and forth.
//   - The arrival order's path 10 % shorter, or the odometry in stamp order already (only the
//     scans' stamps are off): "arrival" for the rest of the run (one info line, counter
//     "odom_lookup_switched"; Intel decides within its first minute, MIT CSAIL and the
//     simulator's logs never test).
//   - The stamp order's path 10 % shorter: the stamps are trusted for the rest of the run
//     (reordering, above, and none of the jitter rules; one info line).
//   - Neither, or less than 0.5 m drawn: "arrival" meanwhile (counted switched; one info line),
//     the odometry still kept in the buffer, and the test again every 10 readings (at 2000
//     readings undecided, "arrival" for good). Where it then trusts the stamps, the stamp
//     lookup resumes with them.
// - Predictions checked against the scan (counters "predictions_checked", "prediction_odometry",
//   "prediction_velocity", "prediction_previous"): a scan is matched from the odometry
//   prediction; when odometry looks odd, it is matched again from a
//   constant-velocity prediction (the motion between the two previous poses, scaled to the time
//   since the previous scan, at most 3x) and from the previous pose, and the match whose score
//   (the matcher's own: mean likelihood, inlier fraction) is best wins; a prediction wins a tie
//   (within prediction_tie) over those after it in the order odometry, velocity, previous
//   (stale odometry: previous, then velocity; no odometry: velocity, then previous). Odometry
//   looks odd when it jumped (odometry_jump: more than a robot moves in the time since the last
//   fresh reading; counter "odometry_jumps", a warning for the first few), is stale (below), is
//   missing (no odometry received yet) or clamped (the scan is past the newest odometry), or
//   when the scan follows the previous one after more than 3 times the usual interval.
//   Nothing is discarded by these tests: they only decide when to ask the scan. Odometry deltas
//   start again from the reading of every scan whose odometry was odd, so that an odometry
//   reset (a jump to the origin) is one step, not a new origin.
// - Recovery (counter "relocalisations"): from the relocalise_after-th rejected match in a row,
//   the scan is searched (branch and bound, BranchAndBoundMatcher) over relocalise_window
//   [metres, radians] around the chosen prediction against the local map's keyframes within
//   reach, and the best pose scoring at least relocalise_min_score is refined by the matcher
//   (from it, under a tight prior) and kept. Only when that fails too, max_consecutive_rejections
//   in a row restart the local map (below). The pose graph behind the front end sees the
//   relocalised pose like any other, with its covariance.
// - Divergence report: at finish() an info line with the scans matched, rejected, relocalised
//   and the local-map resets, and metrics "unmatched_share" (the share of the distance driven
//   at poses the scan did not confirm: too few points, rejected, a reset) and
//   "relocalisations"; a warning when unmatched_share exceeds divergence_warn_share (the
//   trajectory may have diverged) or the local map restarted; metric "odd_odometry_share" (the
//   share of the scans whose odometry looked odd) and a warning above odd_warn_share (on the
//   battery: at most 15.5 %; 27-38 % where the log's order was shuffled, before reordering).
// - Stale odometry (counter "odometry_stale"): a scan whose odometry pose is bit for bit the
//   previous scan's (MIT CSAIL's freezes for up to five scans mid-turn, then jumps; a robot
//   standing still reads the same) is predicted at the previous pose. The first fresh reading
//   after a stall is applied to the pose of the scan of the last fresh reading, so that a turn
//   the matcher followed during the stall is not added again. Jittered scans are never stale.
//   With odom_smoothing (below) a freeze while the robot moves is smoothed over and not stale;
//   the rule then catches a robot standing still, and freezes under the arrival lookup or with
//   smoothing off.
// - Odometry smoothing (odom_lookup "stamp" only; odom_smoothing seconds, 0: off): the odometry
//   pose at a lookup time is read from an OdometrySmoother (odometry_smoother.h) rather than
//   interpolated: the path odometry drew, with the time along it fitted over +-odom_smoothing.
//   A scan then waits until odometry reaches odom_smoothing past its lookup time (or finish(),
//   or max_pending_scans). Standing still stays bit for bit still (stale, above); an odometry
//   jump is not smoothed across. Smoothing assumes the readings come in their true order: where
//   the odometry taken (stamp order) steps back along its path (a step longer than 5 mm more
//   than 120 degrees off the previous one) at more than 2 % of its steps, once 100 were seen,
//   it stops for the rest of the run with one info line (Intel reordered by stamp: 12 of its
//   first 100 steps).
// - Motion prior: sigma_xy = motion_sigma_xy[0] + motion_sigma_xy[1] * distance travelled,
//   sigma_theta = motion_sigma_theta[0] + motion_sigma_theta[1] * |rotation| +
//   motion_sigma_theta_per_metre * distance travelled (wheel odometry's heading drifts as it
//   drives: on MIT CSAIL 0.25 rad over 1.7 m at the 90th percentile), from the
//   odometry delta since the previous scan. The bases are scaled by
//   sqrt(min(1, interval / motion_sigma_interval)), interval the larger of the scans' running
//   mean interval and the time since the previous scan: the error a base stands for (the last
//   match's, odometry's between readings) grows with the time between scans as a random walk's,
//   so a 40 Hz scanner (25 ms) searches half the window a 10 Hz one does; the bases were set
//   and checked at 5 Hz (the benchmark logs) and 10 Hz (the simulated rooms), which keep them.
// - slam.icp's seed search: where the motion prior is wider than ICP's basin (sigma_xy above
//   0.2 m or sigma_theta above 0.25 rad: scans far apart, a fast turn) or ICP rejected the
//   match, the correlative matcher (its defaults, over the prior's window, on the local map's
//   likelihood field, which slam.icp keeps as slam.correlative does) seeds ICP again under a
//   prior of half those sigmas, and the accepted ICP match of the higher score is kept. (MIT
//   CSAIL at one scan in four: ICP from the odometry alone settled in local minima, 0.073 m
//   against the reference's 0.040 m.)
// - configure() throws InputError for params the schema cannot rule out (the correspondence
//   gates out of order, laser_pose not of 3 numbers, a search window wider than the map margin).
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "correlative_matcher.h"
#include "icp_matcher.h"
#include "local_map_2d.h"
#include "odometry_smoother.h"
#include "scan_points.h"
#include "strata/messages.h"
#include "strata/pose_buffer.h"
#include "strata/stage.h"

namespace strata::slam {

enum class OdomLookup { kAuto, kStamp, kArrival };

// The params both stages share. The schemas (slam.correlative.json, slam.icp.json) own their
// defaults: scanMatchingOptions() sets every field from the params, and nothing here restates
// a default.
struct ScanMatchingOptions {
  ScanPointsOptions scan;  // laser_pose, min_range, max_range
  OdomLookup odom_lookup = OdomLookup::kAuto;
  // Odometry that looks like a jump (a reset, a glitch, a long gap): more than [0] metres (or
  // [1] m/s times the time since the last fresh reading, if more) or [2] radians (or [3] rad/s
  // times that time). It is not discarded: the scan chooses between predictions.
  double odometry_jump[4] = {1.0, 2.0, 1.0, 3.0};
  double voxel_size = 0.0;
  int adaptive_min_points = 0;   // adaptiveVoxelFilter: 0 = the plain voxel filter
  double adaptive_max_voxel = 0.0;
  int keyframe_min_points = 0;   // adaptiveThin of keyframes: 0 = every point
  int min_points = 0;
  double motion_sigma_xy[2] = {};     // metres, metres per metre
  double motion_sigma_theta[2] = {};  // radians, radians per radian
  double motion_sigma_theta_per_metre = 0.0;  // radians per metre travelled
  double motion_sigma_interval = 0.15;        // seconds between scans at which the bases apply
  LocalMapOptions map;                // map_keyframes, keyframe_distance, keyframe_angle
  int max_pending_scans = 0;
  Time max_scan_lead = 0;  // see the contract: jittered stamps
  Time max_scan_lag = 0;
  Time odom_smoothing = 0;  // see the contract: odometry smoothing (0: off)
  Time reorder_window = 0;  // see the contract: reordering (0: off)
  // Motion prior of a scan whose stamp was jittered (at least these, metres and radians).
  double jitter_sigma_xy = 0.0;
  double jitter_sigma_theta = 0.0;
  // After this many rejected matches in a row the local map no longer describes where the
  // robot is: it restarts from the current scan at the predicted pose.
  int max_consecutive_rejections = 0;
  // Predictions checked against the scan: a score margin within which the earlier wins.
  double prediction_tie = 0.02;
  // Recovery: from this many rejections in a row, a branch-and-bound search over the window.
  int relocalise_after = 3;
  double relocalise_window[2] = {2.0, 3.2};  // metres, radians (half-widths)
  double relocalise_min_score = 0.55;
  // Divergence report: warn above this share of the distance driven on odometry alone.
  double divergence_warn_share = 0.05;
  double odd_warn_share = 0.2;  // ... or above this share of scans whose odometry looked odd
  // Normals of keyframe points (ICP's lines): beam-order neighbours on each side, and how far
  // they may be from the point.
  int normal_half_window = 3;
  double normal_max_neighbor_distance = 0.3;
};

// Read the options from params that the stage's schema validated and filled with its defaults
// (every key present; a missing one is an InputError naming it). scanMatchingOptions: the
// shared ones; correlativeOptions and icpOptions: each matcher's own (the matchers' fields
// that are no params keep CorrelativeOptions' and IcpOptions' values).
ScanMatchingOptions scanMatchingOptions(const Params& params);
CorrelativeOptions correlativeOptions(const Params& params);
IcpOptions icpOptions(const Params& params);

class ScanMatchingStage : public Stage {
 public:
  static constexpr Port<msg::LaserScan> kScan{"scan"};
  static constexpr Port<msg::Odometry> kOdom{"odom"};
  static constexpr Port<msg::Pose2D> kPose{"pose"};

  void configure(StageContext& ctx) override;
  void process(const Input& input) override;
  void finish() override;

  // The state of the stage, exposed for tests and benchmarks.
  const LocalMap2D& localMap() const { return *map_; }
  const ScanMatchingOptions& options() const { return options_; }

 protected:
  // Reads the matcher's params (and may adjust the map options it needs).
  virtual void configureMatcher(const Params& params, LocalMapOptions& map) = 0;
  virtual MatchResult match(const Points2d& points, const MotionPrior& prior, LocalMap2D& map) = 0;
  // The angle between the beams of the scan being matched (radians, > 0; 0 before the first).
  double beamSpacing() const { return beam_spacing_; }

 private:
  void drain(bool force);
  // odom: the odometry pose at the scan (nullopt: none received); clamped: past the newest.
  void processScan(const msg::LaserScan& scan, const std::optional<Pose2d>& odom, bool jittered,
                   bool clamped);
  // Recovery: a wide branch-and-bound search around prior.prediction, then the matcher from it.
  std::optional<MatchResult> relocalise(const Points2d& points, const MotionPrior& prior);
  void report();                    // the divergence report (see the contract)
  Pose2d odomAt(Time stamp) const;  // within the buffer: smoothed, or interpolated

  StageContext* ctx_ = nullptr;
  InputPort<msg::LaserScan> scan_in_;
  InputPort<msg::Odometry> odom_in_;
  OutputPort<msg::Pose2D> pose_out_;
  ScanMatchingOptions options_;
  std::unique_ptr<LocalMap2D> map_;
  PoseBuffer odom_;
  std::optional<OdometrySmoother> smoother_;  // odom_smoothing > 0: the same samples, smoothed
  struct Pending {
    Ptr<msg::LaserScan> scan;
    std::optional<Time> odom_at_arrival;  // newest odometry stamp when the scan arrived
  };
  std::deque<Pending> pending_;
  // Reordering (see the contract): messages wait in their stream's `held`, in stamp order,
  // until the newest stamp of the stream is `hold` past theirs.
  struct Held {
    Ptr<msg::Odometry> odom;
    Ptr<msg::LaserScan> scan;
    std::optional<Time> odom_seen;  // a scan: the newest odometry stamp seen when it arrived
  };
  // Hands the held messages on, in stamp order: those the hold has passed, or all.
  void release(bool all);
  void takeOdometry(Time stamp, std::uint64_t seq, const msg::Odometry& odom);
  void autoLookup();  // odom_lookup auto: the order test (see the contract)
  void switchToArrival();
  struct Stream {                                         // odometry's or the scans'
    std::map<std::pair<Time, std::uint64_t>, Held> held;  // (stamp, arrival number)
    std::optional<Time> newest;                           // the newest stamp seen
    Time hold = 0;
    std::optional<std::uint64_t> released_max;  // the latest arrival number handed on
  };
  Stream odom_stream_, scan_stream_;
  std::uint64_t arrivals_ = 0, arrived_seq_ = 0;
  std::vector<std::pair<Time, Pose2d>> order_record_;  // odometry in arrival order, until decided
  std::size_t order_tested_at_ = 0;
  bool order_decided_ = false;
  std::optional<Pose2d> last_taken_;  // the back-step test of odometry smoothing
  double last_step_[2] = {0.0, 0.0};
  std::int64_t steps_ = 0, back_steps_ = 0;
  bool stamps_trusted_ = false;  // the order test found the stamps true and the order not
  std::optional<Pose2d> last_pose_, last_odom_;
  std::optional<Pose2d> arrived_odom_;
  std::optional<Pose2d> ref_pose_, ref_odom_;  // pose and odometry of the last fresh reading's scan
                                               // // odom_lookup arrival: the last odometry received
  std::optional<Time> last_lookup_;            // odometry lookup time of the previous scan
  Pose2d unaccounted_;  // motion matched on jittered scans beyond their odometry delta
  Ptr<msg::LaserScan> counted_jitter_;

  Counter* scans_ = nullptr;
  Counter* too_few_ = nullptr;
  Counter* rejected_ = nullptr;
  Counter* clamped_ = nullptr;
  Counter* keyframes_ = nullptr;
  Counter* resets_ = nullptr;
  Counter* jitter_ = nullptr;
  int consecutive_rejections_ = 0;
  double beam_spacing_ = 0.0;  // see beamSpacing()
  Counter* odom_out_of_order_ = nullptr;
  Counter* stale_ = nullptr;
  Counter* jumps_ = nullptr;
  Counter* switched_ = nullptr;
  Counter* checked_ = nullptr;
  Counter* won_[3] = {};  // prediction_odometry, prediction_velocity, prediction_previous
  Counter* relocalisations_ = nullptr;
  Counter* reordered_ = nullptr;
  // Constant-velocity prediction: the motion between the two previous poses and its duration.
  std::optional<Pose2d> last_motion_;
  Time last_motion_dt_ = 0;
  std::optional<Time> last_stamp_;
  double interval_ema_ = 0.0;  // seconds, the usual time between scans
  double distance_ = 0.0, distance_unmatched_ = 0.0;
  bool warned_no_odometry_ = false;
  bool arrival_ = false;  // the arrival lookup is in force (param, or "auto" switched)
  std::optional<Time> ref_stamp_;  // stamp of the last fresh reading's scan
};

class CorrelativeStage : public ScanMatchingStage {
 public:
  static StageSpec spec();

 protected:
  void configureMatcher(const Params& params, LocalMapOptions& map) override;
  MatchResult match(const Points2d& points, const MotionPrior& prior, LocalMap2D& map) override;

 private:
  CorrelativeMatcher matcher_;
};

class IcpStage : public ScanMatchingStage {
 public:
  static StageSpec spec();

 protected:
  void configureMatcher(const Params& params, LocalMapOptions& map) override;
  MatchResult match(const Points2d& points, const MotionPrior& prior, LocalMap2D& map) override;

 private:
  IcpMatcher matcher_;
  CorrelativeMatcher seeder_;  // the seed search where the prior is wide or ICP failed
  static constexpr double kSeedSigmaXy = 0.2;     // metres: a prior wider than this is seeded
  static constexpr double kSeedSigmaTheta = 0.1;  // radians: the seeded ICP's prior, at most
};

}  // namespace strata::slam
