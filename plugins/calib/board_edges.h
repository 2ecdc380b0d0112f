// The calibration board in an image: the two slanted edges l_AB and l_AC of the triangular board
// of Lin, Chang, Dopfer and Wang (JISE 28, 2012, section 2.3; after Li and Liu, IROS 2007) in
// the rectified left image, with sub-pixel accuracy.
//
// The board is a high-contrast triangle (brighter or darker than its background) whose apex A
// points up (or down: BoardEdgeOptions::apex). Steps of detectBoardEdges():
//   1. Candidates: Gaussian blur (blur_sigma), Canny, cv::HoughLinesP. Segments slanted between
//      min_slant_deg and max_slant_deg from the horizontal are kept; nearly collinear ones are
//      merged into one candidate edge (total length, extent along the line).
//   2. The pair: one edge rising from left to right and one falling (apex up: the rising one on
//      the left; apex down: the falling one on the left), whose intersection, the apex, lies
//      beyond both (above them for apex up, below for apex down), and with the board's interior
//      between them differing from the outside by at least min_contrast grey levels with the
//      same sign on both edges. The pair with the largest total length wins; each edge must be
//      at least min_edge_length long.
//   3. Sub-pixel refinement of each edge, twice: at every pixel along the edge, away from the
//      apex and from the edge's far end by `end_margin` (plus what the other edge needs to stay
//      out of the profile), the grey profile across the edge is sampled (bilinear, quarter-pixel
//      steps, +-profile_half_width px) and the edge is put where a step between the profile's
//      two end levels would hold the same area (the zeroth moment; in the spirit of
//      Tabatabai and Mitchell's moment-preserving edge location, IEEE PAMI 6(2), 1984): exact
//      for any symmetric blur, with no parabola-fit bias. The points are fitted with cv::fitLine
//      (Huber) for a robust start; points beyond 3 RMS of it are dropped and the rest fitted by
//      total least squares in double precision.
//
// Conventions (those of board_laser.h): `ab` is the board's edge on the image's left (the side
// the laser's end E lies on, the robot's left for a camera looking forward), `ac` the one on the
// right, whatever the apex direction. Lines are (a, b, c) with a x + b y + c = 0,
// a^2 + b^2 = 1, in pixels of the image (x right, y down, the centre of pixel (0, 0) at (0, 0),
// OpenCV's and calibration.yaml's convention), signed so that the board's interior is positive.
#pragma once

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <string>

namespace strata::calib {

enum class ApexDirection { kUp, kDown };

struct BoardEdgeOptions {
  ApexDirection apex = ApexDirection::kUp;
  double blur_sigma = 1.0;  // px, before Canny (not before the refinement)
  double canny_low = 40.0;  // Canny's hysteresis thresholds
  double canny_high = 120.0;
  int hough_threshold = 30;        // votes
  double hough_min_length = 30.0;  // px, shortest Hough segment
  double hough_max_gap = 5.0;      // px
  double min_slant_deg = 15.0;     // edge angle from the horizontal
  double max_slant_deg = 85.0;
  double min_edge_length = 60.0;    // px, of a merged candidate edge
  double min_contrast = 20.0;       // grey levels between the board and its background
  double profile_half_width = 5.0;  // px, each side of the edge
  double end_margin = 4.0;          // px kept clear of the edge's ends (apex, far vertex)
  double max_residual = 0.5;        // px, RMS distance of the edge points to a refined line
};

// Returns "" when the options are usable, else what is wrong.
std::string checkOptions(const BoardEdgeOptions& options);

struct ImageLine {
  Eigen::Vector3d abc = Eigen::Vector3d(1, 0, 0);  // a x + b y + c = 0, a^2 + b^2 = 1
  int points = 0;                                  // edge points in the final fit
  double residual = 0.0;                           // px, RMS distance of those points
  Eigen::Vector2d from = Eigen::Vector2d::Zero();  // extent of the points along the line
  Eigen::Vector2d to = Eigen::Vector2d::Zero();

  // Signed distance of a pixel position to the line (positive inside the board).
  double distance(const Eigen::Vector2d& p) const {
    return abc.x() * p.x() + abc.y() * p.y() + abc.z();
  }
};

struct BoardEdges {
  ImageLine ab;                                    // the image's left slanted edge
  ImageLine ac;                                    // the image's right slanted edge
  Eigen::Vector2d apex = Eigen::Vector2d::Zero();  // their intersection, px
  double contrast = 0.0;                           // board minus background, grey levels
};

// The board's two slanted edges in `grey` (CV_8UC1), or nullopt; then `reason`, when given,
// says why ("no slanted edges: 0 candidates rising, 2 falling", "no pair of edges meets above
// the board", ...). An image of another type, or bad options, give nullopt and the problem.
std::optional<BoardEdges> detectBoardEdges(const cv::Mat& grey, const BoardEdgeOptions& options,
                                           std::string* reason = nullptr);

}  // namespace strata::calib
