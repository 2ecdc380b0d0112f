#include "trajectory_writer.h"

#include <spdlog/spdlog.h>

#include <system_error>

#include "strata/formats/atomic_file.h"
#include "strata/formats/tum.h"
#include "strata_io_schemas.h"

namespace strata::io {

StageSpec TrajectoryWriter::spec() {
  StageSpec s;
  s.type = "io.trajectory_writer";
  s.summary = "Writes a pose or odometry stream as a TUM trajectory (t x y z qx qy qz qw)";
  s.inputs = {
      portSpec(kPose, false, "poses to write (wire one of pose, odom, trajectory)"),
      portSpec(kOdom, false, "odometry to write"),
      portSpec(kTrajectory, false, "whole trajectories: the newest is written"),
  };
  s.params_schema = strata_schemas::io_trajectory_writer;
  return s;
}

void TrajectoryWriter::configure(StageContext& ctx) {
  ctx_ = &ctx;
  pose_in_ = ctx.input(kPose);
  odom_in_ = ctx.input(kOdom);
  trajectory_in_ = ctx.input(kTrajectory);
  const int wired = int{pose_in_.connected()} + int{odom_in_.connected()} +
                    int{trajectory_in_.connected()};
  if (wired != 1) {
    throw InputError(std::string(ctx.type()) + " needs exactly one of its inputs 'pose', " +
                     "'odom' and 'trajectory' wired; " +
                     (wired == 0 ? std::string("none is") : std::to_string(wired) + " are"));
  }
  path_ = ctx.outputPath(ctx.params().get<std::string>("path"));
  const std::filesystem::path dir = path_.parent_path();
  if (!dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) {
      throw InputError("param 'path': cannot create directory '" + dir.string() + "' for '" +
                       path_.string() + "': " + ec.message());
    }
  }
  if (std::filesystem::is_directory(path_)) {
    throw InputError("param 'path': '" + path_.string() + "' is a directory");
  }
}

void TrajectoryWriter::process(const Input& input) {
  if (const Ptr<msg::Pose2D> p = input.get(pose_in_)) {
    poses_.emplace_back(p->header.stamp, p->pose);
  } else if (const Ptr<msg::Odometry> o = input.get(odom_in_)) {
    poses_.emplace_back(o->header.stamp, o->pose);
  } else if (Ptr<msg::Trajectory2D> t = input.get(trajectory_in_)) {
    if (!trajectory_ || t->revision >= trajectory_->revision) trajectory_ = std::move(t);
  }
}

std::string TrajectoryWriter::render(const std::vector<std::pair<Time, Pose2d>>& poses,
                                     bool partial) {
  std::string out;
  out.reserve(poses.size() * 96 + 32);
  if (partial) out += "# partial: run ended early\n";
  for (const auto& [stamp, pose] : poses) {
    out += formats::formatTumLine(stamp, pose);
    out += '\n';
  }
  return out;
}

void TrajectoryWriter::finish() {
  if (ctx_ == nullptr) return;
  const bool partial = ctx_->partial();
  if (trajectory_) {
    poses_.clear();
    for (const auto& n : trajectory_->nodes) poses_.emplace_back(n.stamp, n.pose);
  }
  formats::writeFileAtomically(path_, render(poses_, partial));
  ctx_->counter("poses").add(static_cast<std::int64_t>(poses_.size()));
  ctx_->log().info("wrote {} poses to {}{}", poses_.size(), path_.string(),
                   partial ? " (partial)" : "");
}

}  // namespace strata::io
