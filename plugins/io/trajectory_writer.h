// io.trajectory_writer: records a pose stream and writes it as a TUM trajectory file.
//
// Contract
// - Inputs `pose` (Pose2D), `odom` (Odometry) and `trajectory` (Trajectory2D) are all
//   optional, but exactly one must be wired: configure() throws InputError otherwise.
// - `trajectory`: a back end (slam.pose_graph) sends the whole trajectory again whenever it
//   changed; the newest one received is what is written (its nodes, in their order).
// - Param `path` (required) goes through ctx.outputPath(); configure() creates its parent
//   directories so that an unusable output location fails before anything runs (InputError).
// - Poses are kept in arrival order (the runtime's order; nothing is sorted or dropped) and
//   written by finish(), once, atomically (temporary file + rename; formats::AtomicFile), one
//   TUM line per pose (strata/formats/tum.h: formatTumLine). If the run ended early
//   (ctx.partial()), the first line is the comment "# partial: run ended early", and the poses
//   received so far follow.
// - Counter "poses": the number of poses written.
#pragma once

#include <filesystem>
#include <utility>
#include <vector>

#include "strata/messages.h"
#include "strata/stage.h"

namespace strata::io {

class TrajectoryWriter : public Stage {
 public:
  static constexpr Port<msg::Pose2D> kPose{"pose"};
  static constexpr Port<msg::Odometry> kOdom{"odom"};
  static constexpr Port<msg::Trajectory2D> kTrajectory{"trajectory"};

  static StageSpec spec();

  void configure(StageContext& ctx) override;
  void process(const Input& input) override;
  void finish() override;

  // The file contents for these poses (exposed for tests).
  static std::string render(const std::vector<std::pair<Time, Pose2d>>& poses, bool partial);

 private:
  StageContext* ctx_ = nullptr;
  InputPort<msg::Pose2D> pose_in_;
  InputPort<msg::Odometry> odom_in_;
  InputPort<msg::Trajectory2D> trajectory_in_;
  Ptr<msg::Trajectory2D> trajectory_;
  std::filesystem::path path_;
  std::vector<std::pair<Time, Pose2d>> poses_;
};

}  // namespace strata::io
