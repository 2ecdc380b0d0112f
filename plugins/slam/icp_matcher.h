// IcpMatcher: point-to-line iterative closest point, scan to local map, in 2D.
//
// Point-to-line ICP after Censi, "An ICP variant using a point-to-line metric", ICRA 2008,
// and Chen and Medioni, "Object modelling by registration of multiple range images", 1992:
// minimising the distance of each scan point to the tangent line of its nearest map point,
// instead of to the point itself, converges in a few iterations and does not depend on the
// map's points lying exactly where the scan's beams hit.
//
// Steps of match():
//   1. Start from the odometry prediction.
//   2. Each iteration: move the scan's points by the current pose; for each, find the nearest
//      map point within the correspondence gate (PointGrid2D lookup). The gate starts at
//      max_correspondence_distance (or two sigma of the prior's translation, if farther: at most
//      1.5 m) and shrinks geometrically (factor gate_shrink) to
//      min_correspondence_distance, so early iterations can pull in a poor prediction and
//      late ones ignore points that have no counterpart in the map (outlier policy 1). A
//      point's gate never shrinks below range x beam_spacing, the spacing of the map's points
//      where the same laser saw the same wall (up to 60 degrees of incidence): a point on a
//      wall lies at most half a spacing along it from the nearest map point. At Intel's 180
//      beams that is 0.15 m at 8.6 m; at 45 beams (4 degrees) 0.35 m at 5 m, where a fixed
//      0.15 m gate found no counterpart for most points and rejected the match.
//   3. Residual r_i = n_q . (T p_i - q), n_q the map point's normal (from a line fit to its
//      scan neighbours). Huber weights (threshold huber_delta) bound the pull of points that
//      still fit badly (outlier policy 2).
//   4. One Gauss-Newton step on sum_i w_i r_i^2 / huber_delta^2 plus the motion prior
//      (x - x^)^2 / sigma_xy^2 + (theta - theta^)^2 / sigma_theta^2, linearised in
//      (dx, dy, dtheta); solve the 3x3 normal equations.
//   5. Converged when the step is below translation_epsilon and rotation_epsilon, or after
//      max_iterations (which counts as converged too: the pose is whatever was reached).
//   6. Starts: ICP runs from the prediction and from the prediction turned by +-restart_angle,
//      ... +-k x restart_angle, all under the motion prior (k: the prior's rotation sigma in
//      restart_angles, at least start_angles, at most restarts); the accepted result with
//      the most inliers wins (the prediction's on a tie). A turn that odometry misreads by more
//      than the correspondences reach (10 deg at 3 m is 0.5 m) pulls a single start into the
//      wrong basin, and the error stays in the heading for good.
//      Restarts: if every one of those is rejected (steps 7-8), ICP runs again from
//      the prediction turned by +-restart_angle, +-2 restart_angle, ... (`restarts` each way),
//      with the rotation prior widened to 1 rad (it is the predicted heading that failed), and the
//      accepted result with the most inliers wins (the nearest start on a tie). ICP's basin of
//      convergence is narrow in rotation, and wheel odometry errs most in rotation: fast
//      turns, and logs whose odometry stalls and then jumps (MIT CSAIL).
//   7. Outside the prior: a pose more than max_prior_sigmas sigma_xy (or sigma_theta) from the
//      prediction is rejected (then the restarts of step 6 run). Along a corridor the lines
//      leave ICP free, and door frames can pull it a door's width ahead (Intel: single-scan
//      0.6 m slips where the robot moved 0.06 m).
//   8. Accept only if at least min_inlier_fraction of the scan's points end within
//      inlier_distance of their line under the final gate; otherwise ok = false (the stage
//      falls back to the prediction). The inverse information matrix, scaled by the inliers'
//      residual variance, is the covariance.
#pragma once

#include "point_grid_2d.h"
#include "scan_matcher_2d.h"

namespace strata::slam {

struct IcpOptions {
  int max_iterations = 30;
  double max_correspondence_distance = 0.5;   // metres, first iteration's gate
  double min_correspondence_distance = 0.15;  // metres, the gate it shrinks to
  double gate_shrink = 0.7;
  double huber_delta = 0.015;     // metres
  double inlier_distance = 0.05;  // metres
  double min_inlier_fraction = 0.3;
  double translation_epsilon = 1e-4;  // metres
  double rotation_epsilon = 1e-4;     // radians
  int restarts = 15;                  // extra starts on each side of the prediction's heading
  int start_angles = 1;               // starts always tried on each side (see match())
  double max_prior_sigmas = 4.0;      // reject a pose farther than this from the prediction (0: off)
  double restart_angle = 0.1;         // radians between starts
};

class IcpMatcher {
 public:
  explicit IcpMatcher(IcpOptions options = {}) : options_(options) {}

  // points: the scan's points in the base frame; map_normals: one per map point of `grid`.
  // beam_spacing: the angle between the laser's beams (radians; 0: unknown), which sets each
  // point's smallest correspondence gate (see step 2).
  MatchResult match(const Points2d& points, const MotionPrior& prior, const PointGrid2D& grid,
                    const Points2d& map_normals, double beam_spacing = 0.0) const;

  const IcpOptions& options() const { return options_; }

 private:
  // floors: per point, the smallest gate (empty: min_correspondence_distance for all).
  MatchResult matchFrom(const Points2d& points, const MotionPrior& prior, const Pose2d& start,
                        const PointGrid2D& grid, const Points2d& map_normals,
                        const std::vector<double>& floors) const;

  IcpOptions options_;
};

}  // namespace strata::slam
