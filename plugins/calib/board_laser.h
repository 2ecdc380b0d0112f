// The calibration board in a laser scan: the segment where the scan plane cuts the triangular
// board of Lin, Chang, Dopfer and Wang (JISE 28, 2012, section 2.3; after Li and Liu, IROS 2007),
// and its two end points E and F, which lie on the board's slanted sides AB and AC.
//
// The board is the nearest object in front of the robot that stands clear of its background.
// Steps of extractBoardSegment():
//   1. Split the scan into segments of consecutive valid beams (LaserScan::valid()); a segment
//      ends at an invalid beam or where two neighbouring ranges differ by more than
//      `jump_distance`.
//   2. Keep the segments that lie wholly inside the range window [min_range, max_range] and the
//      bearing window [min_bearing, max_bearing] (every point); fit a line to each (total least
//      squares) and drop an end point (at most 6, one at a time) while it lies farther than 4 RMS
//      residuals (at least 4 mm) from the line through the points between the ends: a mixed
//      return at the board's edge.
//   3. Check each kept segment in this order: at least `min_points` points, an RMS line
//      residual of at most `max_line_residual`, both ends clear (the beam just beyond each end
//      is invalid or farther than that end by more than `jump_distance`; a nearer beam means
//      that something occludes the board's edge, and the scan end is not an edge either), and a
//      length between `min_length` and `max_length` (measured between the refined E and F).
//      The board is the passing segment whose centroid is nearest to the laser.
//   4. Refine the ends. The board's true edge lies somewhere between the last beam on the board
//      and the first beam beyond it. EdgeEstimate::kMidBearing (the default) puts it on the
//      fitted line at the bearing halfway between those two beams: over random placements this
//      is unbiased and errs along the board by at most half a beam spacing (r * dtheta / 2 /
//      cos(incidence): 8.7 mm at 2 m for a 0.5 deg scanner facing the board; uniform, so 5 mm
//      RMS). kLastPoint takes the last beam on the board projected onto the line: never outside
//      the board, but on average half a beam spacing inside it at each end (tests: -9.4 mm at
//      2 m), a chord too short that the calibration would absorb into wrong extrinsics. Both
//      lie on the fitted line, which removes the range noise across the board except the line's
//      own error at its ends (about 2 sigma / sqrt(n) for n beams: 3.5 mm for 1 cm of noise and
//      33 beams). For the paper's camera the along-board error is the larger one in the image.
//
// Order of E and F: the scan runs counter-clockwise (bearing grows to the robot's left).
// E is the end with the larger bearing (the robot's left), F the end with the smaller bearing
// (the robot's right), whichever way the scan's beams are listed (angle_increment of either
// sign). The board's side on the robot's left is called AB and the one on its right AC, whether
// the apex is up or down; for a camera looking forward (and not rolled by 90 deg or more), the
// robot's left is the image's left, so E lies on the image's left slanted edge
// (BoardEdges::ab, board_edges.h) and F on the right one (BoardEdges::ac).
//
// All positions are in the laser frame (REP 103: x forward, y left; the scan plane is z = 0),
// metres; bearings in radians, counter-clockwise from x.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <optional>
#include <string>

#include "strata/messages.h"

namespace strata::calib {

enum class EdgeEstimate {
  kMidBearing,  // the fitted line at the bearing halfway to the first beam beyond the board
  kLastPoint,   // the last beam on the board, projected onto the fitted line
};

struct BoardLaserOptions {
  double min_range = 0.3;           // metres, window for every point of the board
  double max_range = 5.0;           // metres
  double min_bearing = -M_PI / 3;   // radians, window for every point of the board
  double max_bearing = M_PI / 3;    // radians
  int min_points = 10;              // beams on the board
  double max_line_residual = 0.02;  // metres, RMS orthogonal distance to the fitted line
  double min_length = 0.1;          // metres, |E - F|
  double max_length = 1.5;          // metres
  double jump_distance = 0.1;       // metres: a range step larger than this splits segments
  EdgeEstimate edge = EdgeEstimate::kMidBearing;
};

// Returns "" when the options are usable, else what is wrong ("min_points must be at least 2").
std::string checkOptions(const BoardLaserOptions& options);

struct BoardSegment {
  Eigen::Vector2d e = Eigen::Vector2d::Zero();  // end on side AB: the larger bearing (left)
  Eigen::Vector2d f = Eigen::Vector2d::Zero();  // end on side AC: the smaller bearing (right)
  int points = 0;                               // beams used in the line fit
  double residual = 0.0;                        // metres, RMS orthogonal distance to the line
  double length = 0.0;                          // metres, |E - F|
  int first_beam = 0, last_beam = 0;            // beam indices of the fitted points (F end, E end)
  // Where each edge may lie: the fitted line's points on the last beam on the board and on the
  // first beam beyond it, as the vector from the former to the latter (metres). The edge lies
  // anywhere between them (uniformly over random placements); the calibration weighs each end
  // by its length as it appears in the image.
  Eigen::Vector2d e_span = Eigen::Vector2d::Zero();
  Eigen::Vector2d f_span = Eigen::Vector2d::Zero();
  // The covariance (m^2) of the fitted line's offset across itself at E and at F (rows, columns:
  // E, F), from the fit's residuals: s^2 (1/n + t_i t_j / sum t^2), t along the line from the
  // points' centroid, s^2 = n rms^2 / (n - 2).
  Eigen::Matrix2d line_cov = Eigen::Matrix2d::Zero();
  // The fitted line: n . p = d, |n| = 1, n pointing away from the laser (d > 0).
  Eigen::Vector2d normal = Eigen::Vector2d::UnitX();
  double distance = 0.0;
};

// The board's segment in `scan` (steps above), or nullopt; then `reason`, when given, says why:
// "no segment within the range window [0.3, 5] m and the bearing window [-60, 60] deg", or,
// for the segment inside the windows that passed the most checks (the nearest of those), the
// first check it failed: "the nearest segment (2.00 m, bearing 3.1 deg) has 4 points, need 10",
// "... is occluded at its left end (a nearer return beside it)", "... is 2.013 m long, expected
// 0.1 to 1.5 m". An empty scan or bad options give nullopt and the problem.
std::optional<BoardSegment> extractBoardSegment(const msg::LaserScan& scan,
                                                const BoardLaserOptions& options,
                                                std::string* reason = nullptr);

}  // namespace strata::calib
