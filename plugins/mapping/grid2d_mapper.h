// map.grid2d: builds the laser occupancy grid of Lin et al. (JISE 2012), section 2.2, from scans
// placed at the robot's pose: the log-odds update of eq. (2), probabilities by eq. (3).
//
// Contract
// - Inputs: `scan` (LaserScan, required) and `pose` (Pose2D, required; the robot's base_link in
//   the map frame, e.g. slam.pose). Output: `map` (OccupancyGrid2D in the poses' frame).
// - Each scan is placed at the robot pose at the scan's own stamp, looked up in a PoseBuffer
//   (strata/pose_buffer.h): the exact pose when one carries that stamp (SLAM emits one per scan),
//   else interpolated between the poses around it. A scan newer than every pose is held until a
//   pose at or after its stamp arrives (whichever of the two messages comes first), and held scans
//   are inserted in arrival order. A scan older than every pose held is skipped and counted
//   ("scans_too_old"); scans still held at finish() have no pose after them and are dropped and
//   counted ("scans_without_pose"). Poses older than the newest are ignored and counted
//   ("poses_out_of_order"). Poses more than 10 s older than the last inserted scan are dropped,
//   so a run's memory does not grow with its length, while scans whose stamps jitter backwards
//   (Intel: up to 0.6 s) still find theirs.
// - The laser sits at param `laser_pose` [x, y, theta] in base_link; the sensor origin of a scan is
//   pose * laser_pose. Beams are inserted by insertScan() (laser_scan_inserter_2d.h): hits l_occ,
//   cells along the beam l_free, each cell updated once per scan with hits winning, invalid beams
//   ignored, max-range misses clearing up to `max_free_range` and marking nothing occupied.
//   Its default, 5 m, is short on purpose: on MIT CSAIL (about 12 no-return beams per scan)
//   clearing 30 m along no-returns wipes out walls seen through doors and glass.
// - Params (schemas/map.grid2d.json): resolution, l_occ, l_free, l_min, l_max, max_free_range,
//   laser_pose, publish_every. configure() rejects what the schema cannot express (l_min >=
//   l_max ...) with an InputError naming the param.
// - `map` is emitted by finish() (stamped with the last inserted scan, cropped to the observed
//   cells, kUnknown for cells inside that were never observed), and also after every
//   `publish_every` inserted scans when that is > 0. With no scan inserted, nothing is emitted
//   and a warning says why.
// - Input `trajectory` (Trajectory2D, optional; a loop-closing back end's, slam.pose_graph):
//   when wired, every inserted scan is kept with its pose, and each time the map is emitted
//   (publish_every, finish()) after a newer trajectory arrived, the grid is rebuilt from scratch
//   with every kept scan at its pose in the newest trajectory (node i is the back end's i-th
//   scan: nodes and kept scans are joined in order, by stamp, skipping what only one side has);
//   scans newer than that trajectory stay at their `pose`. Counter "rebuilds". The back end
//   sends its final trajectory from its finish(), which runs before this stage's (finish() is
//   in topological order), so the map of a run is drawn from the final poses. With
//   `trajectory` wired and publish_every 0 (no map before the end), scans are only kept, and
//   drawn once, at finish(): each scan goes into the grid once, not live and again on the
//   redraw (the beam counters are then the final drawing's).
// - Counters: scans_inserted, scans_too_old, scans_without_pose, poses_out_of_order,
//   beams_invalid, beams_max_range, rebuilds.
#pragma once

#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "log_odds_grid_2d.h"
#include "strata/messages.h"
#include "strata/pose_sync.h"
#include "strata/stage.h"

namespace strata::mapping {

class Grid2DMapper : public Stage {
 public:
  static constexpr Port<msg::LaserScan> kScan{"scan"};
  static constexpr Port<msg::Pose2D> kPose{"pose"};
  static constexpr Port<msg::Trajectory2D> kTrajectory{"trajectory"};
  static constexpr Port<msg::OccupancyGrid2D> kMap{"map"};
  static StageSpec spec();

  void configure(StageContext& ctx) override;
  void process(const Input& input) override;
  void finish() override;

  // The grid so far (null before configure()), for tests.
  const LogOddsGrid2D* grid() const { return grid_.get(); }
  // The resolved params (for tests).
  const Pose2d& laserPose() const { return laser_pose_; }
  double maxFreeRange() const { return max_free_range_; }
  int publishEvery() const { return publish_every_; }

 private:
  // Inserts every held scan whose pose is known now.
  void drain();
  void insert(const msg::LaserScan& scan, const Pose2d& robot);
  void publish();
  // Redraws the grid from the kept scans at the newest trajectory's poses.
  void rebuild();

  StageContext* ctx_ = nullptr;
  InputPort<msg::LaserScan> scan_in_;
  InputPort<msg::Pose2D> pose_in_;
  InputPort<msg::Trajectory2D> trajectory_in_;
  OutputPort<msg::OccupancyGrid2D> map_out_;

  std::unique_ptr<LogOddsGrid2D> grid_;
  Pose2d laser_pose_;
  double max_free_range_ = 0.0;
  int publish_every_ = 0;

  std::optional<PoseSync<msg::LaserScan>> sync_;
  std::int64_t inserted_ = 0;
  Time last_stamp_ = 0;

  // With `trajectory` wired: every inserted scan with the pose it was inserted at.
  struct Kept {
    msg::LaserScan scan;
    Pose2d robot;
  };
  std::vector<Kept> kept_;
  Ptr<msg::Trajectory2D> trajectory_;
  std::uint64_t drawn_revision_ = 0;
  bool deferred_ = false;
  bool drawn_ = false;  // trajectory wired, publish_every 0: scans drawn once, at the end
  Counter* rebuilds_ = nullptr;

  Counter* scans_inserted_ = nullptr;
  Counter* beams_invalid_ = nullptr;
  Counter* beams_max_range_ = nullptr;
};

}  // namespace strata::mapping
