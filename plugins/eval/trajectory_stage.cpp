#include "trajectory_stage.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <system_error>

#include "eval_output.h"
#include "strata/formats/relations_metric.h"
#include "strata_eval_plugin_schemas.h"
#include "trajectory_eval.h"

namespace strata::evalstage {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr double kDeg = 180.0 / M_PI;

bool namedRelations(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".relations";
}

StageSpec::ParamProblems checkTrajectoryParams(const json& p) {
  StageSpec::ParamProblems problems;
  if (p.at("metric").get<std::string>() == "ate" &&
      namedRelations(p.at("ground_truth").get<std::string>())) {
    problems.push_back({"metric", "'ate' needs a TUM ground truth, and '" +
                                      p.at("ground_truth").get<std::string>() +
                                      "' is a relations file: use metric 'relations' or 'auto'"});
  }
  return problems;
}

}  // namespace

StageSpec TrajectoryEval::spec() {
  StageSpec s;
  s.type = "eval.trajectory";
  s.summary =
      "Absolute trajectory error against a TUM ground truth, or the relations metric (Kuemmerle "
      "et al. 2009) against a .relations file, as `strata eval traj`";
  s.inputs = {
      portSpec(kPose, false, "poses to score, every one received (wire one of pose, trajectory)"),
      portSpec(kTrajectory, false, "whole trajectories (slam.pose_graph): the newest is scored"),
  };
  s.params_schema = strata_schemas::eval_trajectory;
  s.check_params = &checkTrajectoryParams;
  return s;
}

void TrajectoryEval::configure(StageContext& ctx) {
  ctx_ = &ctx;
  pose_in_ = ctx.input(kPose);
  trajectory_in_ = ctx.input(kTrajectory);
  const int wired = int{pose_in_.connected()} + int{trajectory_in_.connected()};
  if (wired != 1) {
    throw InputError(ctx.type() + " '" + ctx.id() +
                     "' needs exactly one of its inputs 'pose' and 'trajectory' wired; " +
                     (wired == 0 ? "none is" : "both are"));
  }
  const Params& p = ctx.params();
  const std::string metric = p.get<std::string>("metric");
  truth_path_ = ctx.inputPath(p.get<std::string>("ground_truth")).string();
  metric_ = metric == "relations" || (metric == "auto" && namedRelations(truth_path_))
                ? Metric::kRelations
                : Metric::kAte;
  max_dt_ = p.get<double>("max_dt");
  stamp_tolerance_ = p.get<double>("stamp_tolerance");
  interpolate_gap_ = p.get<double>("interpolate_gap");
  std::error_code ec;
  if (!fs::is_regular_file(truth_path_, ec)) {
    throw InputError("param 'ground_truth': no such file: '" + truth_path_ + "'");
  }
  try {
    if (metric_ == Metric::kRelations) {
      relations_ = formats::loadRelations(truth_path_);
      if (relations_.empty()) throw InputError("'" + truth_path_ + "' holds no relations");
    } else {
      truth_poses_ = formats::loadSortedTrajectory(truth_path_);
      if (truth_poses_.empty()) throw InputError("'" + truth_path_ + "' holds no poses");
    }
  } catch (const InputError& e) {
    throw InputError(std::string("param 'ground_truth': ") + e.what());
  }
  const EvalOutput output = readEvalOutput(ctx);
  out_path_ = output.path;
  label_ = output.label;
  ctx.counter("trajectories_evaluated");
}

void TrajectoryEval::process(const Input& input) {
  if (const Ptr<msg::Pose2D> m = input.get(pose_in_)) {
    poses_.emplace_back(m->header.stamp, m->pose);
  } else if (Ptr<msg::Trajectory2D> t = input.get(trajectory_in_)) {
    if (!trajectory_ || t->revision >= trajectory_->revision) trajectory_ = std::move(t);
  }
}

std::vector<formats::StampedPose> TrajectoryEval::estimate() const {
  std::vector<formats::StampedPose> out;
  auto add = [&out](Time stamp, const Pose2d& pose) {
    out.push_back({stamp, formats::poseFromXyzRpy(pose.x, pose.y, 0.0, 0.0, 0.0, pose.theta)});
  };
  if (trajectory_) {
    out.reserve(trajectory_->nodes.size());
    for (const auto& n : trajectory_->nodes) add(n.stamp, n.pose);
  } else {
    out.reserve(poses_.size());
    for (const auto& [stamp, pose] : poses_) add(stamp, pose);
  }
  // As formats::loadSortedTrajectory() sorts a file for `strata eval traj`.
  std::stable_sort(out.begin(), out.end(),
                   [](const auto& a, const auto& b) { return a.stamp < b.stamp; });
  return out;
}

void TrajectoryEval::finish() {
  if (ctx_ == nullptr) return;
  if (!trajectory_ && poses_.empty()) {
    ctx_->log().warn("{}: nothing received on input '{}': nothing evaluated", label_,
                     trajectory_in_.connected() ? kTrajectory.name : kPose.name);
    return;
  }
  const std::vector<formats::StampedPose> est = estimate();
  if (est.empty()) {
    ctx_->log().warn("{}: the trajectory received holds no poses: nothing evaluated", label_);
    return;
  }
  json out = {{"label", label_}, {"partial", ctx_->partial()}};
  const bool scored = metric_ == Metric::kAte ? scoreAte(est, &out) : scoreRelations(est, &out);
  if (!scored) return;
  ctx_->counter("trajectories_evaluated").add();
  writeEvalJson(*ctx_, {out_path_, label_}, out);
}

bool TrajectoryEval::scoreAte(const std::vector<formats::StampedPose>& est, json* out) {
  const Time max_dt = fromSeconds(max_dt_);
  // evaluateAte() refuses fewer than 2 pairs with the CLI's wording (--max-dt); say it as the
  // stage's params do instead, and without failing the run.
  const std::size_t paired = eval::associate(est, truth_poses_, max_dt).size();
  if (paired < 2) {
    ctx_->log().warn(
        "{}: not scored: {} of {} estimated poses have a ground-truth pose of '{}' within "
        "max_dt {} s; the ATE needs at least 2 pairs (are the stamps the ground truth's?)",
        label_, paired, est.size(), truth_path_, max_dt_);
    return false;
  }
  const eval::AteResult r = eval::evaluateAte(est, truth_poses_, max_dt);
  const Eigen::Isometry3d& t = r.alignment.transform;
  const double yaw = std::atan2(t.linear()(1, 0), t.linear()(0, 0));
  ctx_->log().info(
      "{}: ATE rmse {:.4f} m, mean {:.4f} m, median {:.4f} m, max {:.4f} m over {} pairs ({} "
      "estimated, {} true poses, max_dt {} s; {} alignment t = ({:.4f}, {:.4f}) m, yaw {:.4f} "
      "deg)",
      label_, r.rmse, r.mean, r.median, r.max, r.pairs, r.estimate_poses, r.ground_truth_poses,
      max_dt_, r.alignment.planar ? "SE(2)" : "SE(3)", t.translation().x(), t.translation().y(),
      yaw * kDeg);
  ctx_->metric("ate_rmse", r.rmse);
  ctx_->metric("ate_mean", r.mean);
  ctx_->metric("ate_median", r.median);
  ctx_->metric("ate_max", r.max);
  ctx_->metric("pairs", static_cast<double>(r.pairs));
  // The keys and values of `strata eval traj --json` (tools/eval/eval_command.cpp: evalAte).
  out->update(json{{"metric", "ate"},
                   {"estimate", trajectory_ ? kTrajectory.name : kPose.name},
                   {"ground_truth", truth_path_},
                   {"estimate_poses", r.estimate_poses},
                   {"ground_truth_poses", r.ground_truth_poses},
                   {"pairs", r.pairs},
                   {"max_dt_s", max_dt_},
                   {"alignment", r.alignment.planar ? "SE(2)" : "SE(3)"},
                   {"rmse_m", r.rmse},
                   {"mean_m", r.mean},
                   {"median_m", r.median},
                   {"max_m", r.max}});
  return true;
}

bool TrajectoryEval::scoreRelations(const std::vector<formats::StampedPose>& est, json* out) {
  const formats::RelationsResult r = formats::evaluateRelations(
      est, relations_, fromSeconds(stamp_tolerance_), fromSeconds(interpolate_gap_));
  if (r.matched == 0) {
    ctx_->log().warn(
        "{}: not scored: no relation of '{}' matches two of the {} estimated poses within "
        "stamp_tolerance {} s (are the stamps the scans' own?)",
        label_, truth_path_, est.size(), stamp_tolerance_);
    return false;
  }
  ctx_->log().info(
      "{}: relations metric over {} of {} relations ({} unmatched): translational {:.4f} +/- "
      "{:.4f} m (max {:.4f} m), rotational {:.4f} +/- {:.4f} deg (max {:.4f} deg)",
      label_, r.matched, r.relations, r.unmatched, r.trans_mean, r.trans_std, r.trans_max,
      r.rot_mean * kDeg, r.rot_std * kDeg, r.rot_max * kDeg);
  ctx_->metric("trans_mean", r.trans_mean);
  ctx_->metric("trans_std", r.trans_std);
  ctx_->metric("trans_max", r.trans_max);
  ctx_->metric("rot_mean_deg", r.rot_mean * kDeg);
  ctx_->metric("rot_std_deg", r.rot_std * kDeg);
  ctx_->metric("rot_max_deg", r.rot_max * kDeg);
  ctx_->metric("relations", static_cast<double>(r.matched));
  ctx_->metric("unmatched", static_cast<double>(r.unmatched));
  // The keys and values of `strata eval traj --json` (eval_command.cpp: evalRelations).
  out->update(json{{"metric", "relations"},
                   {"estimate", trajectory_ ? kTrajectory.name : kPose.name},
                   {"ground_truth", truth_path_},
                   {"poses", est.size()},
                   {"relations", r.relations},
                   {"n", r.matched},
                   {"unmatched", r.unmatched},
                   {"stamp_tolerance_s", stamp_tolerance_},
                   {"interpolate_gap_s", interpolate_gap_},
                   {"trans_mean_m", r.trans_mean},
                   {"trans_std_m", r.trans_std},
                   {"trans_max_m", r.trans_max},
                   {"rot_mean_deg", r.rot_mean * kDeg},
                   {"rot_std_deg", r.rot_std * kDeg},
                   {"rot_max_deg", r.rot_max * kDeg}});
  return true;
}

}  // namespace strata::evalstage
