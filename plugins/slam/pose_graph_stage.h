// slam.pose_graph: loop closure for any scan matcher. It takes the scans and the poses a front
// end (slam.correlative, slam.icp) gave them, builds submaps and a pose graph, closes loops by
// matching scans against finished submaps, and optimises the graph (Hess, Kohler, Rapp and
// Andor, "Real-Time Loop Closure in 2D LIDAR SLAM", ICRA 2016: local SLAM in front, this global
// SLAM behind it).
//
// Contract
// - Inputs: `scan` (LaserScan) and `pose` (Pose2D, the front end's, one per scan, stamped with
//   the scan's stamp: the front ends' contract). A pose belongs to the first scan waiting with
//   its stamp: the scans' order where the front end kept it (stamps may jitter or repeat), stamp
//   order where it put a shuffled log back in order (odom_lookup, reorder_window). A pose whose
//   scan has not come while scans stamped more than kPairWindow (2 s) after it have is a wiring
//   error: the pose is skipped with a warning (counter "pairs_mismatched"); a scan stamped that
//   long before a paired pose is left without one (a warning at finish()).
// - Nodes: the first scan, and every scan whose front-end pose is node_distance or node_angle
//   away from the previous node's. The scans between two nodes ride on the earlier node: their
//   pose is the node's optimised pose times their front-end pose relative to it.
// - Sequential edges join consecutive nodes with the front end's relative pose; sigma =
//   sequential_sigma_xy[0] + [1] * distance, sequential_sigma_theta[0] + [1] * |rotation|,
//   times unmatched_sigma_factor where the front end gave no covariance (a match it rejected).
// - Submaps: every submap_nodes consecutive nodes with at least min_points points (after
//   voxel_size) form a submap, in the frame of its first node (the anchor), built from their
//   front-end poses as a LikelihoodField2D (resolution, likelihood_sigma). A submap is finished
//   when it is full; only finished submaps are matched against. A finished submap keeps its
//   points and the branch-and-bound stack (bytes, cropped to what it knows), not its field: the
//   refinement rebuilds that from the points (the last few cached). Intel's peak memory fell
//   from 773 MB to the README's figure with it.
// - Loop closure (a node with enough points, once the path since the last node that sought is
//   closure_spacing or more: the first node of a run seeks too): each finished submap
//   whose nodes' mean position is within max_constraint_distance of the node's current
//   estimate is a candidate (counter "closure_candidates"). Branch and bound
//   (BranchAndBoundMatcher) searches +-linear_window, +-angular_window around the node's
//   estimate in the submap's frame; below min_score it is rejected (counter
//   "closures_rejected_score"). The best pose is refined (CorrelativeMatcher, a window of two
//   cells and two angle steps, no prior to speak of) and then verified (counter
//   "closures_rejected_verification" otherwise): the refined score must still reach
//   min_score, and the correction it implies (the closure's relative pose against the graph's
//   current one) must be within gate_sigmas of the drift the front end can have built up
//   between the submap's anchor and the node: drift_sigma_xy[0] + [1] * path length,
//   drift_sigma_theta[0] + [1] * path length. A correction beyond that would move the recent
//   poses by more than the match and the front end can account for in one step; a false
//   closure between two places that look alike is caught here when they are farther apart than
//   that drift, and by the optimisation otherwise. Accepted closures (counter
//   "closures_accepted") join the anchor and the node, sigma = closure_sigma_xy and
//   closure_sigma_theta (at least the refined match's own), with a Huber loss.
//   The search runs in two steps with the same outcome as the one search over the whole
//   window: first over the poses the gate could accept, widened by how far the refinement can
//   move a pose (five cells; 0.02 rad plus three angle steps); nothing there scoring min_score
//   is a rejection by score (most candidates: no pose near the node's estimate fits), and a
//   pose there is kept only if the whole window holds none strictly better (else the best lies
//   beyond the gate, a rejection by verification). Branch and bound stops adding up a bound
//   once the points still to add could not lift it above the best (the same nodes are
//   visited).
// - Optimisation (PoseGraph2D::optimize): after optimize_every new nodes if a closure was added
//   since the last one, and once at finish() (max_iterations_final). A closure whose residual
//   exceeds rejection_chi2 afterwards is dropped (counter "closures_rejected_optimization").
//   Counters "optimizations" and "optimization_ms".
// - Outputs: `pose`, one per paired scan, in the order of the front end's poses (the scan's
//   stamp, frame "map"): the graph's
//   estimate when the scan arrived (the newest optimised node times the front-end motion
//   since); `trajectory` (Trajectory2D): every scan's pose, after each optimisation and once at
//   finish() (the final estimate; revision counts up).
// - Param `constraints` (optional): a text file written at finish() with one line per edge
//   (kind, nodes, the scans' stamps, relative pose, sigmas, whether it is active) and the
//   optimised node poses, for plots (tools/plot_constraints) and audits.
// - Deterministic: one thread, pairs processed in the order of the front end's poses, whatever
//   the runtime's threads.
#pragma once

#include <cstdint>
#include <deque>
#include <filesystem>
#include <memory>
#include <optional>
#include <vector>

#include "branch_and_bound_matcher.h"
#include "correlative_matcher.h"
#include "likelihood_field_2d.h"
#include "pose_graph_2d.h"
#include "scan_points.h"
#include "strata/messages.h"
#include "strata/stage.h"

namespace strata::slam {

struct PoseGraphOptions {
  ScanPointsOptions scan;
  double voxel_size = 0.05;
  int min_points = 20;
  double node_distance = 0.2;
  double node_angle = 0.15;
  double sequential_sigma_xy[2] = {0.01, 0.02};
  double sequential_sigma_theta[2] = {0.003, 0.02};
  double unmatched_sigma_factor = 10.0;
  bool sequential_match_covariance = true;
  int submap_nodes = 30;
  double resolution = 0.05;
  double likelihood_sigma = 0.05;
  double closure_spacing = 0.6;  // metres of path between nodes that seek closures
  double max_constraint_distance = 8.0;
  BranchAndBoundOptions search;
  int branch_and_bound_depth = 6;
  double gate_sigmas = 3.0;
  double drift_sigma_xy[2] = {0.1, 0.03};
  double drift_sigma_theta[2] = {0.05, 0.003};
  double closure_sigma_xy = 0.03;
  double closure_sigma_theta = 0.01;
  int optimize_every = 50;
  int max_iterations = 15;
  int max_iterations_final = 50;
  bool blend_corrections = true;
  PoseGraphOptimizeOptions optimizer;
};

PoseGraphOptions poseGraphOptions(const Params& params);

class PoseGraphStage : public Stage {
 public:
  static constexpr Port<msg::LaserScan> kScan{"scan"};
  static constexpr Port<msg::Pose2D> kPoseIn{"pose"};
  static constexpr Port<msg::Pose2D> kPoseOut{"pose"};
  static constexpr Port<msg::Trajectory2D> kTrajectory{"trajectory"};

  static StageSpec spec();

  void configure(StageContext& ctx) override;
  void process(const Input& input) override;
  void finish() override;

  // For tests and benchmarks.
  const PoseGraph2D& graph() const { return graph_; }
  const PoseGraphOptions& options() const { return options_; }
  std::size_t submaps() const { return submaps_.size(); }

 private:
  struct Node {
    std::size_t scan = 0;  // index of its scan
    Time stamp = 0;
    Pose2d frontend;
    double path = 0.0;  // front-end path length from the first node, metres
    Points2d points;    // voxel-filtered, base frame
    int submap = -1;
  };
  struct Submap {
    int anchor = 0;               // node whose frame the submap is in
    std::vector<int> nodes;
    Eigen::Vector2d centre{0, 0};  // mean node position, submap frame
    LikelihoodField2D field;       // while the submap fills; released once finished
    Points2d points;               // every node's points, submap frame
    std::unique_ptr<PrecomputationStack> stack;  // once finished
    bool finished = false;
  };
  struct ScanRef {
    Time stamp = 0;
    int node = 0;   // the node it rides on
    Pose2d offset;  // front-end pose relative to that node
  };

  void processPair(const msg::LaserScan& scan, const msg::Pose2D& pose);
  void addToSubmap(int node);
  void tryClosures(int node);
  // The likelihood field of finished submap `si` for the closures' refinement, rebuilt from its
  // points (a few recent ones are cached): finished submaps keep only their byte stacks.
  const LikelihoodField2D& refineField(std::size_t si);
  void optimize(int max_iterations);
  // A scan's pose: its node's optimised pose times its front-end offset (the pose emitted live).
  Pose2d scanPose(const ScanRef& s) const { return graph_.node(s.node) * s.offset; }
  // In the trajectory, a scan between two nodes takes the correction of both, blended by its
  // time between them, so that a correction is not a step at every node.
  Pose2d trajectoryPose(const ScanRef& s) const;
  void emitTrajectory();
  void writeConstraints() const;

  StageContext* ctx_ = nullptr;
  InputPort<msg::LaserScan> scan_in_;
  InputPort<msg::Pose2D> pose_in_;
  OutputPort<msg::Pose2D> pose_out_;
  OutputPort<msg::Trajectory2D> trajectory_out_;
  PoseGraphOptions options_;
  std::optional<std::filesystem::path> constraints_path_;
  CorrelativeMatcher refiner_;

  std::deque<Ptr<msg::LaserScan>> scans_waiting_;
  std::deque<Ptr<msg::Pose2D>> poses_waiting_;
  std::optional<Time> newest_scan_;  // the newest scan stamp received
  std::size_t scans_unpaired_ = 0;
  static constexpr Time kPairWindow = 2 * kNanosPerSecond;
  void pairWaiting(bool finishing);  // pairs each waiting pose with its scan (the contract)
  PoseGraph2D graph_;
  std::vector<Node> nodes_;
  std::vector<Submap> submaps_;
  std::deque<std::pair<std::size_t, LikelihoodField2D>> refine_fields_;
  std::vector<ScanRef> scans_;
  int nodes_since_optimization_ = 0;
  std::optional<double> last_seek_path_;  // path of the last node that sought closures
  bool closure_since_optimization_ = false;
  std::uint64_t revision_ = 0;

  Counter* pairs_ = nullptr;
  Counter* mismatched_ = nullptr;
  Counter* candidates_ = nullptr;
  Counter* accepted_ = nullptr;
  Counter* rejected_score_ = nullptr;
  Counter* rejected_verification_ = nullptr;
  Counter* rejected_optimization_ = nullptr;
  Counter* optimizations_ = nullptr;
  Counter* optimization_ms_ = nullptr;
};

}  // namespace strata::slam
