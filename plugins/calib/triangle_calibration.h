// Laser-camera extrinsics from a triangular board: section 2.3 of Lin, Chang, Dopfer and Wang
// (JISE 28, 2012), after Li and Liu, "An algorithm for extrinsic parameters calibration of a
// camera and a laser range finder using line features" (IROS 2007).
//
// The board (apex A, base vertices B, C) stands at N poses in front of the robot. At each pose
// the scan plane cuts the board's slanted sides at E (on AB) and F (on AC), measured by the
// laser (board_laser.h), and the image shows the sides as lines l_AB and l_AC (board_edges.h).
// A laser point X_L maps into the camera's optical frame as X_C = Phi X_L + T (eq. (4)) and into
// the image as x ~ K X_C (eq. (5)). The extrinsics minimise (eq. (6), (7))
//     sum over poses  rho(d(proj(E), l_AB)^2) + rho(d(proj(F), l_AC)^2),
// d the point-to-line distance in pixels and rho a robust loss, by Levenberg-Marquardt (Ceres,
// automatic differentiation). Beyond the paper (step 2b): the right image's edges add a stereo
// term, and each pose's residuals are weighted by their error model (docs/calibration.md).
//
// Steps of calibrateTriangle():
//   1. Usable poses: E, F finite with z = 0 (within 1 mm; the scan plane), |E - F| > 1 cm,
//      l_AB and l_AC finite with (a, b) not zero (normalised here), and E, F in front of the
//      camera (camera z > 0.05 m) at the initial guess. Fewer than 3 usable poses: refused (each
//      pose gives 2 equations of eq. (7) for 6 unknowns). A pose's right-image lines
//      (has_right) are used when finite, the baseline positive, and the laser's line crosses
//      both edges' planes at the guess.
//   2. Parameters: the camera's pose in the laser frame, as calibration.yaml stores it: its
//      position c (metres, laser frame) and its orientation as a small rotation delta (angle-axis,
//      radians, about the laser's x, y, z axes: roll, pitch, yaw) applied to a reference
//      orientation: R_laser_camera = Exp(delta) R_ref, so X_C = R_ref^T Exp(-delta) (X_L - c)
//      (ceres::AngleAxisRotatePoint). Phi = R_laser_camera^T and T = -Phi c. Never a 9-parameter
//      matrix. LM runs from the initial guess (R_ref = its rotation, delta = 0), unweighted,
//      with the robust loss at loss_scale px; it is re-centred on the estimate (R_ref = the
//      estimate, delta = 0) after each run, so that the covariance below is that of small
//      rotations about the estimate.
//   2b. The stereo term, per edge: the laser's board line (through E and F, fitted to every beam
//      on the board) taken into the left camera meets the plane through the left camera's
//      centre and l_AB at a point P of the 3D edge; P's projection into the right image must lie
//      on the right image's line of AB (px), and the same for AC. It does not depend on where
//      along the line E and F lie, which the laser knows only to a beam spacing, but on the
//      line's offset and direction, which it knows to millimetres. Weights, when the poses
//      carry their error model (e_span, f_span, line_cov) or the stereo term: per pose, the
//      residuals r (2, or 4 with the stereo term) have the covariance C = G X G^T +
//      s_e^2 diag(1, 1, 2, 2): X the laser ends' errors (along the line, uniform over the beam
//      interval: |span|^2 / 12; across it, the line fit's covariance), G = dr/dx (central
//      differences at the estimate), s_e the image lines' noise: estimated as what the laser
//      part leaves of the stereo residuals' mean square (two lines each), at least
//      edge_sigma_floor_px; without the stereo term edge_sigma_px. The pose's residuals are
//      whitened by L^-1 (C = L L^T) and LM runs again, twice, the model re-evaluated at each
//      estimate, the robust loss on each pose's whitened block at loss_sigmas * sqrt(block).
//   3. Observability, at the estimate: the Jacobian of the raw (unweighted) residuals, m x 6.
//      If it is rank deficient (smallest singular value below 1e-9 of the largest), or if with
//      `observability_pixel_sigma` of noise on every residual a position would be uncertain by
//      more than `max_position_sigma` or an angle by more than `max_rotation_sigma_deg` (defaults
//      1 px, 0.25 m, 5 deg: far beyond a usable calibration, whose 10 spread poses give a few mm
//      and a few tenths of a degree per px), the problem is degenerate and refused. The message
//      names the worst-determined quantity, or, when the poses are alike (distances within 10 cm
//      and board directions within 10 deg, the spread that the laser's noise gives repeats of
//      one pose), says so: "the board poses do not constrain the extrinsics: 10 poses at one
//      distance and angle (2.00-2.01 m, -2.3 to 2.6 deg); move and turn the board between poses".
//      A refused result carries the initial guess, not an answer. Known weak spots of eq. (7)
//      alone: the roll about the optical axis needs the board spread across the view (bearings
//      of +-20 deg halve its error against +-10 deg), the camera's forward offset needs several
//      distances (one distance, however turned, leaves it free), and 3 poses leave the forward
//      offset uncertain by decimetres per pixel and are refused by default; the stereo term
//      pins the forward offset at any distance.
//   4. Standard deviations: ceres::Covariance (dense SVD) of the weighted problem at the
//      estimate, without the robust loss, scaled by the weighted residuals' variance
//      s^2 = |W r|^2 / (m - 6) (m residuals; residual_sigma = s, in px when unweighted): position
//      in metres (laser frame x, y, z), rotation in degrees (delta: roll, pitch, yaw about the
//      laser axes of the camera's orientation error). With m = 6 there is no redundancy
//      (s^2 unknown): the standard deviations are NaN. Over 20 seeds of scenes/calib_board.yaml
//      the actual errors are 0.7 to 1.3 times them (tests, tools/calib_accuracy.py); in the
//      synthetic tests (1 cm range noise, 0.3 px line noise, eq. (7) alone) 0.7 to 1.2 times.
//
// Helpers convert Extrinsics (Phi, T: laser to camera, X_C = Phi X_L + T) to calibration.yaml's
// `laser_to_camera` (the pose of the camera's optical frame in the laser frame, mapping camera
// points to laser points: R = Phi^T, t = -Phi^T T; docs/formats.md) and back.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <string>
#include <vector>

#include "strata/messages.h"

namespace strata::calib {

// Pinhole intrinsics of the rectified left camera (fx, fy, cx, cy in pixels).
using Intrinsics = msg::CameraIntrinsics;

// The paper's extrinsics: X_C = R X_L + t (R = Phi, t = T), camera optical frame (x right,
// y down, z forward), laser frame REP 103.
struct Extrinsics {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
};

// One board pose: the laser's ends E (on AB) and F (on AC) in the laser frame (z = 0) and the
// image lines of AB and AC (a x + b y + c = 0; any scale, normalised by the calibration). From
// the detectors: {(E.x, E.y, 0), (F.x, F.y, 0), edges.ab.abc, edges.ac.abc} with E, F of
// extractBoardSegment() and the edges of detectBoardEdges(), whose left/right conventions agree.
struct PoseObservation {
  Eigen::Vector3d e = Eigen::Vector3d::Zero();
  Eigen::Vector3d f = Eigen::Vector3d::Zero();
  Eigen::Vector3d l_ab = Eigen::Vector3d(1, 0, 0);
  Eigen::Vector3d l_ac = Eigen::Vector3d(1, 0, 0);
  // Optional: where along the scan line each edge may lie (board_laser.h's e_span, f_span, z = 0):
  // each end is weighed by its interval as seen in the image (step 2b). Zero: by the residuals
  // alone.
  Eigen::Vector3d e_span = Eigen::Vector3d::Zero();
  Eigen::Vector3d f_span = Eigen::Vector3d::Zero();
  // Optional: the covariance (m^2) of the fitted scan line's offset across itself at E and at F
  // (board_laser.h's line_cov); zero: not modelled.
  Eigen::Matrix2d line_cov = Eigen::Matrix2d::Zero();
  // Optional (the stereo term, step 2b): the same two edges in the right image of the rectified
  // pair, same conventions. has_right = false: this pose gives eq. (7)'s two equations only.
  bool has_right = false;
  Eigen::Vector3d r_ab = Eigen::Vector3d(1, 0, 0);
  Eigen::Vector3d r_ac = Eigen::Vector3d(1, 0, 0);
};

enum class LossKind { kNone, kHuber, kCauchy };

struct CalibrationOptions {
  LossKind loss = LossKind::kHuber;
  double loss_scale = 1.0;  // px of eq. (7): residuals beyond this are down-weighted
  // The stereo term (step 2b) for the poses that carry right-image edges; false: eq. (7) alone,
  // the paper's method (for ablation).
  bool use_right_image = true;
  // px, the image edges' own noise in the weights of step 2b when no stereo term measures it,
  // and the least that the stereo term's estimate of it may be.
  double edge_sigma_px = 0.1;
  double edge_sigma_floor_px = 0.01;
  // The robust loss of the weighted solves (step 2b), in standard deviations of the whitened
  // residuals (per residual).
  double loss_sigmas = 3.0;
  int max_iterations = 200;
  // Observability (step 3): the image noise at which the uncertainty is judged, and the limits.
  double observability_pixel_sigma = 1.0;  // px
  double max_position_sigma = 0.25;        // m
  double max_rotation_sigma_deg = 5.0;     // deg
};

enum class CalibrationStatus {
  kOk,
  kTooFewPoses,  // refused: fewer than 3 usable poses
  kDegenerate,   // refused: the poses do not determine the extrinsics
  kFailed,       // the solver or the covariance failed (the message says how)
};

struct PoseResidual {
  bool used = false;          // false: the pose was not usable (then the distances are NaN)
  double ab = 0.0, ac = 0.0;  // px, signed distance of proj(E) to l_AB and of proj(F) to l_AC
  // px, the stereo term's residuals in the right image (NaN when the pose has none).
  double right_ab = NAN, right_ac = NAN;
};

struct CalibrationResult {
  CalibrationStatus status = CalibrationStatus::kFailed;
  std::string message;          // why, for anything but kOk; a summary for kOk
  Extrinsics estimate;          // the initial guess unless kOk
  bool converged = false;       // Ceres reported convergence (of the re-centred run)
  int iterations = 0;           // LM iterations, both runs
  double final_cost = 0.0;      // Ceres' cost, 1/2 sum rho(d^2), px^2
  double residual_sigma = 0.0;  // px, s = sqrt(2 cost / (2N - 6)); NaN for N = 3
  // With the stereo term: the RMS of each kind of residual at the estimate (px), which weigh
  // them (step 2b); 0 and NaN without.
  int stereo_poses = 0;
  double left_rms_px = NAN, right_rms_px = NAN;
  double edge_sigma_px = NAN;  // the image lines' noise the weights assumed (step 2b)
  int used_poses = 0;
  // One per input pose, in input order, at the solver's estimate (for a refused or failed
  // result too, as a diagnosis).
  std::vector<PoseResidual> residuals;
  // Standard deviations (step 4): the camera's position in the laser frame (m) and its
  // orientation error about the laser's x, y, z axes (roll, pitch, yaw, degrees).
  Eigen::Vector3d position_sigma = Eigen::Vector3d::Constant(NAN);
  Eigen::Vector3d rotation_sigma_deg = Eigen::Vector3d::Constant(NAN);
  // Covariance over (delta (rad), c (m)), s^2 included.
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Constant(NAN);
};

// `baseline`: the rectified pair's (metres, the right camera at +baseline along the left
// camera's x axis); needed only by poses with right-image edges.
CalibrationResult calibrateTriangle(const std::vector<PoseObservation>& poses, const Intrinsics& K,
                                    const Extrinsics& init, const CalibrationOptions& options = {},
                                    double baseline = 0.0);

// calibration.yaml's laser_to_camera (camera pose in the laser frame: X_L = R X_C + t).
Eigen::Isometry3d toLaserToCamera(const Extrinsics& e);
// Its inverse: the paper's (Phi, T) from calibration.yaml's laser_to_camera.
Extrinsics fromLaserToCamera(const Eigen::Isometry3d& laser_to_camera);

// Signed distance (px) of the projection of laser point p to the image line l (normalised), for
// tests and diagnostics; NaN when p is not in front of the camera.
double projectedDistance(const Extrinsics& e, const Intrinsics& K, const Eigen::Vector3d& p,
                         const Eigen::Vector3d& l);

}  // namespace strata::calib
