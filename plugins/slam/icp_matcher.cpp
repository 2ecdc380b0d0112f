#include "icp_matcher.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace strata::slam {

MatchResult IcpMatcher::match(const Points2d& points, const MotionPrior& prior,
                              const PointGrid2D& grid, const Points2d& map_normals,
                              double beam_spacing) const {
  std::vector<double> floors;
  if (beam_spacing > 0.0) {
    floors.reserve(points.size());
    for (const auto& p : points) {
      floors.push_back(std::max(options_.min_correspondence_distance, p.norm() * beam_spacing));
    }
  }
  // ICP from the prediction turned by +-restart_angle, ... +-count x restart_angle under
  // `under`; an accepted result with more inliers than `best` replaces it.
  auto tryTurns = [&](int count, const MotionPrior& under, MatchResult& best) {
    for (int i = 1; i <= count; ++i) {
      for (const double sign : {1.0, -1.0}) {
        Pose2d start = prior.prediction;
        start.theta = normalizeAngle(start.theta + sign * i * options_.restart_angle);
        MatchResult m = matchFrom(points, under, start, grid, map_normals, floors);
        if (m.ok && (!best.ok || m.score > best.score)) best = std::move(m);
      }
    }
  };
  MatchResult best = matchFrom(points, prior, prior.prediction, grid, map_normals, floors);
  // The starts span the prior's rotation: one sigma of it each way (at least start_angles, at
  // most restarts), so that a scan after a long turn (a sparse log) starts near its basin.
  const int starts = std::max(
      options_.start_angles,
      std::min(options_.restarts, static_cast<int>(prior.sigma_theta / options_.restart_angle)));
  tryTurns(starts, prior, best);
  if (best.ok) return best;
  // A broad rotation prior, not none: a corridor looks the same turned by pi.
  MotionPrior relaxed = prior;
  relaxed.sigma_theta = std::max(prior.sigma_theta, 1.0);
  tryTurns(options_.restarts, relaxed, best);
  if (!best.ok) best.pose = prior.prediction;
  return best;
}

MatchResult IcpMatcher::matchFrom(const Points2d& points, const MotionPrior& prior,
                                  const Pose2d& start, const PointGrid2D& grid,
                                  const Points2d& map_normals,
                                  const std::vector<double>& floors) const {
  MatchResult result;
  result.pose = prior.prediction;
  if (points.empty() || grid.empty()) {
    result.failure = "empty scan or map";
    return result;
  }
  const auto& map = grid.points();
  const double inv_d2 = 1.0 / (options_.huber_delta * options_.huber_delta);
  const Eigen::Vector3d wp(1.0 / (prior.sigma_xy * prior.sigma_xy),
                           1.0 / (prior.sigma_xy * prior.sigma_xy),
                           1.0 / (prior.sigma_theta * prior.sigma_theta));
  Pose2d pose = start;
  // The first gate reaches two sigma of the prior's translation, if farther (at most 1.5 m):
  // scans far apart start farther from their match.
  double gate = std::max(options_.max_correspondence_distance, std::min(1.5, 2.0 * prior.sigma_xy));
  Eigen::Matrix3d h = Eigen::Matrix3d::Identity();
  for (int it = 0; it < options_.max_iterations; ++it) {
    ++result.iterations;
    h.setZero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    const double c = std::cos(pose.theta), s = std::sin(pose.theta);
    int pairs = 0;
    for (std::size_t i = 0; i < points.size(); ++i) {
      const Eigen::Vector2d& p = points[i];
      const Eigen::Vector2d tp = pose * p;
      const int q = grid.nearest(tp, floors.empty() ? gate : std::max(gate, floors[i]));
      if (q < 0) continue;
      const Eigen::Vector2d& nq = map_normals[q];
      const double r = nq.dot(tp - map[q]);
      const double w =
          std::abs(r) <= options_.huber_delta ? 1.0 : options_.huber_delta / std::abs(r);
      const Eigen::Vector3d j(nq.x(), nq.y(),
                              nq.x() * (-s * p.x() - c * p.y()) + nq.y() * (c * p.x() - s * p.y()));
      h += (w * inv_d2) * j * j.transpose();
      g += (w * inv_d2 * r) * j;
      ++pairs;
    }
    if (pairs < 3) {
      result.failure = "no correspondences";
      return result;
    }
    h += wp.asDiagonal();
    g += Eigen::Vector3d(wp[0] * (pose.x - prior.prediction.x),
                         wp[1] * (pose.y - prior.prediction.y),
                         wp[2] * normalizeAngle(pose.theta - prior.prediction.theta));
    const Eigen::Vector3d delta = -h.ldlt().solve(g);
    pose = {pose.x + delta[0], pose.y + delta[1], normalizeAngle(pose.theta + delta[2])};
    const bool small = delta.head<2>().norm() < options_.translation_epsilon &&
                       std::abs(delta[2]) < options_.rotation_epsilon;
    const bool gate_final = gate <= options_.min_correspondence_distance;
    if (small && gate_final) break;
    gate = std::max(options_.min_correspondence_distance, gate * options_.gate_shrink);
  }

  // Acceptance under the final gate.
  int inliers = 0;
  double sum_r2 = 0.0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector2d tp = pose * points[i];
    const int q =
        grid.nearest(tp, floors.empty() ? options_.min_correspondence_distance : floors[i]);
    if (q < 0) continue;
    const double r = map_normals[q].dot(tp - map[q]);
    if (std::abs(r) <= options_.inlier_distance) {
      ++inliers;
      sum_r2 += r * r;
    }
  }
  result.score = static_cast<double>(inliers) / static_cast<double>(points.size());
  if (result.score < options_.min_inlier_fraction) {
    result.failure = "inlier fraction below min_inlier_fraction";
    return result;
  }
  if (options_.max_prior_sigmas > 0.0) {
    const double dxy =
        std::hypot(pose.x - prior.prediction.x, pose.y - prior.prediction.y) / prior.sigma_xy;
    const double dt =
        std::abs(normalizeAngle(pose.theta - prior.prediction.theta)) / prior.sigma_theta;
    if (dxy > options_.max_prior_sigmas || dt > options_.max_prior_sigmas) {
      result.failure = "pose outside the motion prior";
      return result;
    }
  }
  // h is in units of huber_delta^-2; rescale to the inliers' residual variance.
  const double variance = std::max(sum_r2 / std::max(1, inliers - 3), 1e-8);
  result.covariance =
      covarianceFrom(Eigen::Matrix3d(h * (options_.huber_delta * options_.huber_delta / variance)));
  result.pose = pose;
  result.ok = true;
  return result;
}

}  // namespace strata::slam
