// Odometry re-timed along its own path: the odom_smoothing of slam.correlative and slam.icp.
//
// Some logs stamp odometry with the time it was written, not the time it was measured. MIT
// CSAIL's odometry inside each FLASER line is late by a varying part of a scan: at a steady
// 0.25 m per scan it moves 0.13, 0.38, 0.13, 0.22, 0.41 m, and it freezes for up to five scans,
// then catches up. Along a bare corridor a scan cannot tell positions apart, so the motion
// prior, and the pose, follow those steps.
//
// The smoother keeps the path odometry drew and re-estimates only when the robot was where
// along it. The path length s (metres driven plus kTurnLength metres per radian turned) of the
// samples within +-window of the lookup time is fitted by a straight line in time (least
// squares), and the pose is read off the path at the fitted length, clamped to the lengths
// seen in the window. So:
// - a turn stays where odometry put it on the path, and a robot turning in place still turns;
// - a robot standing still has a flat s and gets the very pose it stands at, bit for bit (the
//   stages' stale rule still sees it);
// - a constant acceleration a shifts the fitted length by about a * window^2 / 6 at every
//   scan alike, so the motion between two scans, which is all the prior uses, is unbiased;
// - a step that is an odometry jump (odometry_jump: a reset, a glitch) breaks the path in two,
//   and no fit crosses it, so the jump stays one step between two scans.
// With fewer than three samples in the window the pose is interpolated in time, as PoseBuffer
// does.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <deque>

#include "strata/geometry.h"
#include "strata/message.h"

namespace strata::slam {

// An odometry jump (a reset, a glitch; the stages' odometry_jump [m, m/s, rad, rad/s]): a move of
// `distance` metres and `turn` radians in `seconds` beyond max(jump[0], jump[1] * seconds) or
// max(jump[2], jump[3] * seconds).
inline bool isOdometryJump(double distance, double turn, double seconds, const double* jump) {
  return distance > std::max(jump[0], jump[1] * seconds) ||
         std::abs(turn) > std::max(jump[2], jump[3] * seconds);
}

class OdometrySmoother {
 public:
  // Metres of path per radian turned: about a robot's radius (a point on its rim moves that far).
  static constexpr double kTurnLength = 0.3;

  // window: half-width of the fit (> 0); jump: [m, m/s, rad, rad/s] as the stages'
  // odometry_jump (isOdometryJump).
  OdometrySmoother(Time window, const std::array<double, 4>& jump) : window_(window), jump_(jump) {}

  // Samples in stamp order (the stage's PoseBuffer refuses older ones first); a sample at the
  // newest stamp replaces it.
  void add(Time stamp, const Pose2d& pose);

  // The smoothed pose at `stamp`, which must lie within [oldest(), newest()]. The fit uses the
  // samples up to stamp + window that have arrived: wait for them where it matters.
  Pose2d at(Time stamp) const;

  bool empty() const { return samples_.empty(); }
  Time newest() const { return samples_.back().stamp; }
  Time window() const { return window_; }

  // Drops samples more than one window before `stamp`, keeping what lookups at `stamp` or
  // later use.
  void trimBefore(Time stamp);

 private:
  struct Sample {
    Time stamp;
    Pose2d pose;
    double theta;  // unwrapped heading
    double s;      // path length since the first sample of its piece
    int piece;     // pieces of path between odometry jumps
  };
  void link(Sample& next, const Sample& prev) const;

  Time window_;
  std::array<double, 4> jump_;
  std::deque<Sample> samples_;
};

}  // namespace strata::slam
