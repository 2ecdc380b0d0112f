// map.octomap3d: the paper's proposed extension from 2.5D to 3D (Lin et al., JISE 2012, section
// 5): laser scans and stereo depth into one octomap::OcTree, with the same sensor model as the
// 2D stereo grid (stereo_model.h: eq. (8), the per-beam laser filter) and OctoMap's store
// (octree_inserter_3d.h). map.octomap_project turns the tree into the 2D grid that eval.detection,
// map.max_fuse and io.map_writer take.
//
// Contract
// - Inputs: `scan` (LaserScan, required), `pose` (Pose2D, required: base_link in the map frame),
//   `depth` (DepthImage, optional: depth along the optical axis, NaN = none), `cloud`
//   (PointCloud, optional: camera points with their sensor_origin), `tf` (Transform, optional:
//   the pose of a cloud's frame in the laser frame), `trajectory` (Trajectory2D, optional: see
//   below). Output: `octree` (OcTree in the poses' frame; z up from the floor).
// - Poses: every scan, frame and cloud is placed at the robot pose interpolated at its own stamp
//   (strata/pose_sync.h: held until covered; too old or after the last pose: skipped and
//   counted, scans_/frames_/clouds_too_old, _without_pose). The laser sits at `laser_pose`
//   [x, y, theta] in base_link, `laser_height` above the floor (negative: the laser_height of the
//   depth frames' calibration; scans wait for the first frame, and a pipeline without `depth`
//   must set it).
// - Laser scans: each valid beam is a ray in the laser plane from the laser's origin, a precise
//   range (octree_inserter_3d.h, addRangeRay): free up to the return less bound_sigmas x
//   laser_range_sigma, the voxel that far behind the return occupied; rays over
//   `laser_max_range` (> 0) are cut and free only. Invalid and max-range beams add nothing.
// - Stereo (depth frames, and clouds): the points in the laser frame. Those lower than
//   `floor_clearance` above the floor are the floor: their rays carve free space, nothing is
//   occupied (one behind the laser's return is dropped: a mismatch behind a wall). All others,
//   at any height, are filtered with the scan nearest in time (within `max_scan_dt`; none: the
//   frame is skipped, "frames_without_scan") by the per-beam rules of section 3.3 as in 2D
//   (stereo_model.h: behind the return dropped, the points the laser explains, the beam's
//   25-75 % quantiles); in 3D the wall above a laser return is explained by it, like its foot.
//   `stereo_band`: paper (default): each point is a ray from the camera's optical centre, its
//   voxels before |p - o| - k s free, those within +- k s of the point updated by eq. (8)'s
//   Gaussian error as the inverse sensor model (octree_inserter_3d.h: P(surface in the voxel)
//   l_hit + P(surface beyond it) l_miss), s = eq. (8)'s depth error carried along the ray
//   (sigma_Z |p - o| / Z), k = bound_sigmas; a point the laser explains is a precise range at the
//   laser's return, as the laser's own rays. A point whose s exceeds `max_hit_sigma` (default 0.1 m, two
//   voxels; 3.6 m deep for the paper's camera) only frees the voxels before its band. At a depth
//   edge a ray frees only the space in front of the nearest depth of its 3 x 3 neighbourhood (less
//   that depth's band): a downsampled pixel is a square, and its ray may graze the nearer object
//   (a table's edge in front of the wall it measured). endpoint: OctoMap's plain model, free up to the point, its voxel
//   occupied. Rays over `max_range` (> 0) are cut there and only carve free space.
//   Depth frames: pixels deeper than max_depth (> 0) are skipped. A malformed image is skipped
//   and counted ("frames_bad_image", first one warned). Clouds: in the laser frame
//   (`laser_frame`) or in a frame the `tf` input placed in it; any other frame: skipped, counted
//   ("clouds_unknown_frame", first one warned). Their points' eq. (8) uses `cloud_focal` and
//   `cloud_baseline` and the range from the sensor origin as the depth; NaN and infinite points
//   are skipped and counted ("points_not_finite").
// - One update round per scan, frame or cloud: a voxel takes at most one update, occupied over
//   free (OctoMap's insertPointCloud rule).
// - Params with OctoMap's meaning and defaults: resolution (0.1 in OctoMap; 0.05 here, the 2D
//   grids'), prob_hit 0.7, prob_miss 0.4, clamping_thres_min 0.1192, clamping_thres_max 0.971,
//   occupancy_thres 0.5, max_range -1 (none). configure() refuses what a schema cannot say:
//   prob_miss >= 0.5 or prob_hit <= 0.5, clamping bounds out of order, quantiles out of order,
//   a cloud input with stereo_band paper and no cloud_focal /
//   cloud_baseline, no depth input and no laser_height.
// - `octree` is emitted by finish() (and after every `publish_every` stereo inserts, a copy);
//   nothing inserted: nothing emitted, with a warning.
// - Input `trajectory` (Trajectory2D, optional; a loop-closing back end's, e.g. slam.pose_graph):
//   when wired, every inserted scan, frame and cloud is kept, and each time the octree is
//   emitted (publish_every, finish()) after a trajectory of a higher revision arrived than the
//   one last drawn (older or repeated revisions are ignored), the tree is rebuilt from scratch:
//   everything kept inserted again in insertion order, a frame or cloud with the same scan for
//   its beam filter and a cloud with the same tf as at its insertion, at its corrected pose, the
//   newest trajectory interpolated at the message's stamp (trajectory_redraw.h; nodes not after
//   the previous one are skipped). A message outside the trajectory's stamps keeps the pose it
//   was inserted at. Counter "rebuilds". The back end sends its final trajectory from its
//   finish(), which runs before this stage's, so the tree of a run is drawn from the final
//   poses. The per-message counters (inserted, points_*, voxel_updates_*) count the live
//   insertion only; a rebuild adds to none of them and warns about nothing.
// - Memory: not wired, nothing is kept. Wired, per inserted scan, frame or cloud: the shared Ptr
//   of the message, for a frame or cloud also the Ptr of the scan of its beam filter, for a cloud
//   in a tf-placed frame the Ptr of that Transform message, and the live pose (80 bytes of
//   bookkeeping each). The messages themselves (depth buffers, clouds' points, scans' ranges)
//   thus stay alive for the run, shared, never copied. The trajectory held is the newest only.
// - Counters: scans_inserted, frames_inserted, clouds_inserted, frames_bad_image,
//   frames_without_scan, clouds_unknown_frame, points_not_finite, points_projected, points_floor,
//   points_beyond_laser, points_quantile, points_laser_explained,
//   voxel_updates_free, voxel_updates_occupied, rebuilds, and PoseSync's.
#pragma once

#include <octomap/OcTree.h>

#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "octree_inserter_3d.h"
#include "stereo_model.h"
#include "strata/messages.h"
#include "strata/pose_sync.h"
#include "strata/stage.h"
#include "trajectory_redraw.h"

namespace strata::mapping {

// The params' relations a schema cannot say (clamping bounds around the occupancy threshold,
// beam quantiles in order, scan_history >= max_scan_dt), for StageSpec::check_params.
StageSpec::ParamProblems checkOctomap3DParams(const nlohmann::json& params);

class Octomap3DMapper : public Stage {
 public:
  static constexpr Port<msg::LaserScan> kScan{"scan"};
  static constexpr Port<msg::Pose2D> kPose{"pose"};
  static constexpr Port<msg::DepthImage> kDepth{"depth"};
  static constexpr Port<msg::PointCloud> kCloud{"cloud"};
  static constexpr Port<msg::Transform> kTf{"tf"};
  static constexpr Port<msg::Trajectory2D> kTrajectory{"trajectory"};
  static constexpr Port<msg::OcTree> kOctree{"octree"};
  static StageSpec spec();

  void configure(StageContext& ctx) override;
  void process(const Input& input) override;
  void finish() override;

  const octomap::OcTree* tree() const { return tree_.get(); }

  // The params' values (configure(): schemas/map.octomap3d.json); zero until then.
  struct StereoOptions {
    StereoModel model;
    BeamFilterOptions filter;
    bool paper_band = false;
    double floor_clearance = 0.0;
    double laser_height = 0.0;
    double max_range = 0.0;
    double max_hit_sigma = 0.0;
  };
  // The resolved params (for tests); laser_height stays negative until a depth frame gave it.
  const StereoOptions& stereoOptions() const { return stereo_; }
  const Pose2d& laserPose() const { return laser_pose_; }
  double laserMaxRange() const { return laser_max_range_; }
  const std::string& laserFrame() const { return laser_frame_; }
  double cloudFocal() const { return cloud_focal_; }
  double cloudBaseline() const { return cloud_baseline_; }
  const RecentScans& recentScans() const { return scans_; }
  // The scans, frames and clouds kept for a redraw (for tests; none unless `trajectory` is
  // wired).
  std::size_t keptForRedraw() const { return kept_.size(); }
  int publishEvery() const { return publish_every_; }

  // The laser-frame points of one frame or cloud into the tree at the laser's map pose: the
  // height split, the beam filter with `scan`, the rays (see the contract). Leaves only: call
  // finishLazyUpdates() before reading the tree's inner nodes. Public for the bench.
  struct StereoStats {
    std::size_t floor = 0;
    BeamFilterStats filter;
    FrameUpdateStats update;
  };
  static StereoStats insertStereo(const std::vector<StereoPoint>& points,
                                  const msg::LaserScan& scan, const Pose2d& laser_in_map,
                                  const StereoOptions& options, octomap::OcTree* tree);

 private:
  void drainAll();
  void insertScan(const msg::LaserScan& scan, const Pose2d& robot);
  void insertDepth(const msg::DepthImage& depth, const Pose2d& robot);
  void insertCloud(const msg::PointCloud& cloud, const Pose2d& robot);
  // The stereo points into the tree with the scan nearest to `stamp` (counted); returns that
  // scan, or null when none is near enough (the frame or cloud is skipped).
  const msg::LaserScan* insertPoints(const std::vector<StereoPoint>& points, Time stamp,
                                     const Pose2d& robot);
  // A scan's rays into the tree, no counter touched (the live insertion and rebuild() share it).
  FrameUpdateStats drawScan(const msg::LaserScan& scan, const Pose2d& robot);
  // After a frame or cloud was inserted: the copy every publish_every stereo inserts.
  void stereoInserted();
  std::unique_ptr<octomap::OcTree> newTree() const;
  void publish(bool copy);
  // Redraws the tree from the kept messages at the newest trajectory's poses.
  void rebuild();

  StageContext* ctx_ = nullptr;
  InputPort<msg::LaserScan> scan_in_;
  InputPort<msg::Pose2D> pose_in_;
  InputPort<msg::DepthImage> depth_in_;
  InputPort<msg::PointCloud> cloud_in_;
  InputPort<msg::Transform> tf_in_;
  InputPort<msg::Trajectory2D> trajectory_in_;
  OutputPort<msg::OcTree> octree_out_;

  std::unique_ptr<octomap::OcTree> tree_;
  double resolution_ = 0.0, prob_hit_ = 0.0, prob_miss_ = 0.0;
  double clamping_min_ = 0.0, clamping_max_ = 0.0, occupancy_thres_ = 0.0;
  StereoOptions stereo_;
  bool laser_height_known_ = false;
  Pose2d laser_pose_;
  double laser_max_range_ = 0.0;
  int publish_every_ = 0;
  std::string laser_frame_;
  double cloud_focal_ = 0.0, cloud_baseline_ = 0.0;
  // cloud frame -> the tf that places it in the laser frame (the newest)
  std::map<std::string, Ptr<msg::Transform>> frames_;

  std::optional<PoseSync<msg::LaserScan>> scan_sync_;
  std::optional<PoseSync<msg::DepthImage>> depth_sync_;
  std::optional<PoseSync<msg::PointCloud>> cloud_sync_;
  RecentScans scans_;  // for the beam filter
  std::int64_t stereo_inserted_ = 0;
  std::int64_t inserted_ = 0;
  Time last_stamp_ = 0;

  // With `trajectory` wired (keep_): every inserted message, what it was inserted with, in
  // insertion order.
  enum class Kind : std::uint8_t { kScan, kDepth, kCloud };
  struct Kept {
    MessagePtr message;               // the LaserScan, DepthImage or PointCloud
    Ptr<msg::LaserScan> filter_scan;  // a frame's or cloud's beam filter scan
    Ptr<msg::Transform> tf;           // a cloud's frame in the laser frame; null: the laser frame
    Pose2d robot;                     // the live pose
    Kind kind = Kind::kScan;
  };
  bool keep_ = false;
  std::vector<Kept> kept_;
  PlacedPtrs<msg::LaserScan> placed_scans_;  // the Ptrs of what the PoseSyncs hold
  PlacedPtrs<msg::DepthImage> placed_frames_;
  PlacedPtrs<msg::PointCloud> placed_clouds_;
  RecentScanPtrs scan_ptrs_;  // the Ptrs of the scans scans_ holds
  TrajectoryRedraw redraw_;
  Counter* rebuilds_ = nullptr;

  Counter* scans_inserted_ = nullptr;
  Counter* frames_inserted_ = nullptr;
  Counter* clouds_inserted_ = nullptr;
  Counter* frames_bad_image_ = nullptr;
  Counter* frames_without_scan_ = nullptr;
  Counter* clouds_unknown_frame_ = nullptr;
  Counter* points_not_finite_ = nullptr;
  Counter* points_projected_ = nullptr;
  Counter* points_floor_ = nullptr;
  Counter* points_beyond_laser_ = nullptr;
  Counter* points_quantile_ = nullptr;
  Counter* points_laser_explained_ = nullptr;
  Counter* voxel_updates_free_ = nullptr;
  Counter* voxel_updates_occupied_ = nullptr;
};

}  // namespace strata::mapping
