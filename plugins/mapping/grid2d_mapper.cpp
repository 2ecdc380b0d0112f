#include "grid2d_mapper.h"

#include <spdlog/spdlog.h>

#include <stdexcept>
#include <utility>
#include <vector>

#include "grid_params.h"
#include "laser_scan_inserter_2d.h"
#include "strata_mapping_schemas.h"

namespace strata::mapping {
namespace {

// How far behind the last inserted scan poses are kept (see the header).
constexpr Time kPoseHistory = 10 * kNanosPerSecond;

}  // namespace

StageSpec Grid2DMapper::spec() {
  StageSpec s;
  s.type = "map.grid2d";
  s.summary = "Log-odds occupancy grid from laser scans at the robot's pose (paper eq. (2)-(3))";
  s.inputs = {
      portSpec(kScan, true, "scans to insert"),
      portSpec(kPose, true, "robot pose in the map frame; interpolated at each scan's stamp"),
      portSpec(kTrajectory, false,
               "optional: a back end's whole trajectory; the map is redrawn from the newest"),
  };
  s.outputs = {
      portSpec(kMap,
               "occupancy probability per cell, -1 where unknown; at finish (and every "
               "publish_every scans)"),
  };
  s.params_schema = strata_schemas::map_grid2d;
  return s;
}

void Grid2DMapper::configure(StageContext& ctx) {
  ctx_ = &ctx;
  scan_in_ = ctx.input(kScan);
  pose_in_ = ctx.input(kPose);
  trajectory_in_ = ctx.input(kTrajectory);
  map_out_ = ctx.output(kMap);
  const Params& p = ctx.params();

  grid_ = makeGridFromParams(p, "map.grid2d");

  laser_pose_ = laserPoseFromParams(p);
  max_free_range_ = p.get<double>("max_free_range");
  publish_every_ = p.get<int>("publish_every");
  deferred_ = trajectory_in_.connected() && publish_every_ == 0;

  sync_.emplace(ctx, "scans", kPoseHistory);
  scans_inserted_ = &ctx.counter("scans_inserted");
  beams_invalid_ = &ctx.counter("beams_invalid");
  beams_max_range_ = &ctx.counter("beams_max_range");
  rebuilds_ = &ctx.counter("rebuilds");
}

void Grid2DMapper::process(const Input& input) {
  if (const Ptr<msg::Pose2D> pose = input.get(pose_in_)) {
    if (sync_->addPose(*pose)) drain();
  } else if (const Ptr<msg::LaserScan> scan = input.get(scan_in_)) {
    sync_->push(scan);
    drain();
  } else if (Ptr<msg::Trajectory2D> t = input.get(trajectory_in_)) {
    if (!trajectory_ || t->revision >= trajectory_->revision) trajectory_ = std::move(t);
  }
}

void Grid2DMapper::drain() {
  sync_->drain([this](const msg::LaserScan& scan, const Pose2d& robot) { insert(scan, robot); });
}

void Grid2DMapper::insert(const msg::LaserScan& scan, const Pose2d& robot) {
  if (!deferred_) {
    const ScanInsertStats stats =
        insertScan(scan, robot * laser_pose_, max_free_range_, grid_.get());
    beams_invalid_->add(static_cast<std::int64_t>(stats.invalid));
    beams_max_range_->add(static_cast<std::int64_t>(stats.max_range));
  }
  scans_inserted_->add();
  if (trajectory_in_.connected()) kept_.push_back({scan, robot});
  ++inserted_;
  last_stamp_ = scan.header.stamp;
  if (publish_every_ > 0 && inserted_ % publish_every_ == 0) publish();
}

void Grid2DMapper::rebuild() {
  grid_ = makeGridFromParams(ctx_->params(), "map.grid2d");
  static const std::vector<msg::Trajectory2D::Node> kNone;
  const std::vector<msg::Trajectory2D::Node>& nodes = trajectory_ ? trajectory_->nodes : kNone;
  // Join kept scans and nodes in order by stamp; a scan the back end never placed (or a node
  // whose scan this stage never inserted) is passed over, looking a few entries ahead.
  constexpr std::size_t kLookahead = 16;
  std::size_t j = 0;
  for (std::size_t i = 0; i < kept_.size(); ++i) {
    const Time stamp = kept_[i].scan.header.stamp;
    std::size_t found = nodes.size();
    for (std::size_t k = j; k < nodes.size() && k < j + kLookahead; ++k) {
      if (nodes[k].stamp == stamp) {
        found = k;
        break;
      }
    }
    Pose2d robot = kept_[i].robot;
    if (found < nodes.size()) {
      robot = nodes[found].pose;
      j = found + 1;
    }
    const ScanInsertStats stats =
        insertScan(kept_[i].scan, robot * laser_pose_, max_free_range_, grid_.get());
    if (deferred_) {
      beams_invalid_->add(static_cast<std::int64_t>(stats.invalid));
      beams_max_range_->add(static_cast<std::int64_t>(stats.max_range));
    }
  }
  drawn_revision_ = trajectory_ ? trajectory_->revision : 0;
  rebuilds_->add();
}

void Grid2DMapper::publish() {
  if ((trajectory_ && trajectory_->revision != drawn_revision_) || (deferred_ && !drawn_)) {
    rebuild();
  }
  drawn_ = true;
  std::shared_ptr<msg::OccupancyGrid2D> m = grid_->toMessage();
  m->header.stamp = last_stamp_;
  m->header.frame_id = sync_->mapFrame();
  map_out_.emit(std::move(m));
}

void Grid2DMapper::finish() {
  if (ctx_ == nullptr) return;
  sync_->finish([this](const msg::LaserScan& scan, const Pose2d& robot) { insert(scan, robot); });
  if (inserted_ == 0) {
    ctx_->log().warn("no scan was inserted (no pose covers any scan's stamp): no map emitted");
    return;
  }
  publish();
  const CellIndex lo = grid_->knownMin(), hi = grid_->knownMax();
  ctx_->log().info("map of {} x {} cells ({:.2f} x {:.2f} m) from {} scans", hi.x - lo.x + 1,
                   hi.y - lo.y + 1, (hi.x - lo.x + 1) * grid_->resolution(),
                   (hi.y - lo.y + 1) * grid_->resolution(), inserted_);
}

}  // namespace strata::mapping
