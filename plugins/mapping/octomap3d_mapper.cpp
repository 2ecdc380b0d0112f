#include "octomap3d_mapper.h"

#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <utility>
#include <vector>

#include "grid_params.h"
#include "strata/error.h"
#include "strata_mapping_schemas.h"

namespace strata::mapping {
namespace {

constexpr Time kPoseHistory = 10 * kNanosPerSecond;

octomap::point3d toWorld(const Pose2d& laser_in_map, double laser_height,
                         const Eigen::Vector3d& p) {
  const Eigen::Vector2d xy = laser_in_map * Eigen::Vector2d(p.head<2>());
  return octomap::point3d(static_cast<float>(xy.x()), static_cast<float>(xy.y()),
                          static_cast<float>(p.z() + laser_height));
}

// A cloud's finite points as stereo points in the laser frame (`to_laser`: the cloud's frame
// there); its NaN and infinite points are counted in `not_finite`.
std::vector<StereoPoint> cloudPoints(const msg::PointCloud& cloud,
                                     const Eigen::Isometry3d& to_laser, const StereoModel& model,
                                     double focal, double baseline, std::int64_t* not_finite) {
  const Eigen::Vector3d origin = to_laser * cloud.sensor_origin.cast<double>();
  std::vector<StereoPoint> points;
  points.reserve(cloud.points.size());
  for (const Eigen::Vector3f& q : cloud.points) {
    if (!q.allFinite()) {
      ++*not_finite;
      continue;
    }
    StereoPoint p;
    p.point3 = to_laser * q.cast<double>();
    p.origin3 = origin;
    p.xy = p.point3.head<2>();
    p.origin = origin.head<2>();
    const double range = (p.point3 - origin).norm();
    if (!(range > 0.0)) continue;
    if (model.max_depth > 0.0 && range > model.max_depth) continue;
    // A cloud has no optical axis: its range stands for the depth (a little larger, so the
    // band is a little wider than eq. (8)'s).
    p.depth = range;
    p.sigma = focal > 0.0 && baseline > 0.0
                  ? depthSigma(range, model.disparity_sigma, focal, baseline)
                  : 0.0;
    p.sigma_plane = p.sigma * (p.xy - p.origin).norm() / range;
    points.push_back(p);
  }
  return points;
}

}  // namespace

StageSpec Octomap3DMapper::spec() {
  StageSpec s;
  s.type = "map.octomap3d";
  s.summary =
      "3D occupancy octree (OctoMap) from laser scans and stereo depth, with the stereo grid's "
      "sensor model (eq. (8) band, per-beam laser filter)";
  s.inputs = {
      portSpec(kScan, true,
               "laser scans: rays in the laser plane; the one nearest to each frame filters its "
               "points"),
      portSpec(kPose, true,
               "robot pose in the map frame; interpolated at each scan's, frame's and cloud's "
               "stamp"),
      portSpec(kDepth, false, "depth images (NaN = no depth)"),
      portSpec(kCloud, false,
               "camera points with their sensor_origin, in the laser frame or a frame placed by "
               "tf"),
      portSpec(kTf, false,
               "static poses of cloud frames in the laser frame (header.frame_id = laser_frame)"),
      portSpec(kTrajectory, false,
               "optional: a back end's whole trajectory; the tree is redrawn from the newest"),
  };
  s.outputs = {
      portSpec(kOctree,
               "the OcTree, z up from the floor; at finish (and every publish_every stereo "
               "inserts)"),
  };
  s.params_schema = strata_schemas::map_octomap3d;
  s.check_params = &checkOctomap3DParams;
  return s;
}

// Called with the schema-valid params, every default filled (StageSpec::check_params).
StageSpec::ParamProblems checkOctomap3DParams(const nlohmann::json& p) {
  StageSpec::ParamProblems problems;
  const double cmin = p.at("clamping_thres_min").get<double>();
  const double cmax = p.at("clamping_thres_max").get<double>();
  const double occ = p.at("occupancy_thres").get<double>();
  if (!(cmin < occ)) problems.push_back({"clamping_thres_min", "must be below occupancy_thres"});
  if (!(occ < cmax)) problems.push_back({"clamping_thres_max", "must be above occupancy_thres"});
  const auto q = p.at("beam_quantiles").get<std::vector<double>>();
  if (q.size() == 2 && !(q[0] < q[1])) {
    problems.push_back({"beam_quantiles", "must be [lo, hi] with lo < hi"});
  }
  if (!(p.at("scan_history").get<double>() >= p.at("max_scan_dt").get<double>())) {
    problems.push_back({"scan_history", "must be at least max_scan_dt"});
  }
  return problems;
}

void Octomap3DMapper::configure(StageContext& ctx) {
  ctx_ = &ctx;
  scan_in_ = ctx.input(kScan);
  pose_in_ = ctx.input(kPose);
  depth_in_ = ctx.input(kDepth);
  cloud_in_ = ctx.input(kCloud);
  tf_in_ = ctx.input(kTf);
  trajectory_in_ = ctx.input(kTrajectory);
  keep_ = trajectory_in_.connected();
  octree_out_ = ctx.output(kOctree);
  const Params& p = ctx.params();

  resolution_ = p.get<double>("resolution");
  if (!(resolution_ > 0.0)) throw InputError("param 'resolution' must be positive");
  prob_hit_ = p.get<double>("prob_hit");
  prob_miss_ = p.get<double>("prob_miss");
  clamping_min_ = p.get<double>("clamping_thres_min");
  clamping_max_ = p.get<double>("clamping_thres_max");
  occupancy_thres_ = p.get<double>("occupancy_thres");
  if (!(prob_hit_ > 0.5)) {
    throw InputError("param 'prob_hit' must be above 0.5 (a hit is evidence)");
  }
  if (!(prob_miss_ < 0.5)) {
    throw InputError("param 'prob_miss' must be below 0.5 (a miss is evidence)");
  }
  if (!(clamping_min_ < occupancy_thres_ && occupancy_thres_ < clamping_max_)) {
    throw InputError(
        "params 'clamping_thres_min' < 'occupancy_thres' < 'clamping_thres_max' must hold");
  }
  tree_ = newTree();

  stereoParamsFrom(p, &stereo_.model, &stereo_.filter);
  stereo_.paper_band = p.get<std::string>("stereo_band") == "paper";
  stereo_.floor_clearance = p.get<double>("floor_clearance");
  stereo_.max_range = p.get<double>("max_range");
  stereo_.max_hit_sigma = p.get<double>("max_hit_sigma");
  laser_max_range_ = p.get<double>("laser_max_range");
  stereo_.laser_height = p.get<double>("laser_height");
  laser_height_known_ = stereo_.laser_height >= 0.0;
  if (!laser_height_known_ && !depth_in_.connected()) {
    throw InputError(
        "param 'laser_height' must be set (metres above the floor) when input 'depth' is not "
        "wired: only depth frames carry it in their calibration");
  }
  laser_pose_ = laserPoseFromParams(p);
  laser_frame_ = p.get<std::string>("laser_frame");
  cloud_focal_ = p.get<double>("cloud_focal");
  cloud_baseline_ = p.get<double>("cloud_baseline");
  if (cloud_in_.connected() && stereo_.paper_band &&
      !(cloud_focal_ > 0.0 && cloud_baseline_ > 0.0)) {
    throw InputError(
        "params 'cloud_focal' and 'cloud_baseline' must be positive for input 'cloud' with "
        "stereo_band 'paper' (eq. (8) needs the stereo pair's focal length and baseline)");
  }
  scans_.configure(p);
  publish_every_ = p.get<int>("publish_every");

  scan_sync_.emplace(ctx, "scans", kPoseHistory);
  depth_sync_.emplace(ctx, "frames", kPoseHistory);
  cloud_sync_.emplace(ctx, "clouds", kPoseHistory);
  scans_inserted_ = &ctx.counter("scans_inserted");
  frames_inserted_ = &ctx.counter("frames_inserted");
  clouds_inserted_ = &ctx.counter("clouds_inserted");
  frames_bad_image_ = &ctx.counter("frames_bad_image");
  frames_without_scan_ = &ctx.counter("frames_without_scan");
  clouds_unknown_frame_ = &ctx.counter("clouds_unknown_frame");
  points_not_finite_ = &ctx.counter("points_not_finite");
  points_projected_ = &ctx.counter("points_projected");
  points_floor_ = &ctx.counter("points_floor");
  points_beyond_laser_ = &ctx.counter("points_beyond_laser");
  points_quantile_ = &ctx.counter("points_quantile");
  points_laser_explained_ = &ctx.counter("points_laser_explained");
  voxel_updates_free_ = &ctx.counter("voxel_updates_free");
  voxel_updates_occupied_ = &ctx.counter("voxel_updates_occupied");
  rebuilds_ = &ctx.counter("rebuilds");
}

std::unique_ptr<octomap::OcTree> Octomap3DMapper::newTree() const {
  auto tree = std::make_unique<octomap::OcTree>(resolution_);
  tree->setProbHit(prob_hit_);
  tree->setProbMiss(prob_miss_);
  tree->setClampingThresMin(clamping_min_);
  tree->setClampingThresMax(clamping_max_);
  tree->setOccupancyThres(occupancy_thres_);
  return tree;
}

void Octomap3DMapper::process(const Input& input) {
  if (const Ptr<msg::Pose2D> pose = input.get(pose_in_)) {
    const bool ok = scan_sync_->addPose(*pose);
    depth_sync_->addPose(*pose, false);
    cloud_sync_->addPose(*pose, false);
    if (ok) drainAll();
  } else if (const Ptr<msg::LaserScan> scan = input.get(scan_in_)) {
    if (keep_) {
      scan_ptrs_.add(scan, scans_.history());
      placed_scans_.push(scan);
    }
    scans_.add(scan);
    scan_sync_->push(scan);
    drainAll();
  } else if (const Ptr<msg::DepthImage> depth = input.get(depth_in_)) {
    if (!usableDepthFrame(*depth, ctx_->log(), *frames_bad_image_)) return;
    if (!laser_height_known_) {
      stereo_.laser_height = depth->calibration.laser_height;
      laser_height_known_ = true;
    }
    if (keep_) placed_frames_.push(depth);
    depth_sync_->push(depth);
    drainAll();
  } else if (const Ptr<msg::PointCloud> cloud = input.get(cloud_in_)) {
    if (keep_) placed_clouds_.push(cloud);
    cloud_sync_->push(cloud);
    drainAll();
  } else if (const Ptr<msg::Transform> tf = input.get(tf_in_)) {
    if (tf->header.frame_id == laser_frame_ && !tf->child_frame_id.empty()) {
      frames_[tf->child_frame_id] = tf;
    }
  } else if (Ptr<msg::Trajectory2D> t = input.get(trajectory_in_)) {
    redraw_.offer(std::move(t));
  }
}

void Octomap3DMapper::drainAll() {
  scan_sync_->drain(
      [this](const msg::LaserScan& s, const Pose2d& robot) { insertScan(s, robot); },
      [this](const msg::LaserScan&) { return laser_height_known_; });
  depth_sync_->drain(
      [this](const msg::DepthImage& d, const Pose2d& robot) { insertDepth(d, robot); },
      [this](const msg::DepthImage& d) { return scans_.covers(d.header.stamp); });
  cloud_sync_->drain(
      [this](const msg::PointCloud& c, const Pose2d& robot) { insertCloud(c, robot); },
      [this](const msg::PointCloud& c) { return scans_.covers(c.header.stamp); });
}

FrameUpdateStats Octomap3DMapper::drawScan(const msg::LaserScan& scan, const Pose2d& robot) {
  const Pose2d laser = robot * laser_pose_;
  const octomap::point3d origin(static_cast<float>(laser.x), static_cast<float>(laser.y),
                                static_cast<float>(stereo_.laser_height));
  FrameUpdate update(*tree_, laser_max_range_);
  const double margin = stereo_.model.bound_sigmas * stereo_.filter.laser_range_sigma;
  for (std::size_t i = 0; i < scan.ranges.size(); ++i) {
    if (!scan.valid(i)) continue;
    const double a = laser.theta + scan.angle_min + static_cast<double>(i) * scan.angle_increment;
    const double r = scan.ranges[i];
    const octomap::point3d end(static_cast<float>(laser.x + r * std::cos(a)),
                               static_cast<float>(laser.y + r * std::sin(a)), origin.z());
    update.addRangeRay(origin, end, r, margin);
  }
  return update.apply(tree_.get(), true);
}

void Octomap3DMapper::insertScan(const msg::LaserScan& scan, const Pose2d& robot) {
  const FrameUpdateStats s = drawScan(scan, robot);
  voxel_updates_free_->add(static_cast<std::int64_t>(s.free_voxels));
  voxel_updates_occupied_->add(static_cast<std::int64_t>(s.occupied_voxels));
  scans_inserted_->add();
  ++inserted_;
  last_stamp_ = std::max(last_stamp_, scan.header.stamp);
  if (keep_) kept_.push_back({placed_scans_.take(scan), nullptr, nullptr, robot, Kind::kScan});
}

Octomap3DMapper::StereoStats Octomap3DMapper::insertStereo(const std::vector<StereoPoint>& points,
                                                           const msg::LaserScan& scan,
                                                           const Pose2d& laser_in_map,
                                                           const StereoOptions& o,
                                                           octomap::OcTree* tree) {
  StereoStats stats;
  FrameUpdate update(*tree, o.max_range);
  const double k = o.model.bound_sigmas;
  auto ray = [&](const StereoPoint& p) {
    const octomap::point3d origin = toWorld(laser_in_map, o.laser_height, p.origin3);
    const octomap::point3d end = toWorld(laser_in_map, o.laser_height, p.point3);
    if (!o.paper_band) {
      update.addEndpointRay(origin, end);
      return;
    }
    const double length = (p.point3 - p.origin3).norm();
    // eq. (8)'s depth error along the optical axis, carried along the ray: |p - o| / Z per metre.
    double surface = length;
    double sigma = p.depth > 0.0 ? p.sigma * length / p.depth : 0.0;
    if (std::isfinite(p.band_ceil)) {
      // The laser explains the point: the surface is its return (a planar range from the laser
      // origin; along the planar ray from the camera's projected origin it lies `to_ray`
      // further, and the 3D ray is longer than its projection by length / planar), known to the
      // laser's noise.
      const double planar = (p.xy - p.origin).norm();
      if (planar > 1e-6) {
        const double to_ray = planar - p.xy.norm();
        surface = (p.band_floor + to_ray) * length / planar;
        sigma = o.filter.laser_range_sigma * length / planar;
      }
    }
    // At a depth edge only the space in front of the nearest neighbour's band is known free.
    double free_until = -1.0;
    if (p.near_depth > 0.0 && p.near_depth < p.depth) {
      const double near_sigma = p.sigma * (p.near_depth / p.depth) * (p.near_depth / p.depth);
      free_until = std::max(0.0, (p.near_depth - k * near_sigma) * length / p.depth);
    }
    if (std::isfinite(p.band_ceil)) {  // the laser's surface, to its own noise
      update.addRangeRay(origin, end, surface, k * sigma, free_until);
      return;
    }
    update.addGaussianRay(origin, end, surface, sigma, k, o.max_hit_sigma, free_until);
  };
  std::vector<StereoPoint> above;
  above.reserve(points.size());
  for (const StereoPoint& p : points) {
    if (p.point3.z() + o.laser_height >= o.floor_clearance) {
      above.push_back(p);
      continue;
    }
    // The floor: a point behind the wall the laser measured is a mismatch, and its ray would
    // carve through the wall; the others prove the space above the floor empty.
    ++stats.floor;
    if (beyondLaserReturn(p, scan, k)) {
      ++stats.filter.beyond_laser;
      continue;
    }
    update.addFreeRay(toWorld(laser_in_map, o.laser_height, p.origin3),
                      toWorld(laser_in_map, o.laser_height, p.point3));
  }
  for (const StereoPoint& p : filterByLaserBeams(above, scan, o.filter, &stats.filter)) ray(p);
  stats.update = update.apply(tree, true);
  return stats;
}

const msg::LaserScan* Octomap3DMapper::insertPoints(const std::vector<StereoPoint>& points,
                                                    Time stamp, const Pose2d& robot) {
  const msg::LaserScan* scan = scans_.nearest(stamp);
  if (scan == nullptr) {
    if (frames_without_scan_->value() == 0) {
      ctx_->log().warn("stereo frame at {:.6f} s has no scan within {:.3f} s: skipped",
                       toSeconds(stamp), toSeconds(scans_.maxDt()));
    }
    frames_without_scan_->add();
    return nullptr;
  }
  const StereoStats s = insertStereo(points, *scan, robot * laser_pose_, stereo_, tree_.get());
  points_projected_->add(static_cast<std::int64_t>(points.size()));
  points_floor_->add(static_cast<std::int64_t>(s.floor));
  points_beyond_laser_->add(static_cast<std::int64_t>(s.filter.beyond_laser));
  points_quantile_->add(static_cast<std::int64_t>(s.filter.quantile));
  points_laser_explained_->add(static_cast<std::int64_t>(s.filter.laser_explained));
  voxel_updates_free_->add(static_cast<std::int64_t>(s.update.free_voxels));
  voxel_updates_occupied_->add(static_cast<std::int64_t>(s.update.occupied_voxels));
  ++inserted_;
  ++stereo_inserted_;
  last_stamp_ = std::max(last_stamp_, stamp);
  return scan;
}

void Octomap3DMapper::stereoInserted() {
  if (publish_every_ > 0 && stereo_inserted_ % publish_every_ == 0) publish(true);
}

void Octomap3DMapper::insertDepth(const msg::DepthImage& depth, const Pose2d& robot) {
  // The frame's Ptr (releasing those depth_sync_ dropped before it), also when it is skipped.
  Ptr<msg::DepthImage> held = keep_ ? placed_frames_.take(depth) : nullptr;
  const msg::LaserScan* scan =
      insertPoints(projectDepth(depth, stereo_.model), depth.header.stamp, robot);
  if (scan == nullptr) return;
  frames_inserted_->add();
  if (keep_) {
    kept_.push_back({std::move(held), scan_ptrs_.ptrOf(*scan), nullptr, robot, Kind::kDepth});
  }
  stereoInserted();
}

void Octomap3DMapper::insertCloud(const msg::PointCloud& cloud, const Pose2d& robot) {
  Ptr<msg::PointCloud> held = keep_ ? placed_clouds_.take(cloud) : nullptr;
  Ptr<msg::Transform> tf;  // null: the laser frame
  if (cloud.header.frame_id != laser_frame_) {
    const auto it = frames_.find(cloud.header.frame_id);
    if (it == frames_.end()) {
      if (clouds_unknown_frame_->value() == 0) {
        ctx_->log().warn(
            "cloud at {:.6f} s is in frame '{}', which is neither the laser frame '{}' nor placed "
            "in it by input 'tf': skipped",
            toSeconds(cloud.header.stamp), cloud.header.frame_id, laser_frame_);
      }
      clouds_unknown_frame_->add();
      return;
    }
    tf = it->second;
  }
  std::int64_t not_finite = 0;
  const std::vector<StereoPoint> points =
      cloudPoints(cloud, tf != nullptr ? tf->transform : Eigen::Isometry3d::Identity(),
                  stereo_.model, cloud_focal_, cloud_baseline_, &not_finite);
  if (not_finite > 0) {
    if (points_not_finite_->value() == 0) {
      ctx_->log().warn("cloud at {:.6f} s has {} NaN or infinite points: skipped",
                       toSeconds(cloud.header.stamp), not_finite);
    }
    points_not_finite_->add(not_finite);
  }
  const msg::LaserScan* scan = insertPoints(points, cloud.header.stamp, robot);
  if (scan == nullptr) return;
  clouds_inserted_->add();
  if (keep_) {
    kept_.push_back({std::move(held), scan_ptrs_.ptrOf(*scan), std::move(tf), robot, Kind::kCloud});
  }
  stereoInserted();
}

void Octomap3DMapper::rebuild() {
  const TrajectoryPoses poses = redraw_.take();
  tree_ = newTree();
  for (const Kept& k : kept_) {
    switch (k.kind) {
      case Kind::kScan: {
        const auto& scan = static_cast<const msg::LaserScan&>(*k.message);
        drawScan(scan, poses.at(scan.header.stamp, k.robot));
        break;
      }
      case Kind::kDepth: {
        const auto& depth = static_cast<const msg::DepthImage&>(*k.message);
        const Pose2d robot = poses.at(depth.header.stamp, k.robot);
        insertStereo(projectDepth(depth, stereo_.model), *k.filter_scan, robot * laser_pose_,
                     stereo_, tree_.get());
        break;
      }
      case Kind::kCloud: {
        const auto& cloud = static_cast<const msg::PointCloud&>(*k.message);
        const Pose2d robot = poses.at(cloud.header.stamp, k.robot);
        std::int64_t not_finite = 0;  // counted and warned about at the live insertion
        const std::vector<StereoPoint> points =
            cloudPoints(cloud, k.tf != nullptr ? k.tf->transform : Eigen::Isometry3d::Identity(),
                        stereo_.model, cloud_focal_, cloud_baseline_, &not_finite);
        insertStereo(points, *k.filter_scan, robot * laser_pose_, stereo_, tree_.get());
        break;
      }
    }
  }
  rebuilds_->add();
}

void Octomap3DMapper::publish(bool copy) {
  if (redraw_.due()) rebuild();
  finishLazyUpdates(tree_.get());
  auto m = std::make_shared<msg::OcTree>();
  m->header.stamp = last_stamp_;
  m->header.frame_id = scan_sync_->mapFrame();
  if (copy) {
    m->tree = std::make_shared<const octomap::OcTree>(*tree_);
  } else {
    m->tree = std::shared_ptr<const octomap::OcTree>(std::move(tree_));
  }
  octree_out_.emit(std::move(m));
}

void Octomap3DMapper::finish() {
  if (ctx_ == nullptr) return;
  if (!laser_height_known_) {
    ctx_->log().warn("no depth frame gave the laser's height: scans are inserted at 0 m");
    laser_height_known_ = true;
    stereo_.laser_height = 0.0;
  }
  scan_sync_->finish([this](const msg::LaserScan& s, const Pose2d& r) { insertScan(s, r); });
  depth_sync_->finish([this](const msg::DepthImage& d, const Pose2d& r) { insertDepth(d, r); });
  cloud_sync_->finish([this](const msg::PointCloud& c, const Pose2d& r) { insertCloud(c, r); });
  placed_scans_.clear();  // what the PoseSyncs could not place
  placed_frames_.clear();
  placed_clouds_.clear();
  if (inserted_ == 0) {
    ctx_->log().warn("nothing was inserted (no pose covers any scan, frame or cloud): no octree");
    return;
  }
  if (redraw_.due()) rebuild();  // the summary below describes the tree emitted
  finishLazyUpdates(tree_.get());
  const std::size_t nodes = tree_->size();
  const std::size_t bytes = tree_->memoryUsage();
  double x0, y0, z0, x1, y1, z1;
  tree_->getMetricMin(x0, y0, z0);
  tree_->getMetricMax(x1, y1, z1);
  ctx_->log().info(
      "octree from {} scans, {} frames, {} clouds: {} nodes, {:.1f} kB, {:.2f} x {:.2f} x {:.2f} m",
      scans_inserted_->value(), frames_inserted_->value(), clouds_inserted_->value(), nodes,
      bytes / 1024.0, x1 - x0, y1 - y0, z1 - z0);
  publish(false);
}

}  // namespace strata::mapping
