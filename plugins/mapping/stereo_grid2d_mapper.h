// map.stereo_grid2d: the stereo occupancy grid of Lin et al. (JISE 2012), sections 3.2-3.3:
// filtered depth images projected into the laser plane, the error model of eq. (8), the
// per-beam laser filter, and the log-odds update of eq. (2) on the band of cells around each
// point (the steps are in stereo_inserter_2d.h).
//
// Contract
// - Inputs: `depth` (DepthImage, required; the filtered, downsampled depth, NaN = no depth),
//   `scan` (LaserScan, required; for the per-beam filter), `pose` (Pose2D, required; the robot's
//   base_link in the map frame), `trajectory` (Trajectory2D, optional: see below). Output: `map`
//   (OccupancyGrid2D in the poses' frame).
// - Pose: each frame is placed at the robot pose at the frame's own stamp, looked up in a
//   PoseBuffer (strata/pose_buffer.h), i.e. INTERPOLATED between the poses around it, never the
//   nearest scan's pose. A frame newer than every pose waits (in arrival order) until a pose at
//   or after its stamp arrives; a frame older than every pose held is skipped and counted
//   ("frames_too_old"); frames still waiting at finish() are counted ("frames_without_pose").
// - Scan: the scans of the last `scan_history` seconds (param, default 2 s) are held; a frame
//   is filtered with the one whose stamp is nearest to the frame's, chosen once a scan at or
//   after the frame's stamp has arrived (a frame with its pose waits for it; at finish() the
//   frames still waiting take the nearest scan held). With no scan within
//   `max_scan_dt` (default 0.5 s) of the frame, the frame is skipped and counted
//   ("frames_without_scan"): without the laser filter, ceiling lamps and reflections would enter
//   the map.
// - A frame whose size does not match its buffer or its intrinsics (or with non-positive focal
//   length or baseline) is skipped and counted ("frames_bad_image"); the first one logs a
//   warning that says what is wrong.
// - The laser sits at param `laser_pose` [x, y, theta] in base_link (as map.grid2d); the frame's
//   points, in the laser frame by calibration.laser_to_camera, go to the map by
//   pose * laser_pose.
// - Params (schemas/map.stereo_grid2d.json): resolution, disparity_sigma, bound_sigmas,
//   beam_quantiles [lo, hi], min_group, max_depth, clear_free, free_min_range, laser_explains,
//   laser_range_sigma, l_occ, l_free, l_min, l_max,
//   laser_pose, max_scan_dt, scan_history, publish_every. configure() rejects what the schema
//   cannot express (quantiles out of order, l_free <= l_min, l_occ >= l_max) with an InputError
//   naming the param.
// - `map` is emitted by finish() (stamped with the last inserted frame, cropped to the observed
//   cells) and after every `publish_every` inserted frames when that is > 0. No frame inserted:
//   nothing emitted, and a warning says why.
// - Input `trajectory` (Trajectory2D, optional; a loop-closing back end's, e.g. slam.pose_graph):
//   when wired, every inserted frame is kept, and each time the map is emitted (publish_every,
//   finish()) after a trajectory of a higher revision arrived than the one last drawn (older or
//   repeated revisions are ignored), the grid is rebuilt from scratch: every kept frame inserted
//   again, in insertion order, with the same scan for its beam filter, at its corrected pose, the
//   newest trajectory interpolated at the frame's stamp (trajectory_redraw.h; nodes not after
//   the previous one are skipped). A frame outside the trajectory's stamps keeps the pose it was
//   inserted at. Counter "rebuilds". The back end sends its final trajectory from its finish(),
//   which runs before this stage's, so the map of a run is drawn from the final poses. The
//   per-frame counters count the live insertion only (a rebuild adds to none of them), and
//   framePoses() stays the live poses.
// - Memory: not wired, nothing is kept. Wired, per inserted frame: the shared Ptrs of the depth
//   image and of the scan chosen for its filter (the messages themselves stay alive for the run:
//   the depth buffer, width x height floats, and the scan's ranges, shared with every other
//   reader, never copied) and the live pose, 56 bytes of bookkeeping each; a scan filtering
//   several frames is held once. The trajectory held is the newest one only.
// - Counters: frames_inserted, frames_too_old, frames_without_pose, frames_without_scan,
//   frames_bad_image, poses_out_of_order, points_projected, points_beyond_laser,
//   points_laser_explained, points_quantile, cells_occupied, rebuilds.
#pragma once

#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "log_odds_grid_2d.h"
#include "stereo_inserter_2d.h"
#include "strata/messages.h"
#include "strata/pose_sync.h"
#include "strata/stage.h"
#include "trajectory_redraw.h"

namespace strata::mapping {

class StereoGrid2DMapper : public Stage {
 public:
  static constexpr Port<msg::DepthImage> kDepth{"depth"};
  static constexpr Port<msg::LaserScan> kScan{"scan"};
  static constexpr Port<msg::Pose2D> kPose{"pose"};
  static constexpr Port<msg::Trajectory2D> kTrajectory{"trajectory"};
  static constexpr Port<msg::OccupancyGrid2D> kMap{"map"};
  static StageSpec spec();

  void configure(StageContext& ctx) override;
  void process(const Input& input) override;
  void finish() override;

  const LogOddsGrid2D* grid() const { return grid_.get(); }
  // The robot pose each inserted frame was placed at, for tests.
  const std::vector<Pose2d>& framePoses() const { return frame_poses_; }
  // The resolved params (for tests).
  const StereoModel& model() const { return model_; }
  const BeamFilterOptions& beamFilter() const { return filter_; }
  bool clearFree() const { return clear_free_; }
  double freeMinRange() const { return free_min_range_; }
  const Pose2d& laserPose() const { return laser_pose_; }
  const RecentScans& recentScans() const { return scans_; }
  // The frames kept for a redraw (for tests; none unless `trajectory` is wired).
  std::size_t keptForRedraw() const { return kept_.size(); }
  int publishEvery() const { return publish_every_; }

 private:
  void drain();
  void insert(const msg::DepthImage& depth, const Pose2d& robot);
  // One frame into the grid with the laser at `laser_in_map`: the steps of stereo_inserter_2d.h,
  // no counter touched (the live insertion and rebuild() share it).
  struct FrameStats {
    std::size_t points = 0;
    BeamFilterStats filter;
    StereoInsertStats insert;
  };
  FrameStats draw(const msg::DepthImage& depth, const msg::LaserScan& scan,
                  const Pose2d& laser_in_map);
  void publish();
  // Redraws the grid from the kept frames at the newest trajectory's poses.
  void rebuild();

  StageContext* ctx_ = nullptr;
  InputPort<msg::DepthImage> depth_in_;
  InputPort<msg::LaserScan> scan_in_;
  InputPort<msg::Pose2D> pose_in_;
  InputPort<msg::Trajectory2D> trajectory_in_;
  OutputPort<msg::OccupancyGrid2D> map_out_;

  std::unique_ptr<LogOddsGrid2D> grid_;
  StereoModel model_;
  BeamFilterOptions filter_;
  bool clear_free_ = false;
  double free_min_range_ = 0.0;
  Pose2d laser_pose_;
  int publish_every_ = 0;

  std::optional<PoseSync<msg::DepthImage>> sync_;
  RecentScans scans_;
  std::int64_t inserted_ = 0;
  Time last_stamp_ = 0;
  std::vector<Pose2d> frame_poses_;

  // With `trajectory` wired (keep_): every inserted frame, what it was inserted with.
  struct Kept {
    Ptr<msg::DepthImage> depth;
    Ptr<msg::LaserScan> scan;  // the scan of its beam filter
    Pose2d robot;              // the live pose
  };
  bool keep_ = false;
  std::vector<Kept> kept_;
  PlacedPtrs<msg::DepthImage> placed_;  // the Ptrs of the frames sync_ holds
  RecentScanPtrs scan_ptrs_;            // the Ptrs of the scans scans_ holds
  TrajectoryRedraw redraw_;
  Counter* rebuilds_ = nullptr;

  Counter* frames_inserted_ = nullptr;
  Counter* frames_without_scan_ = nullptr;
  Counter* frames_bad_image_ = nullptr;
  Counter* points_projected_ = nullptr;
  Counter* points_beyond_laser_ = nullptr;
  Counter* points_quantile_ = nullptr;
  Counter* points_laser_explained_ = nullptr;
  Counter* cells_occupied_ = nullptr;
};

}  // namespace strata::mapping
