// calib.triangle: the laser-camera extrinsics from a capture of the paper's triangular board
// (Lin, Chang, Dopfer and Wang, JISE 2012, section 2.3), as a stage, so that `strata calibrate`
// and any pipeline (a bag recorded with the board in front of the robot) run the same code.
//
// Contract
// - Inputs `scan` (LaserScan) and `stereo` (StereoFrame), both required: one board pose per
//   stereo frame, paired with the scan nearest its stamp within `max_scan_dt` (else the pose is
//   skipped). Frames and scans are held until finish(): a capture has tens of poses.
// - Per pose: the board's laser segment and its ends E, F (board_laser.h), the board's two
//   slanted edges in the left image (board_edges.h). A pose where either is not found is
//   skipped, named (its index and stamp) with the reason in the log, the report and the counter
//   poses_skipped; it is never used. With `use_right_image` (default), the same edges in the
//   right image add the stereo term (triangle_calibration.h, step 2b); a pose whose right image
//   shows no board keeps eq. (7) alone, named in the log, the report ("right_image") and the
//   counter poses_without_right_edges.
// - finish(): the eq. (7) minimisation over the usable poses (triangle_calibration.h) from the
//   initial guess: param `init` ([x, y, z, roll, pitch, yaw]: the camera's position in the laser
//   frame, metres, and the orientation of its body (x forward, y left, z up) in the laser frame,
//   degrees, rotations about x, y, z), or, when `init` is empty, the frames' own
//   calibration.yaml extrinsics. A refused problem (fewer than 3 usable poses, a degenerate set
//   of poses) is an InputError saying why: no calibration is written, the report is.
// - Outputs (output paths, ctx.outputPath): `path`, the calibration.yaml of the frames with the
//   estimated laser_to_camera (formats::saveCalibration); `report`, a JSON of the estimate, its
//   standard deviations, the residual per pose in pixels (eq. (7); and the stereo term's,
//   "right_residual_px"), the image edges' noise the weights assumed, and every skipped pose
//   with its reason;
//   `pictures`, a folder of one PNG per pose: the left image with the detected edges (yellow),
//   E and F projected with the initial guess (red) and with the estimate (green).
// - Metrics: used_poses, skipped_poses, residual_rms_px, position_sigma_m (largest axis),
//   rotation_sigma_deg (largest axis).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "board_edges.h"
#include "board_laser.h"
#include "strata/messages.h"
#include "strata/stage.h"
#include "triangle_calibration.h"

namespace strata::calib {

// The camera pose [x, y, z (m), roll, pitch, yaw (deg)] of its body frame in the laser frame, as
// calibration.yaml's laser_to_camera (the optical frame's pose in the laser frame).
Eigen::Isometry3d laserToCameraFromPose(const std::vector<double>& pose);
// And back: the same six numbers of a laser_to_camera.
std::vector<double> poseFromLaserToCamera(const Eigen::Isometry3d& laser_to_camera);

class TriangleCalibrationStage : public Stage {
 public:
  static constexpr Port<msg::LaserScan> kScan{"scan"};
  static constexpr Port<msg::StereoFrame> kStereo{"stereo"};
  static StageSpec spec();

  void configure(StageContext& ctx) override;
  void process(const Input& input) override;
  void finish() override;

 private:
  struct Pose {
    Ptr<msg::StereoFrame> frame;
    Ptr<msg::LaserScan> scan;  // the nearest, once paired
  };

  StageContext* ctx_ = nullptr;
  InputPort<msg::LaserScan> scan_in_;
  InputPort<msg::StereoFrame> stereo_in_;
  BoardLaserOptions laser_;
  BoardEdgeOptions edges_;
  CalibrationOptions solver_;
  std::vector<double> init_;
  Time max_scan_dt_ = 0;
  std::filesystem::path path_, report_, pictures_;
  std::vector<Ptr<msg::LaserScan>> scans_;
  std::vector<Ptr<msg::StereoFrame>> frames_;
};

}  // namespace strata::calib
