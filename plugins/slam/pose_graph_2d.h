// PoseGraph2D: a planar pose graph, optimised with Ceres, that rejects the loop closures that
// disagree with the rest.
//
// Nodes are robot poses (x, y, theta in the map frame). An edge says "node b, seen from node a,
// is at `relative`", with a standard deviation per axis (translation in a's frame, rotation).
// Sequential edges come from the scan matcher between consecutive nodes; loop-closure edges
// from matching a scan against an older submap. This is the least-squares formulation of graph
// SLAM (Grisetti, Kümmerle, Stachniss and Burgard, "A tutorial on graph-based SLAM", IEEE ITS
// Magazine 2010; Lu and Milios 1997), with Cartographer's choice of a robust loss on the loop
// closures only (Hess, Kohler, Rapp and Andor, ICRA 2016, section V-C).
//
// Contract
// - addNode(initial) appends a node and returns its index; node 0 is held fixed (it defines the
//   map frame). addEdge() returns the edge's index. Edges refer to existing nodes.
// - optimize(options) runs Ceres (sparse normal Cholesky, one thread: the result does not
//   depend on the machine's cores) from the current node estimates, then the rejection rounds:
//   every active loop-closure edge whose squared Mahalanobis residual exceeds
//   options.rejection_chi2 is deactivated (the worst first, at most a quarter of the remaining
//   ones per round, so that one bad closure does not take its good neighbours with it while it
//   still bends the graph), and the graph is re-solved, until no edge exceeds the gate or
//   options.max_rejection_rounds is reached. Then every inactive closure (of this or an earlier
//   call) whose residual is within the gate at the solution is re-admitted, and the graph is
//   solved once more. Sequential edges are never rejected: they are the
//   backbone the closures are judged against. Returns what it did.
// - A loop-closure edge carries a Huber loss of scale options.huber_scale (in units of its
//   sigma): a closure that is off by a few sigma pulls linearly, not quadratically, while the
//   rejection rounds decide whether it stays.
// - squaredMahalanobis(edge) is the edge's residual at the current estimates, whitened by the
//   edge's information: the inverse of diag(sigma_xy^2, sigma_xy^2, sigma_theta^2) plus its
//   covariance.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include "strata/geometry.h"

namespace strata::slam {

enum class EdgeKind { kSequential, kLoopClosure };

struct PoseGraphEdge {
  int a = 0, b = 0;
  Pose2d relative;  // pose of b in a's frame
  double sigma_xy = 0.05;
  double sigma_theta = 0.01;
  // A match's own covariance (row-major over x, y, theta in a's frame), added to the diagonal
  // of the sigmas above: a corridor's match is loose along the corridor and the graph must know
  // it. Zeros: the sigmas alone.
  std::array<double, 9> covariance{};
  EdgeKind kind = EdgeKind::kSequential;
  bool active = true;
};

struct PoseGraphOptimizeOptions {
  int max_iterations = 30;
  double huber_scale = 2.0;      // sigmas
  // Huber scale of the sequential edges (sigmas); 0: plain least squares. A front end's bad match
  // is one sequential edge against every closure around it: with a robust loss it gives way.
  double sequential_huber_scale = 0.0;
  double rejection_chi2 = 16.3;  // chi-square, 3 dof, p = 0.001
  int max_rejection_rounds = 4;
};

struct PoseGraphOptimizeResult {
  int iterations = 0;       // Ceres iterations, all rounds
  int rejected = 0;         // loop closures deactivated (net of those re-admitted)
  int readmitted = 0;       // rejected closures (of any earlier call too) that came back
  double seconds = 0.0;     // wall time
  double final_cost = 0.0;  // Ceres' cost of the last round
  bool converged = true;    // false: a round ended without convergence
};

class PoseGraph2D {
 public:
  int addNode(const Pose2d& initial);
  int addEdge(const PoseGraphEdge& edge);

  std::size_t nodeCount() const { return nodes_.size(); }
  const Pose2d& node(int i) const { return nodes_[static_cast<std::size_t>(i)]; }
  void setNode(int i, const Pose2d& pose) { nodes_[static_cast<std::size_t>(i)] = pose; }
  const std::vector<PoseGraphEdge>& edges() const { return edges_; }

  PoseGraphOptimizeResult optimize(const PoseGraphOptimizeOptions& options);
  double squaredMahalanobis(const PoseGraphEdge& edge) const;

 private:
  // One Ceres solve over the active edges; returns iterations and fills cost / convergence.
  int solve(const PoseGraphOptimizeOptions& options, PoseGraphOptimizeResult& result);

  std::vector<Pose2d> nodes_;
  std::vector<PoseGraphEdge> edges_;
};

}  // namespace strata::slam
