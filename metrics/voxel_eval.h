// Voxel map evaluation behind `strata eval voxels`: precision and recall of a 3D occupancy map
// (an OctoMap OcTree) against a ground-truth tree (strata sim's ground_truth.bt), split by the
// voxels' range from the camera path.
//
// Metric rules (evaluateVoxels())
// - Both trees must have the same resolution (within 1e-9 relative; InputError naming both
//   otherwise). They then share OctoMap's lattice (voxel centres at (k + 0.5) * res), and a voxel
//   is its finest-level key. Counting is at that level: a pruned leaf of depth d stands for
//   every voxel of its cube (2^(16 - d) per side).
// - Occupied means the tree's own isNodeOccupied() (log-odds above its occupancy threshold); a
//   voxel a tree has a leaf for is "observed" (occupied or free), any other is unknown.
// - Distances between voxels are Chebyshev distances of their keys (max over the axes of |dk|),
//   in voxels. `tolerance` N >= 0: a voxel is matched when a voxel of the other set lies within N
//   (N = 0: the same voxel).
// - Precision, over every occupied voxel of the map (map_occupied): a true positive when a
//   GT-occupied voxel lies within N. A map-occupied voxel where the GT is free, unknown or outside
//   the GT's extent (no obstacle there) and no GT obstacle is within N counts against precision.
//   precision = true_positive / map_occupied.
// - Recall, over the GT-occupied voxels the map observed (gt_occupied_observed: the map has a
//   leaf there, occupied or free, found with search()): found when a map-occupied voxel lies
//   within N. recall = gt_found / gt_occupied_observed. GT-occupied voxels the map has no node
//   for are counted in gt_occupied_unobserved and are neither found nor missed: the map never
//   saw them, which is coverage, not accuracy.
// - Range split (when camera positions are given): a voxel's range is the Euclidean distance from
//   its centre to the nearest camera position (exact nearest neighbour, kd-tree). Bins
//   [0, 2), [2, 4), [4, 6), [6, inf) metres (kRangeEdges). A map-occupied voxel enters the bin of
//   its own range (with its true-positive verdict); a GT-occupied voxel, observed or not, the bin
//   of its range. Each bin's rates use only its own counts; the bins' counts add up to the totals.
// - A rate whose denominator is 0 is NaN (null in JSON), as is range_max of the last bin.
// - Cost: one hash-set entry per occupied voxel of either tree, (2N + 1)^3 look-ups per voxel.
//
// Reader rules (loadOcTree())
// - OctoMap's binary format (.bt, AbstractOccupancyOcTree::writeBinary): first line
//   "# Octomap OcTree binary file", then header lines ('#' comments, "id", "size", "res") up to
//   "data", parsed here as OctoMap's readBinary() parses them; the nodes are then read by
//   OctoMap's own readBinaryData() (readBinary() itself would print to stderr). The "id" is not
//   checked (every occupancy tree writes the same binary data).
// - Before OctoMap reads it, the node data are checked: complete (not truncated), no node below
//   depth 16, and as many nodes as "size" says; a missing file, a file in another format (the
//   legacy header-less format, .ot full-probability files) or a corrupt one is an InputError
//   naming the file.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace octomap {
class OcTree;
}

namespace strata::eval {

// Bin edges in metres: bins [0, 2), [2, 4), [4, 6), [6, inf).
constexpr std::array<double, 4> kRangeEdges = {0.0, 2.0, 4.0, 6.0};

struct VoxelCounts {
  std::size_t map_occupied = 0;            // occupied voxels of the map
  std::size_t true_positive = 0;           // of those, a GT-occupied voxel within N
  std::size_t gt_occupied_observed = 0;    // GT-occupied voxels the map has a leaf for
  std::size_t gt_found = 0;                // of those, a map-occupied voxel within N
  std::size_t gt_occupied_unobserved = 0;  // GT-occupied voxels the map has no node for
  double precision() const;                // NaN when map_occupied is 0
  double recall() const;                   // NaN when gt_occupied_observed is 0
};

struct VoxelBin {
  double range_min = 0.0, range_max = 0.0;  // metres; range_max is +inf for the last bin
  VoxelCounts counts;
};

struct VoxelEvalResult {
  double resolution = 0.0;
  int tolerance_voxels = 1;
  std::size_t gt_occupied = 0;  // every occupied voxel of the GT
  VoxelCounts counts;
  double precision = 0.0, recall = 0.0;  // counts' rates
  std::vector<VoxelBin> bins;            // empty without camera positions
};

// Nearest-neighbour distances to a fixed set of points (a kd-tree, median splits on the widest
// axis). distance() is +inf when the set is empty.
class NearestPoint {
 public:
  explicit NearestPoint(std::vector<Eigen::Vector3d> points);
  double distance(const Eigen::Vector3d& query) const;

 private:
  void search(std::size_t lo, std::size_t hi, const Eigen::Vector3d& q, double& best2) const;
  void build(std::size_t lo, std::size_t hi);
  std::vector<Eigen::Vector3d> points_;
  std::vector<int> axis_;  // split axis of the subtree whose median sits at this index
};

// InputError "MAP_NAME has resolution R1 m, TRUTH_NAME R2 m: ..." unless the resolutions match.
void checkSameResolution(const octomap::OcTree& map, const octomap::OcTree& truth,
                         const std::string& map_name = "the map",
                         const std::string& truth_name = "the ground truth");

// `cameras`: camera positions for the range split (nullptr: no split). See the rules above.
VoxelEvalResult evaluateVoxels(const octomap::OcTree& map, const octomap::OcTree& truth,
                               int tolerance_voxels,
                               const std::vector<Eigen::Vector3d>* cameras = nullptr);

// Reads an OctoMap binary tree (.bt); see the reader rules above.
std::shared_ptr<const octomap::OcTree> loadOcTree(const std::string& path);

// resolution, tolerance_voxels, precision, recall, the counts, gt_occupied and "bins" (each
// with range_min, range_max, precision, recall and its counts).
nlohmann::json voxelEvalJson(const VoxelEvalResult& r);

}  // namespace strata::eval
