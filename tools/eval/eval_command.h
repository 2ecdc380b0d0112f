// `strata eval A B`: scores a result against ground truth (see eval.cpp).
//
//   strata eval traj EST GT [--max-dt S] [--stamp-tolerance S] [--json]
//   strata eval EST GT ...          the same, the kind told from the file names
//   strata eval map MAP GT [--json]
//   strata eval MAP GT              the same, both map_server YAMLs (or PGMs with a YAML beside)
//   strata eval voxels MAP.bt GROUND_TRUTH.bt [--camera-path TUM] [--tolerance N] [--json]
//   strata eval MAP.bt GT.bt        the same, both OctoMap binary trees
//
// MAP and GT are map_server maps (YAML + PGM): the obstacle detection rate of Lin et al. (2012,
// Table 1), the false-obstacle rate and the IoU of the obstacle sets, counted over ground-truth
// cells where the map is not unknown (metrics/map_eval.h has the rules; the files are read by
// strata/formats/map_server.h).
// MAP.bt and GROUND_TRUTH.bt are OctoMap trees of one resolution: precision and recall of the
// occupied voxels within N voxels (default 1), split by range from the camera path (TUM, default
// camera_trajectory.txt beside GROUND_TRUTH.bt when there is one; metrics/voxel_eval.h).
// EST is a TUM trajectory. GT is a `.relations` file (Kümmerle et al. 2009 relations metric) or
// another TUM trajectory (absolute trajectory error after rigid alignment). Results go to stdout
// as a table, or with --json as one JSON object (so sweeps can be tabulated).
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

namespace strata::cli {

struct EvalArgs {
  // [KIND] A B: KIND is "traj", "map" or "voxels"; without it the kind comes from A's and B's
  // names.
  std::vector<std::string> operands;
  double max_dt = 0.02;            // s, ATE: largest stamp difference of a pair
  double stamp_tolerance = 0.001;  // s, relations: largest stamp difference of a match
  double interpolate_gap = 0.0;    // s, relations: interpolate between poses this close (0: off)
  bool json = false;
  std::string mask;         // map: count the cells known in this map (map_server YAML) instead
  std::string camera_path;  // voxels: TUM camera positions for the range split
  int tolerance = 1;        // voxels: match distance, voxels (Chebyshev)
};

// What a file holds, by its name: ".relations", a TUM trajectory (".tum", ".txt"), a map
// (".pgm", ".yaml", ".yml"), an OctoMap tree (".bt"), or unknown.
enum class EvalFileKind { kRelations, kTrajectory, kMap, kOcTree, kUnknown };
EvalFileKind evalFileKind(const std::string& path);

// Declares the `eval` subcommand on `app`, bound to `args`.
CLI::App* addEvalCommand(CLI::App& app, EvalArgs& args);

// Runs it and returns the exit code (InputError for bad operands propagates: exit 2).
int runEval(const EvalArgs& args);

}  // namespace strata::cli
