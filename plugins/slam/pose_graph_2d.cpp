#include "pose_graph_2d.h"

#include <ceres/ceres.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <utility>

namespace strata::slam {

namespace {

template <typename T>
T wrapAngle(const T& a) {
  // a - 2 pi floor((a + pi) / 2 pi): differentiable almost everywhere, as Ceres needs.
  const T two_pi(2.0 * M_PI);
  return a - two_pi * ceres::floor((a + T(M_PI)) / two_pi);
}

// U with U^T U = the edge's information (the inverse of its covariance): U r is the whitened
// residual.
Eigen::Matrix3d sqrtInformation(const PoseGraphEdge& e) {
  Eigen::Matrix3d cov = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(
      e.covariance.data());
  cov = 0.5 * (cov + cov.transpose()).eval();
  cov.diagonal() += Eigen::Vector3d(e.sigma_xy * e.sigma_xy, e.sigma_xy * e.sigma_xy,
                                    e.sigma_theta * e.sigma_theta);
  const Eigen::Matrix3d information = cov.inverse();
  return information.llt().matrixU();
}

// Residual of one edge, whitened: U (R_a^T (t_b - t_a) - t_ab, wrap(theta_b - theta_a -
// theta_ab)).
struct EdgeResidual {
  EdgeResidual(const Pose2d& rel, const Eigen::Matrix3d& u)
      : x(rel.x), y(rel.y), theta(rel.theta), sqrt_info(u) {}

  template <typename T>
  bool operator()(const T* a, const T* b, T* r) const {
    const T c = ceres::cos(a[2]), s = ceres::sin(a[2]);
    const T dx = b[0] - a[0], dy = b[1] - a[1];
    const T e[3] = {c * dx + s * dy - T(x), -s * dx + c * dy - T(y),
                    wrapAngle(b[2] - a[2] - T(theta))};
    for (int i = 0; i < 3; ++i) {
      r[i] = T(sqrt_info(i, 0)) * e[0] + T(sqrt_info(i, 1)) * e[1] + T(sqrt_info(i, 2)) * e[2];
    }
    return true;
  }

  double x, y, theta;
  Eigen::Matrix3d sqrt_info;
};

}  // namespace

int PoseGraph2D::addNode(const Pose2d& initial) {
  nodes_.push_back(initial);
  return static_cast<int>(nodes_.size()) - 1;
}

int PoseGraph2D::addEdge(const PoseGraphEdge& edge) {
  edges_.push_back(edge);
  return static_cast<int>(edges_.size()) - 1;
}

double PoseGraph2D::squaredMahalanobis(const PoseGraphEdge& e) const {
  const Pose2d& a = node(e.a);
  const Pose2d& b = node(e.b);
  const Pose2d seen = a.inverse() * b;
  const Eigen::Vector3d r(seen.x - e.relative.x, seen.y - e.relative.y,
                          normalizeAngle(seen.theta - e.relative.theta));
  return (sqrtInformation(e) * r).squaredNorm();
}

int PoseGraph2D::solve(const PoseGraphOptimizeOptions& options, PoseGraphOptimizeResult& result) {
  if (nodes_.size() < 2) return 0;
  std::vector<double> state(nodes_.size() * 3);
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    state[3 * i] = nodes_[i].x;
    state[3 * i + 1] = nodes_[i].y;
    state[3 * i + 2] = nodes_[i].theta;
  }
  ceres::Problem::Options problem_options;
  // The loss functions are shared; the problem must not delete them once per block.
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  ceres::HuberLoss huber(options.huber_scale);
  ceres::HuberLoss sequential_huber(std::max(options.sequential_huber_scale, 1e-9));
  ceres::LossFunction* sequential_loss =
      options.sequential_huber_scale > 0.0 ? &sequential_huber : nullptr;
  for (const PoseGraphEdge& e : edges_) {
    if (!e.active) continue;
    auto* cost = new ceres::AutoDiffCostFunction<EdgeResidual, 3, 3, 3>(
        new EdgeResidual(e.relative, sqrtInformation(e)));
    problem.AddResidualBlock(cost, e.kind == EdgeKind::kLoopClosure ? &huber : sequential_loss,
                             &state[3 * static_cast<std::size_t>(e.a)],
                             &state[3 * static_cast<std::size_t>(e.b)]);
  }
  if (!problem.HasParameterBlock(&state[0])) return 0;
  problem.SetParameterBlockConstant(&state[0]);
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  so.max_num_iterations = options.max_iterations;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  so.function_tolerance = 1e-7;
  so.parameter_tolerance = 1e-9;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    nodes_[i] = {state[3 * i], state[3 * i + 1], normalizeAngle(state[3 * i + 2])};
  }
  result.final_cost = summary.final_cost;
  if (summary.termination_type != ceres::CONVERGENCE) result.converged = false;
  return static_cast<int>(summary.iterations.size());
}

PoseGraphOptimizeResult PoseGraph2D::optimize(const PoseGraphOptimizeOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  PoseGraphOptimizeResult result;
  result.iterations += solve(options, result);
  for (int round = 0; round < options.max_rejection_rounds; ++round) {
    std::vector<std::pair<double, std::size_t>> over;
    int active = 0;
    for (std::size_t i = 0; i < edges_.size(); ++i) {
      const PoseGraphEdge& e = edges_[i];
      if (e.kind != EdgeKind::kLoopClosure || !e.active) continue;
      ++active;
      const double m = squaredMahalanobis(e);
      if (m > options.rejection_chi2) over.emplace_back(m, i);
    }
    if (over.empty()) break;
    std::sort(over.begin(), over.end(), [](const auto& l, const auto& r) { return l > r; });
    const std::size_t drop =
        std::min(over.size(), static_cast<std::size_t>(std::max(1, active / 4)));
    for (std::size_t k = 0; k < drop; ++k) edges_[over[k].second].active = false;
    result.rejected += static_cast<int>(drop);
    result.iterations += solve(options, result);
  }
  // Re-admission: a closure dropped while a worse one still bent the graph may agree with the
  // graph once that one is gone. Every rejected closure within the gate at the solution comes
  // back (also those of earlier optimisations), and the graph is solved once more.
  int readmitted = 0;
  for (PoseGraphEdge& e : edges_) {
    if (e.kind == EdgeKind::kLoopClosure && !e.active &&
        squaredMahalanobis(e) <= options.rejection_chi2) {
      e.active = true;
      ++readmitted;
    }
  }
  if (readmitted > 0) {
    result.rejected -= std::min(result.rejected, readmitted);
    result.readmitted = readmitted;
    result.iterations += solve(options, result);
  }
  result.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace strata::slam
