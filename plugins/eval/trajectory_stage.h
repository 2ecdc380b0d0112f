// eval.trajectory: scores the trajectory a pipeline estimated against ground truth, as
// `strata eval traj EST GT` (tools/eval/eval_command.cpp) scores a saved one, with the same code:
// - the absolute trajectory error (ATE) of Sturm et al., IROS 2012, after a closed-form rigid
//   alignment (Horn 1987 / Umeyama 1991), against a TUM ground truth (metrics/trajectory_eval.h:
//   evaluateAte, its pairing by stamp within max_dt and its rules);
// - the relations metric of Kümmerle et al., "On measuring the accuracy of SLAM algorithms",
//   Autonomous Robots 27(4), 2009, against a .relations file (strata/formats/relations_metric.h:
//   evaluateRelations, each relation stamp matched to the nearest pose within stamp_tolerance).
// A sweep over a SLAM pipeline then reads its figures from the run's metrics, with no second
// command. The poses are taken as `strata eval traj` takes io.trajectory_writer's file: each
// (stamp, x, y, theta) as a planar rigid transform, sorted by stamp, stably (equal stamps keep
// their arrival order), so the figures agree with the CLI's on the written file to the file's
// rounding (micrometres).
//
// Contract
// - Inputs `pose` (Pose2D) and `trajectory` (Trajectory2D) are both optional, but exactly one
//   must be wired (io.trajectory_writer's rule): configure() throws InputError naming the stage
//   otherwise. `pose`: every pose received, in arrival order. `trajectory`: a back end
//   (slam.pose_graph) sends the whole trajectory again whenever it moved its poses; the newest
//   one received (highest revision; of equal revisions the later) is scored, its nodes.
// - Param `ground_truth` (required, through ctx.inputPath()) is read in configure(): a missing,
//   unreadable or malformed file, or one that holds no pose or no relation, is an InputError
//   naming the param and the file, so the run stops before any message flows (exit 2).
// - Param `metric`: "auto" (default: "relations" for a file named *.relations, any case;
//   "ate" otherwise), "ate" or "relations". "ate" with a *.relations file is refused at load
//   (check_params): its lines would read as nonsense poses.
// - Params `max_dt` (ATE pairing, s; default 0.02 as `strata eval traj --max-dt`) and
//   `stamp_tolerance` (relations matching, s; default 0.001 as `--stamp-tolerance`);
//   `interpolate_gap` (s, default 0 = off, as `--interpolate-gap`): a relation stamp without a
//   pose takes the pose interpolated between the two around it, if at most that far apart.
// - Param `path` (default "": none): a JSON file (through ctx.outputPath()) written atomically at
//   finish() with the keys `strata eval traj --json` prints ("estimate" is the input port the
//   poses came from), plus "label" (param `label`, default the stage id) and "partial" (the run
//   ended early).
// - finish() scores once, logs the figures in one info line and reports them as metrics
//   (ctx.metric, "STAGE_ID.NAME" in the run's metrics JSON):
//     ATE:       ate_rmse, ate_mean, ate_median, ate_max (m), pairs;
//     relations: trans_mean, trans_std, trans_max (m), rot_mean_deg, rot_std_deg,
//                rot_max_deg, relations (the N matched and used), unmatched.
//   Nothing received, fewer than 2 ATE pairs, or no relation matching two poses: a warning that
//   says why, no metrics and no file; the run still ends ok.
// - Counter: trajectories_evaluated (0 or 1).
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "strata/formats/relations.h"
#include "strata/formats/tum.h"
#include "strata/messages.h"
#include "strata/stage.h"

namespace strata::evalstage {

class TrajectoryEval : public Stage {
 public:
  static constexpr Port<msg::Pose2D> kPose{"pose"};
  static constexpr Port<msg::Trajectory2D> kTrajectory{"trajectory"};
  static StageSpec spec();

  enum class Metric { kAte, kRelations };

  void configure(StageContext& ctx) override;
  void process(const Input& input) override;
  void finish() override;

  // The resolved params (for tests): the metric, the JSON file (empty: none) and the label.
  Metric metric() const { return metric_; }
  const std::filesystem::path& outPath() const { return out_path_; }
  const std::string& label() const { return label_; }

 private:
  // The poses received, as the metrics take them: sorted by stamp, stably.
  std::vector<formats::StampedPose> estimate() const;
  // Score `estimate`, log and report the figures, add them to `out`; false (with a warning)
  // when too little of it matches the ground truth to score.
  bool scoreAte(const std::vector<formats::StampedPose>& estimate, nlohmann::json* out);
  bool scoreRelations(const std::vector<formats::StampedPose>& estimate, nlohmann::json* out);

  StageContext* ctx_ = nullptr;
  InputPort<msg::Pose2D> pose_in_;
  InputPort<msg::Trajectory2D> trajectory_in_;
  Metric metric_ = Metric::kAte;
  std::string truth_path_;
  std::vector<formats::StampedPose> truth_poses_;  // ATE
  std::vector<formats::Relation> relations_;       // relations
  double max_dt_ = 0;                              // s
  double stamp_tolerance_ = 0;                     // s
  double interpolate_gap_ = 0;                     // s (0: off)
  std::filesystem::path out_path_;
  std::string label_;
  std::vector<std::pair<Time, Pose2d>> poses_;  // `pose`, in arrival order
  Ptr<msg::Trajectory2D> trajectory_;           // `trajectory`, the newest
};

}  // namespace strata::evalstage
