#include "stereo_grid2d_mapper.h"

#include <spdlog/spdlog.h>

#include <cstdlib>
#include <stdexcept>
#include <utility>
#include <vector>

#include "grid_params.h"
#include "strata_mapping_schemas.h"

namespace strata::mapping {
namespace {

// How far behind the last inserted frame poses are kept (as map.grid2d).
constexpr Time kPoseHistory = 10 * kNanosPerSecond;

}  // namespace

StageSpec StereoGrid2DMapper::spec() {
  StageSpec s;
  s.type = "map.stereo_grid2d";
  s.summary =
      "Stereo occupancy grid in the laser plane: error model eq. (8), per-beam laser filter, "
      "eq. (2) on the band of each point";
  s.inputs = {
      portSpec(kDepth, true, "filtered depth images (NaN = no depth)"),
      portSpec(kScan, true,
               "laser scans; the one nearest to each frame's stamp filters its points"),
      portSpec(kPose, true, "robot pose in the map frame; interpolated at each frame's stamp"),
      portSpec(kTrajectory, false,
               "optional: a back end's whole trajectory; the map is redrawn from the newest"),
  };
  s.outputs = {
      portSpec(kMap,
               "occupancy probability per cell, -1 where unknown; at finish (and every "
               "publish_every frames)"),
  };
  s.params_schema = strata_schemas::map_stereo_grid2d;
  return s;
}

void StereoGrid2DMapper::configure(StageContext& ctx) {
  ctx_ = &ctx;
  depth_in_ = ctx.input(kDepth);
  scan_in_ = ctx.input(kScan);
  pose_in_ = ctx.input(kPose);
  trajectory_in_ = ctx.input(kTrajectory);
  keep_ = trajectory_in_.connected();
  map_out_ = ctx.output(kMap);
  const Params& p = ctx.params();

  grid_ = makeGridFromParams(p, "map.stereo_grid2d");

  stereoParamsFrom(p, &model_, &filter_);
  clear_free_ = p.get<bool>("clear_free");
  free_min_range_ = p.get<double>("free_min_range");

  laser_pose_ = laserPoseFromParams(p);
  scans_.configure(p);
  publish_every_ = p.get<int>("publish_every");

  sync_.emplace(ctx, "frames", kPoseHistory);
  frames_inserted_ = &ctx.counter("frames_inserted");
  frames_without_scan_ = &ctx.counter("frames_without_scan");
  frames_bad_image_ = &ctx.counter("frames_bad_image");
  points_projected_ = &ctx.counter("points_projected");
  points_beyond_laser_ = &ctx.counter("points_beyond_laser");
  points_quantile_ = &ctx.counter("points_quantile");
  points_laser_explained_ = &ctx.counter("points_laser_explained");
  cells_occupied_ = &ctx.counter("cells_occupied");
  rebuilds_ = &ctx.counter("rebuilds");
}

void StereoGrid2DMapper::process(const Input& input) {
  if (const Ptr<msg::Pose2D> pose = input.get(pose_in_)) {
    if (sync_->addPose(*pose)) drain();
  } else if (const Ptr<msg::LaserScan> scan = input.get(scan_in_)) {
    if (keep_) scan_ptrs_.add(scan, scans_.history());
    scans_.add(scan);
    drain();
  } else if (const Ptr<msg::DepthImage> depth = input.get(depth_in_)) {
    if (!usableDepthFrame(*depth, ctx_->log(), *frames_bad_image_)) return;
    if (keep_) placed_.push(depth);
    sync_->push(depth);
    drain();
  } else if (Ptr<msg::Trajectory2D> t = input.get(trajectory_in_)) {
    redraw_.offer(std::move(t));
  }
}

void StereoGrid2DMapper::drain() {
  // The nearest scan is known once one at or after the frame's stamp has arrived (or the inputs
  // have ended): until then a later, nearer scan may still come.
  sync_->drain([this](const msg::DepthImage& depth, const Pose2d& robot) { insert(depth, robot); },
               [this](const msg::DepthImage& depth) {
                 return scans_.covers(depth.header.stamp);
               });
}

StereoGrid2DMapper::FrameStats StereoGrid2DMapper::draw(const msg::DepthImage& depth,
                                                        const msg::LaserScan& scan,
                                                        const Pose2d& laser_in_map) {
  FrameStats s;
  const std::vector<StereoPoint> points = projectDepth(depth, model_);
  s.points = points.size();
  const std::vector<StereoPoint> kept = filterByLaserBeams(points, scan, filter_, &s.filter);
  s.insert = insertStereoPoints(kept, laser_in_map, model_.bound_sigmas, clear_free_, grid_.get(),
                                free_min_range_);
  return s;
}

void StereoGrid2DMapper::insert(const msg::DepthImage& depth, const Pose2d& robot) {
  // The frame's Ptr (releasing those sync_ dropped before it), also when it is skipped.
  Ptr<msg::DepthImage> held = keep_ ? placed_.take(depth) : nullptr;
  const msg::LaserScan* scan = scans_.nearest(depth.header.stamp);
  if (scan == nullptr) {
    if (frames_without_scan_->value() == 0) {
      ctx_->log().warn("depth frame at {:.6f} s has no scan within {:.3f} s: skipped",
                       toSeconds(depth.header.stamp), toSeconds(scans_.maxDt()));
    }
    frames_without_scan_->add();
    return;
  }
  const FrameStats s = draw(depth, *scan, robot * laser_pose_);
  points_projected_->add(static_cast<std::int64_t>(s.points));
  points_beyond_laser_->add(static_cast<std::int64_t>(s.filter.beyond_laser));
  points_quantile_->add(static_cast<std::int64_t>(s.filter.quantile));
  points_laser_explained_->add(static_cast<std::int64_t>(s.filter.laser_explained));
  cells_occupied_->add(static_cast<std::int64_t>(s.insert.occupied_cells));
  frames_inserted_->add();
  frame_poses_.push_back(robot);
  if (keep_) kept_.push_back({std::move(held), scan_ptrs_.ptrOf(*scan), robot});
  ++inserted_;
  last_stamp_ = depth.header.stamp;
  if (publish_every_ > 0 && inserted_ % publish_every_ == 0) publish();
}

void StereoGrid2DMapper::rebuild() {
  const TrajectoryPoses poses = redraw_.take();
  grid_ = makeGridFromParams(ctx_->params(), "map.stereo_grid2d");
  for (const Kept& k : kept_) {
    draw(*k.depth, *k.scan, poses.at(k.depth->header.stamp, k.robot) * laser_pose_);
  }
  rebuilds_->add();
}

void StereoGrid2DMapper::publish() {
  if (redraw_.due()) rebuild();
  std::shared_ptr<msg::OccupancyGrid2D> m = grid_->toMessage();
  m->header.stamp = last_stamp_;
  m->header.frame_id = sync_->mapFrame();
  map_out_.emit(std::move(m));
}

void StereoGrid2DMapper::finish() {
  if (ctx_ == nullptr) return;
  // Frames that have their pose but wait for a later scan take the nearest one held.
  sync_->finish([this](const msg::DepthImage& depth, const Pose2d& robot) { insert(depth, robot); });
  placed_.clear();  // the frames sync_ could not place
  if (inserted_ == 0) {
    ctx_->log().warn("no depth frame was inserted (no pose or scan covers any frame): no map");
    return;
  }
  publish();
  ctx_->log().info(
      "stereo map from {} frames: {} points, {} behind the laser, {} explained by it, {} outside "
      "the beam quantiles",
      inserted_, points_projected_->value(), points_beyond_laser_->value(),
      points_laser_explained_->value(), points_quantile_->value());
}

}  // namespace strata::mapping
