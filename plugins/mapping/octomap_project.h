// map.octomap_project: an OcTree projected to the 2D occupancy grid of a height band, so that
// eval.detection, map.max_fuse and io.map_writer take the 3D map unchanged.
//
// Contract
// - Input `octree` (OcTree); output `map` (OccupancyGrid2D in the tree's frame, the tree's
//   resolution, cells aligned with its voxels, covering the tree's x-y extent), one map per tree.
// - A column (x, y) over the band [z_min, z_max] (params; default the ground truth's band,
//   floor clearance 0.05 m to robot height 1.2 m; the band's voxels are those whose centres lie
//   in it):
//     occupied: some voxel of the band is occupied (P above the tree's occupancy threshold);
//       the cell holds the highest such P;
//     free: no voxel of the band is occupied, at least `min_free_fraction` (default 0.5) of the
//       band's voxels were observed free, and at most `max_holes` (default 0) unobserved voxels
//       lie between observed-free ones: rays that passed below and above a level no ray hit or
//       crossed went around something thin there (a table top seen edge-on, whose hits were too
//       far to count); the cell holds the highest P among them;
//     unknown otherwise. A column the laser's plane crossed but nothing else saw is one voxel
//       of the band: it says nothing about a table top above it, and stays unknown.
// - z_min >= z_max is refused by every load-time check (`strata validate`, exit 2, at the
//   param's line: checkProjectParams) and by configure() (InputError naming both params).
// - Counters: columns_occupied, columns_free, columns_unknown (of the grid's cells), trees.
#pragma once

#include <memory>

#include "strata/messages.h"
#include "strata/stage.h"

namespace octomap {
class OcTree;
}

namespace strata::mapping {

struct ProjectOptions {
  double z_min = 0.05;
  double z_max = 1.2;
  double min_free_fraction = 0.5;
  int max_holes = 0;
};

// The params' relations a schema cannot say (z_min below z_max), for StageSpec::check_params.
StageSpec::ParamProblems checkProjectParams(const nlohmann::json& params);

// The projection of the contract; the grid is empty (0 x 0) for an empty tree.
std::shared_ptr<msg::OccupancyGrid2D> projectOctree(const octomap::OcTree& tree,
                                                    const ProjectOptions& options);

class OctomapProject : public Stage {
 public:
  static constexpr Port<msg::OcTree> kOctree{"octree"};
  static constexpr Port<msg::OccupancyGrid2D> kMap{"map"};
  static StageSpec spec();
  void configure(StageContext& ctx) override;
  void process(const Input& input) override;
  // The resolved params (for tests).
  const ProjectOptions& options() const { return options_; }

 private:
  StageContext* ctx_ = nullptr;
  InputPort<msg::OcTree> in_;
  OutputPort<msg::OccupancyGrid2D> out_;
  ProjectOptions options_;
  Counter* occupied_ = nullptr;
  Counter* free_ = nullptr;
  Counter* unknown_ = nullptr;
  Counter* trees_ = nullptr;
};

}  // namespace strata::mapping
