// CorrelativeMatcher: real-time correlative scan matching in 2D.
//
// Olson, "Real-Time Correlative Scan Matching", ICRA 2009. The pose is searched exhaustively
// over a window in (x, y, theta) around the odometry prediction, scoring each candidate by how
// well the scan's points land on a rasterised likelihood of the map (times the motion prior),
// which is robust to poor initial guesses where gradient-based matchers (ICP) fall into local
// minima. The multi-resolution search of the paper's section IV makes it fast.
//
// Steps of match():
//   1. Angular step from the map resolution and the scan's range (its 90th percentile), so
//      that one step moves a point by about one cell (Olson sec. III-C; Cartographer's
//      real_time_correlative_scan_matcher_2d uses the farthest point). The windows are the
//      params', narrowed to window_sigmas standard deviations of the motion prior. Rotate the
//      points once per angle of the window and discretise them to cells.
//   2. Coarse level: for every angle and every block of k x k translations (k = the field's
//      coarse factor), score the points against the max-pooled field. Because each pooled cell
//      holds the maximum of the fine cells it covers, and the prior is bounded by its value at
//      the block's point nearest to the prediction, this score bounds every fine candidate of
//      the block from above.
//   3. Branch and bound: visit blocks in decreasing order of bound and score every fine
//      candidate of the block against the full-resolution field; stop at the first block whose
//      bound is not above the best fine score found. The result is the exact maximum of the
//      exhaustive full-resolution search.
//   4. Local refinement (optional): Gauss-Newton on sum_i (1 - L(T p_i))^2 plus the motion
//      prior, with L interpolated bicubically, from the best candidate; it recovers the
//      sub-cell part of the pose that the discrete search cannot (Cartographer does the same
//      with Ceres). A step that does not lower the cost is halved, then abandoned. The inverse
//      of the Gauss-Newton information matrix, scaled by the residual variance, is the
//      covariance.
//   5. Reject (ok = false) when the best candidate's mean likelihood is below min_score: the
//      scan does not fit the map anywhere in the window.
#pragma once

#include "likelihood_field_2d.h"
#include "scan_matcher_2d.h"

namespace strata::slam {

struct CorrelativeOptions {
  double linear_window = 0.3;    // metres, half-width of the search in x and y
  double angular_window = 0.35;  // radians, half-width of the search in theta
  double angular_step = 0.0;     // radians; 0: from the resolution and the farthest point
  double window_sigmas = 3.0;    // the windows shrink to this many prior standard deviations
  bool refine = true;
  int refine_iterations = 10;
  double min_score = 0.2;
};

class CorrelativeMatcher {
 public:
  explicit CorrelativeMatcher(CorrelativeOptions options = {}) : options_(options) {}

  // points: the scan's points in the base frame.
  MatchResult match(const Points2d& points, const MotionPrior& prior,
                    const LikelihoodField2D& field) const;

  const CorrelativeOptions& options() const { return options_; }

 private:
  CorrelativeOptions options_;
};

}  // namespace strata::slam
