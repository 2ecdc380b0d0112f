// strata eval: ground-truth comparisons. The metric code lives in metrics/ and, for the
// relations metric and the trajectory files, strata/formats (plain libraries, tested on their
// own); this file is the command line: operands, dispatch on file kinds, output.
#include "eval_command.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "map_eval.h"
#include "strata/error.h"
#include "strata/formats/map_server.h"
#include "strata/formats/relations.h"
#include "strata/formats/relations_metric.h"
#include "strata/formats/tum.h"
#include "trajectory_eval.h"
#include "voxel_eval.h"

namespace strata::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr double kDeg = 180.0 / M_PI;

const char* kindName(EvalFileKind k) {
  switch (k) {
    case EvalFileKind::kRelations:
      return "relations";
    case EvalFileKind::kTrajectory:
      return "trajectory";
    case EvalFileKind::kMap:
      return "map";
    case EvalFileKind::kOcTree:
      return "OctoMap tree";
    case EvalFileKind::kUnknown:
      break;
  }
  return "unknown";
}

void requireFile(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw InputError("no such file: '" + path + "'");
}

int evalRelations(const std::string& est_path, const std::string& gt_path, const EvalArgs& args) {
  const auto estimate = formats::loadSortedTrajectory(est_path);
  const auto relations = formats::loadRelations(gt_path);
  if (relations.empty()) throw InputError("'" + gt_path + "' holds no relations");
  const auto r = formats::evaluateRelations(estimate, relations, fromSeconds(args.stamp_tolerance),
                                            fromSeconds(args.interpolate_gap));
  if (r.matched == 0) {
    throw InputError("no relation of '" + gt_path + "' matches two poses of '" + est_path +
                     "' within " + std::to_string(args.stamp_tolerance) +
                     " s (are the stamps the scans' own?)");
  }
  if (args.json) {
    const json out = {{"metric", "relations"},
                      {"estimate", est_path},
                      {"ground_truth", gt_path},
                      {"poses", estimate.size()},
                      {"relations", r.relations},
                      {"n", r.matched},
                      {"unmatched", r.unmatched},
                      {"stamp_tolerance_s", args.stamp_tolerance},
                      {"interpolate_gap_s", args.interpolate_gap},
                      {"trans_mean_m", r.trans_mean},
                      {"trans_std_m", r.trans_std},
                      {"trans_max_m", r.trans_max},
                      {"rot_mean_deg", r.rot_mean * kDeg},
                      {"rot_std_deg", r.rot_std * kDeg},
                      {"rot_max_deg", r.rot_max * kDeg}};
    std::printf("%s\n", out.dump().c_str());
    return 0;
  }
  std::printf("relations metric (Kuemmerle et al. 2009)\n");
  std::printf("  estimate       %s (%zu poses)\n", est_path.c_str(), estimate.size());
  std::printf("  ground truth   %s (%zu relations)\n", gt_path.c_str(), r.relations);
  std::printf("  N              %zu matched, %zu unmatched (stamps within %g s)\n", r.matched,
              r.unmatched, args.stamp_tolerance);
  std::printf("  %-14s %12s %12s %12s\n", "error", "mean", "std", "max");
  std::printf("  %-14s %10.4f m %10.4f m %10.4f m\n", "translational", r.trans_mean, r.trans_std,
              r.trans_max);
  std::printf("  %-14s %8.4f deg %8.4f deg %8.4f deg\n", "rotational", r.rot_mean * kDeg,
              r.rot_std * kDeg, r.rot_max * kDeg);
  return 0;
}

int evalAte(const std::string& est_path, const std::string& gt_path, const EvalArgs& args) {
  const auto estimate = formats::loadSortedTrajectory(est_path);
  const auto truth = formats::loadSortedTrajectory(gt_path);
  const auto r = eval::evaluateAte(estimate, truth, fromSeconds(args.max_dt));
  const Eigen::Isometry3d& t = r.alignment.transform;
  const double yaw = std::atan2(t.linear()(1, 0), t.linear()(0, 0));
  if (args.json) {
    const json out = {{"metric", "ate"},
                      {"estimate", est_path},
                      {"ground_truth", gt_path},
                      {"estimate_poses", r.estimate_poses},
                      {"ground_truth_poses", r.ground_truth_poses},
                      {"pairs", r.pairs},
                      {"max_dt_s", args.max_dt},
                      {"alignment", r.alignment.planar ? "SE(2)" : "SE(3)"},
                      {"rmse_m", r.rmse},
                      {"mean_m", r.mean},
                      {"median_m", r.median},
                      {"max_m", r.max}};
    std::printf("%s\n", out.dump().c_str());
    return 0;
  }
  std::printf("absolute trajectory error (aligned, %s; Horn 1987 / Umeyama 1991)\n",
              r.alignment.planar ? "SE(2)" : "SE(3)");
  std::printf("  estimate       %s (%zu poses)\n", est_path.c_str(), r.estimate_poses);
  std::printf("  ground truth   %s (%zu poses)\n", gt_path.c_str(), r.ground_truth_poses);
  std::printf("  pairs          %zu (stamps within %g s)\n", r.pairs, args.max_dt);
  std::printf("  alignment      t = (%.4f, %.4f, %.4f) m, yaw %.4f deg\n", t.translation().x(),
              t.translation().y(), t.translation().z(), yaw * kDeg);
  std::printf("  %-14s %10s %10s %10s %10s\n", "error", "rmse", "mean", "median", "max");
  std::printf("  %-14s %8.4f m %8.4f m %8.4f m %8.4f m\n", "position", r.rmse, r.mean, r.median,
              r.max);
  return 0;
}

// --camera-path and --tolerance belong to `eval voxels`.
void noVoxelOptions(const EvalArgs& args, const char* what) {
  if (!args.camera_path.empty() || args.tolerance != 1) {
    throw InputError(std::string("--camera-path and --tolerance apply to voxel maps (strata eval "
                                 "voxels), not ") +
                     what);
  }
}

int evalTrajectory(const std::string& est, const std::string& gt, const EvalArgs& args) {
  if (!args.mask.empty())
    throw InputError("--mask applies to maps (strata eval map), not trajectories");
  noVoxelOptions(args, "trajectories");
  requireFile(est);
  requireFile(gt);
  if (evalFileKind(est) == EvalFileKind::kRelations) {
    throw InputError("'" + est + "' is a relations file: give the estimated trajectory first, " +
                     "the ground truth second (strata eval traj EST GT)");
  }
  if (evalFileKind(gt) == EvalFileKind::kRelations) return evalRelations(est, gt, args);
  return evalAte(est, gt, args);
}

// A map operand: the map_server YAML, or its PGM when a YAML of the same name sits beside it.
std::string mapYaml(const std::string& path) {
  const std::string ext = fs::path(path).extension().string();
  if (ext == ".pgm" || ext == ".PGM") {
    for (const char* e : {".yaml", ".yml"}) {
      const std::string yaml = fs::path(path).replace_extension(e).string();
      std::error_code ec;
      if (fs::is_regular_file(yaml, ec)) return yaml;
    }
    throw InputError("'" + path +
                     "' is a PGM without a map_server YAML beside it; give the map's .yaml "
                     "(resolution and origin live there)");
  }
  requireFile(path);
  return path;
}

std::string percent(double v) {
  if (std::isnan(v)) return "n/a";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f %%", 100.0 * v);
  return buf;
}

int evalMap(const std::string& map_arg, const std::string& gt_arg, const EvalArgs& args) {
  noVoxelOptions(args, "2D maps");
  const std::string map_path = mapYaml(map_arg), gt_path = mapYaml(gt_arg);
  const msg::OccupancyGrid2D map = formats::loadMapServerMap(map_path).grid;
  const msg::OccupancyGrid2D truth = formats::loadMapServerMap(gt_path).grid;
  std::string mask_path;
  msg::OccupancyGrid2D mask;
  if (!args.mask.empty()) {
    mask_path = mapYaml(args.mask);
    mask = formats::loadMapServerMap(mask_path).grid;
  }
  const eval::MapEvalResult r = eval::evaluateMap(map, truth, mask_path.empty() ? nullptr : &mask);
  if (args.json) {
    json out = {{"metric", "map"}, {"map", map_path}, {"ground_truth", gt_path}};
    if (!mask_path.empty()) out["mask_map"] = mask_path;
    out.update(eval::mapEvalJson(r));
    std::printf("%s\n", out.dump().c_str());
    return 0;
  }
  std::printf("map evaluation (Lin et al. 2012, Table 1: counted over discovered cells)\n");
  std::printf("  map            %s (%u x %u cells, %g m)\n", map_path.c_str(), map.width,
              map.height, map.resolution);
  std::printf("  ground truth   %s (%u x %u cells, %g m)\n", gt_path.c_str(), truth.width,
              truth.height, truth.resolution);
  if (mask_path.empty()) {
    std::printf(
        "  evaluated      %zu of %zu ground-truth cells (%zu undiscovered: unknown in the "
        "map)\n",
        r.evaluated_cells, r.ground_truth_cells, r.undiscovered_cells);
  } else {
    std::printf("  mask           %s (%u x %u cells, %g m)\n", mask_path.c_str(), mask.width,
                mask.height, mask.resolution);
    std::printf(
        "  evaluated      %zu of %zu ground-truth cells, those known in the mask (%zu of them "
        "unknown in the map, scored as not an obstacle)\n",
        r.evaluated_cells, r.ground_truth_cells, r.unknown_in_mask_cells);
  }
  std::printf("  %-22s %10s %s\n", "figure", "value", "cells");
  std::printf("  %-22s %10s %zu of %zu true obstacle cells\n", "detection rate",
              percent(r.detection_rate).c_str(), r.detected_obstacle_cells, r.true_obstacle_cells);
  std::printf("  %-22s %10s %zu of %zu free cells\n", "false-obstacle rate",
              percent(r.false_obstacle_rate).c_str(), r.false_obstacle_cells, r.true_free_cells);
  std::printf("  %-22s %10s %zu / %zu\n", "obstacle IoU", percent(r.iou).c_str(),
              r.detected_obstacle_cells,
              r.detected_obstacle_cells + r.false_obstacle_cells + r.missed_obstacle_cells);
  return 0;
}

int evalVoxels(const std::string& map_path, const std::string& gt_path, const EvalArgs& args) {
  if (!args.mask.empty()) {
    throw InputError("--mask applies to 2D maps (strata eval map), not voxel maps");
  }
  requireFile(map_path);
  requireFile(gt_path);
  const auto map = eval::loadOcTree(map_path);
  const auto truth = eval::loadOcTree(gt_path);
  eval::checkSameResolution(*map, *truth, "'" + map_path + "'", "'" + gt_path + "'");
  // The camera path: given, or the simulator's beside the ground truth.
  std::string camera_path = args.camera_path;
  const fs::path beside = fs::path(gt_path).parent_path() / "camera_trajectory.txt";
  std::error_code ec;
  if (camera_path.empty() && fs::is_regular_file(beside, ec)) camera_path = beside.string();
  std::vector<Eigen::Vector3d> cameras;
  if (!camera_path.empty()) {
    requireFile(camera_path);
    for (const auto& p : formats::loadTumTrajectory(camera_path)) cameras.push_back(p.position);
    if (cameras.empty()) throw InputError("'" + camera_path + "' holds no camera poses");
  }
  const eval::VoxelEvalResult r =
      eval::evaluateVoxels(*map, *truth, args.tolerance, camera_path.empty() ? nullptr : &cameras);
  if (args.json) {
    json out = {{"metric", "voxels"}, {"map", map_path}, {"ground_truth", gt_path}};
    out["camera_path"] = camera_path.empty() ? json(nullptr) : json(camera_path);
    out.update(eval::voxelEvalJson(r));
    std::printf("%s\n", out.dump().c_str());
    return 0;
  }
  std::printf("voxel map evaluation (occupied voxels matched within %d voxel%s, Chebyshev)\n",
              r.tolerance_voxels, r.tolerance_voxels == 1 ? "" : "s");
  std::printf("  map            %s (%zu occupied voxels, %g m)\n", map_path.c_str(),
              r.counts.map_occupied, r.resolution);
  std::printf("  ground truth   %s (%zu occupied voxels)\n", gt_path.c_str(), r.gt_occupied);
  if (camera_path.empty()) {
    std::printf(
        "  camera path    none: no range split (no camera_trajectory.txt beside the ground "
        "truth; give --camera-path)\n");
  } else {
    std::printf("  camera path    %s (%zu positions): range = distance to the nearest\n",
                camera_path.c_str(), cameras.size());
  }
  std::printf("  %-8s %10s %22s %10s %22s %12s\n", "range", "precision", "true / map-occupied",
              "recall", "found / GT observed", "GT unobserved");
  auto row = [](const std::string& label, const eval::VoxelCounts& c) {
    const std::string tp = std::to_string(c.true_positive) + " / " + std::to_string(c.map_occupied);
    const std::string found =
        std::to_string(c.gt_found) + " / " + std::to_string(c.gt_occupied_observed);
    std::printf("  %-8s %10s %22s %10s %22s %12zu\n", label.c_str(), percent(c.precision()).c_str(),
                tp.c_str(), percent(c.recall()).c_str(), found.c_str(), c.gt_occupied_unobserved);
  };
  row("all", r.counts);
  for (const eval::VoxelBin& b : r.bins) {
    char label[32];
    if (std::isinf(b.range_max)) {
      std::snprintf(label, sizeof label, "%g+ m", b.range_min);
    } else {
      std::snprintf(label, sizeof label, "%g-%g m", b.range_min, b.range_max);
    }
    row(label, b.counts);
  }
  return 0;
}

}  // namespace

EvalFileKind evalFileKind(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".relations") return EvalFileKind::kRelations;
  if (ext == ".tum" || ext == ".txt") return EvalFileKind::kTrajectory;
  if (ext == ".pgm" || ext == ".yaml" || ext == ".yml") return EvalFileKind::kMap;
  if (ext == ".bt") return EvalFileKind::kOcTree;
  return EvalFileKind::kUnknown;
}

CLI::App* addEvalCommand(CLI::App& app, EvalArgs& args) {
  auto* cmd = app.add_subcommand(
      "eval",
      "score a result against ground truth: `eval traj EST GT` (trajectories; GT a TUM "
      "file or a .relations file), `eval map MAP GT` (map_server maps: detection rate, "
      "false-obstacle rate, IoU), `eval voxels MAP.bt GT.bt` (OctoMap trees: precision and "
      "recall of occupied voxels by range), `eval A B` picks the kind from the file names");
  cmd->add_option("OPERANDS", args.operands, "[traj|map|voxels] RESULT GROUND_TRUTH")
      ->required()
      ->expected(2, 3);
  cmd->add_option("--max-dt", args.max_dt,
                  "ATE: largest stamp difference of an estimate/ground-truth pair, seconds")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--stamp-tolerance", args.stamp_tolerance,
                  "relations: largest difference between a relation stamp and a pose stamp, s")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--interpolate-gap", args.interpolate_gap,
                  "relations: a relation stamp without a pose within --stamp-tolerance takes the "
                  "pose interpolated between the poses around it, if at most this far apart, s "
                  "(default 0: off)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--mask", args.mask,
                  "map: count only the cells known in this map (e.g. the fused map of the same "
                  "run, so that its laser and stereo maps are ranked over the same cells); the "
                  "map's own unknown cells there score as not an obstacle");
  cmd->add_option("--camera-path", args.camera_path,
                  "voxels: TUM file of camera poses; voxels are binned by their distance to the "
                  "nearest position (default: camera_trajectory.txt beside GROUND_TRUTH.bt)");
  cmd->add_option("--tolerance", args.tolerance,
                  "voxels: an occupied voxel matches one of the other tree within N voxels "
                  "(Chebyshev; 0: the same voxel)")
      ->check(CLI::Range(0, 16))
      ->capture_default_str();
  cmd->add_flag("--json", args.json, "print one JSON object instead of the table");
  return cmd;
}

int runEval(const EvalArgs& args) {
  const auto& ops = args.operands;
  if (ops.size() == 3) {
    if (ops[0] == "traj") return evalTrajectory(ops[1], ops[2], args);
    if (ops[0] == "map") return evalMap(ops[1], ops[2], args);
    if (ops[0] == "voxels") return evalVoxels(ops[1], ops[2], args);
    throw InputError("unknown evaluation kind '" + ops[0] + "' (expected traj, map or voxels)");
  }
  if (ops.size() != 2) throw InputError("strata eval needs a result and a ground truth");
  if (ops[0] == "traj" || ops[0] == "map" || ops[0] == "voxels") {
    throw InputError("strata eval " + ops[0] + " needs a result and a ground truth file");
  }
  const EvalFileKind a = evalFileKind(ops[0]), b = evalFileKind(ops[1]);
  if (a == EvalFileKind::kMap && b == EvalFileKind::kMap) return evalMap(ops[0], ops[1], args);
  if (a == EvalFileKind::kOcTree && b == EvalFileKind::kOcTree) {
    return evalVoxels(ops[0], ops[1], args);
  }
  if (a == EvalFileKind::kTrajectory &&
      (b == EvalFileKind::kTrajectory || b == EvalFileKind::kRelations)) {
    return evalTrajectory(ops[0], ops[1], args);
  }
  throw InputError("cannot tell what to compare: '" + ops[0] + "' looks like " + kindName(a) +
                   ", '" + ops[1] + "' like " + kindName(b) +
                   "; expected a trajectory (.tum, .txt) and a trajectory or .relations file, two "
                   "maps (.yaml), two OctoMap trees (.bt), or say `strata eval traj EST GT` / "
                   "`strata eval map MAP GT` / `strata eval voxels MAP GT`");
}

}  // namespace strata::cli
