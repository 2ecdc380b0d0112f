// perturb.laser_odom: perturbs a laser + odometry log in controlled, seeded ways, between a log
// driver and a SLAM front end, for robustness tests of laser SLAM.
//
// Contract
// - Inputs `scan` (LaserScan, required) and `odom` (Odometry, optional); outputs `scan` and
//   `odom`. Every param at its default is the identity: each message is passed on unchanged
//   (the very same message), in the order it arrived, on the port of its kind.
// - Order: what the stage emits, on both ports together, is the order the next stage receives
//   it in (the executor delivers one stage's emissions by emission sequence across its ports,
//   framework/src/executor.cpp). Without shuffle_window a message is emitted while it is
//   processed, so the arrival order (the log's) is kept, less what was dropped.
// - Randomness: each perturbation that draws has its own std::mt19937_64, seeded from
//   std::seed_seq{seed low 32 bits, seed high 32 bits, stream}, and draws from the engine's bits
//   only (no std:: distributions), so a seed repeats a run bit for bit with any standard library,
//   and switching one perturbation on does not change another's draws.
// - Times: "t" is a message's input stamp: every rule reads input stamps, and the turn events
//   read the input (true) odometry's headings; each output pose is computed from every input
//   reading, dropped ones included.
// Scans, in this order:
// - keep_every_scan N: scans 0, N, 2N, ... (arrival index) pass; the rest are dropped
//   (counter scans_dropped).
// - beam_decimation K: beams 0, K, 2K, ... are kept (intensities alike, if present),
//   angle_increment and time_increment are multiplied by K; angle_min is unchanged.
// - beam_count_jitter f: d = U{0..floor(f * n)} beams are removed, h = U{0..d} from the start
//   and d - h from the end; angle_min += h * angle_increment. Beams removed by decimation and
//   jitter are counted (counter beams_dropped).
// - invalid_beam_fraction p: m = round(p * n) beams chosen at random (no repeats); the first
//   floor(m / 2) read max range (range_max, or 1 % above it, at random), the others invalid (NaN
//   or 0, at random). Intensities are kept (counter beams_invalidated: m per scan).
// - scan_stamp_jitter j: the stamp moves by U(-j, +j) seconds.
// Odometry, in this order (with o_i the input pose of reading i):
// - wheel_slip [s, b] (s != 1): the path is re-integrated as a differential drive, wheels b
//   apart, whose right wheel reads s times its true distance: from inc = o_{i-1}^-1 * o_i (ds =
//   inc.x along the heading), l = ds - inc.theta * b/2, r = (ds + inc.theta * b/2) * s, and
//   pose_i = pose_{i-1} * ((l + r)/2, inc.y, (r - l)/b), pose_0 = o_0 (the lateral inc.y is kept).
//   vx and wz go through the same wheel model; vy is kept. So a straight line reads as a curve
//   (ds' = (1 + s)/2 ds, dtheta' = (s - 1) ds / b: clockwise for s < 1), and a counter-clockwise
//   turn reads smaller.
// - kidnap [t_k, dx, dy] (t_k >= 0): the robot is pushed by (dx, dy) in its own frame at
//   t_k seconds after the first scan, without the odometry noticing. Readings at t >= first scan
//   + t_k are translated by -R(theta_k) * (dx, dy), theta_k the (odometry) heading of the first
//   of them, pose_k: each is left-composed with pose_k * push^-1 * pose_k^-1; headings are kept.
//   The scans stay true, so a front end sees the scans (the world) displaced by +push relative to
//   what odometry predicts, between the last scan before t_k and the first after it: a kidnapped
//   robot.
// - odom_reset_at T (>= 0): from the first reading at t >= (first odometry stamp + T) on, poses
//   are re-expressed as origin^-1 * pose, origin that reading's pose (after slip and kidnap); it
//   reads exactly (0, 0, 0). Increments are unchanged; velocities too (counter odom_resets).
// - odom_gap G, odom_jump_turn A: an event starts at a reading whose turn rate, |heading change|
//   / elapsed time back to the newest reading at least 0.5 s older, exceeds odom_turn_rate; not
//   before odom_event_spacing / 2 after the first odometry reading, and at least
//   odom_event_spacing after the previous event's start. From the event's start, readings are
//   removed while t - start < G, or while the (unwrapped) heading differs from that of the last
//   reading before the event by less than A and the turn goes on (rate above odom_turn_rate):
//   the next reading that passes then jumps by the turn made meanwhile (>= A unless the turn
//   ended first). Counters odom_dropped (readings), odom_gaps (events with G > 0), odom_jumps
//   (events with A > 0).
// - odom_delay D: D seconds are added to every odometry stamp (late; negative: early). The
//   order of the messages is kept.
// Both kinds:
// - shuffle_window w: each message that passed gets the key max(stamp, largest stamp so far) +
//   U(0, w) (output stamps), and is released in key order (ties: arrival order) once its key is
//   at most the largest stamp so far, as no later message can then precede it; finish() releases
//   the rest. Two messages swap only if their base stamps are less than w apart (counter
//   reordered: messages released after one that arrived after them).
// - finish() logs one info line summarising what was done, and a warning if odom_gap or
//   odom_jump_turn was set but no turn event fired.
// - configure() throws InputError naming the param for what the schema cannot say: wheel_slip's
//   scale or track width not positive (also StageSpec::check_params, so `strata validate` says
//   it), or an odometry perturbation without `odom` wired.
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <random>
#include <utility>

#include "strata/messages.h"
#include "strata/stage.h"

namespace strata::perturb {

class LaserOdomPerturb : public Stage {
 public:
  static constexpr Port<msg::LaserScan> kScan{"scan"};
  static constexpr Port<msg::Odometry> kOdom{"odom"};

  static StageSpec spec();
  // The params' problems a schema cannot express, for StageSpec::check_params and configure().
  static StageSpec::ParamProblems checkParams(const nlohmann::json& params);

  void configure(StageContext& ctx) override;
  void process(const Input& input) override;
  void finish() override;

 private:
  enum Stream { kBeamJitter, kInvalid, kStampJitter, kShuffle, kStreams };
  enum Count {
    kScansDropped,
    kBeamsDropped,
    kBeamsInvalidated,
    kOdomDropped,
    kOdomGaps,
    kOdomJumps,
    kOdomResets,
    kReordered,
    kCounts
  };
  struct Held {
    MessagePtr message;
    bool scan = false;
  };

  Ptr<msg::LaserScan> perturbScan(const Ptr<msg::LaserScan>& in);  // null: dropped
  Ptr<msg::Odometry> perturbOdom(const Ptr<msg::Odometry>& in);    // null: dropped
  bool inEvent(Time t, double theta);  // whether the reading falls in a gap or jump
  double uniform(Stream s);            // U[0, 1)
  std::uint64_t uniformInt(Stream s, std::uint64_t n);  // U{0..n}
  void pass(MessagePtr message, bool scan);
  void release(Time upto);
  void send(const Held& h);

  StageContext* ctx_ = nullptr;
  InputPort<msg::LaserScan> scan_in_;
  InputPort<msg::Odometry> odom_in_;
  OutputPort<msg::LaserScan> scan_out_;
  OutputPort<msg::Odometry> odom_out_;
  Counter* counts_[kCounts] = {};
  std::mt19937_64 rng_[kStreams];

  // Params.
  int keep_every_ = 1, decimation_ = 1;
  double count_jitter_ = 0, invalid_ = 0;
  Time gap_ = 0, spacing_ = 0, delay_ = 0, scan_jitter_ = 0, shuffle_ = 0;
  double turn_rate_ = 0, jump_ = 0, slip_ = 1, track_ = 0.5;
  std::optional<Time> reset_at_, kidnap_at_;
  double kidnap_dx_ = 0, kidnap_dy_ = 0;

  // State.
  std::int64_t scans_in_ = 0, scans_out_ = 0, odom_read_ = 0, odom_sent_ = 0;
  std::optional<Time> first_scan_, first_odom_;
  Pose2d prev_true_, slipped_;
  std::optional<Eigen::Vector2d> kidnap_offset_;
  std::optional<Pose2d> origin_inv_;
  struct Heading {
    Time t;
    double heading;  // unwrapped
  };
  std::deque<Heading> history_;
  double last_theta_ = 0;
  bool in_event_ = false;
  std::optional<Time> event_start_;
  double event_heading_ = 0;
  std::int64_t events_ = 0;
  std::optional<Time> max_stamp_;
  std::map<std::pair<Time, std::uint64_t>, Held> held_;
  std::uint64_t seq_ = 0, max_released_ = 0;
  bool released_any_ = false;
};

}  // namespace strata::perturb
