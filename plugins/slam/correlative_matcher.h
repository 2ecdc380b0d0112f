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
//   4. Local refinement (optional), from the best candidate: Gauss-Newton on
//      sum_i d^2(T p_i) / sigma^2 plus the motion prior, d^2 the field's squared distance to
//      the map (bicubic, capped at 3 sigma so that points without a counterpart do not pull);
//      it recovers the sub-cell part of the pose that the discrete search cannot (Cartographer
//      refines with Ceres on its probability grid; see LikelihoodField2D for why the squared
//      distance and not the likelihood). A step that does not lower the cost is halved, then
//      abandoned. The inverse of the Gauss-Newton information matrix, scaled by the residual
//      variance, is the covariance.
//   Acceptance: of the scan's points, those near the map's structure (the pooled field above
//   zero at the best candidate: a map point within about a coarse cell) must be at least
//   min_overlap of them, and their mean likelihood at least min_score. A scan that sees much
//   the map has not seen yet (a new corridor after a turn; scans far apart) is judged on what
//   the map can say about it: on MIT CSAIL at one scan in eight, the right pose of the scan
//   after a turn scored 0.46 over all its points, and every later scan was lost.
//   5. Recovery: when the best candidate fails that test, search once
//      more over recovery_angular_window / recovery_linear_window, with the rotation prior
//      widened to 1 rad (wheel odometry that stalls and then jumps, as MIT CSAIL's does, misses by
//      more than any sensible window). Reject (ok = false) if that is below min_score too: the scan
//      does not fit the map anywhere near the prediction.
#pragma once

#include "likelihood_field_2d.h"
#include "scan_matcher_2d.h"

namespace strata::slam {

struct CorrelativeOptions {
  double linear_window = 1.5;    // metres, largest half-width of the search in x and y
  double angular_window = 1.6;   // radians, largest half-width of the search in theta
  double angular_step = 0.0;     // radians; 0: from the resolution and the farthest point
  double window_sigmas = 3.0;    // the windows shrink to this many prior standard deviations
  bool refine = true;
  int refine_iterations = 10;
  double min_score = 0.5;                // mean likelihood of the points near the map's structure
  double min_overlap = 0.3;              // share of the points that must be near it
  double recovery_linear_window = 0.5;   // metres
  double recovery_angular_window = 3.2;  // radians (all headings)
};

class CorrelativeMatcher {
 public:
  explicit CorrelativeMatcher(CorrelativeOptions options = {}) : options_(options) {}

  // points: the scan's points in the base frame.
  MatchResult match(const Points2d& points, const MotionPrior& prior,
                    const LikelihoodField2D& field) const;

  const CorrelativeOptions& options() const { return options_; }

 private:
  // Candidates farther than window_sigmas standard deviations of the motion prior could only
  // win against a score that is (nearly) zero everywhere: the prior narrows the windows of the
  // first search. One search (steps 1-4) over the given windows.
  MatchResult search(const Points2d& points, const MotionPrior& prior,
                     const LikelihoodField2D& field, double linear_window,
                     double angular_window) const;

  CorrelativeOptions options_;
};

}  // namespace strata::slam
