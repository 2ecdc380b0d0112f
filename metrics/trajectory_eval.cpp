#include "trajectory_eval.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numeric>
#include <stdexcept>
#include <tuple>

#include "strata/error.h"

namespace strata::eval {

Alignment alignRigid(const std::vector<Eigen::Vector3d>& est,
                     const std::vector<Eigen::Vector3d>& gt) {
  if (est.size() != gt.size() || est.empty()) {
    throw std::invalid_argument("alignRigid needs two equally long, non-empty point sets");
  }
  const double n = static_cast<double>(est.size());
  Eigen::Vector3d mu_e = Eigen::Vector3d::Zero(), mu_g = Eigen::Vector3d::Zero();
  bool planar = true;
  for (std::size_t i = 0; i < est.size(); ++i) {
    mu_e += est[i];
    mu_g += gt[i];
    planar = planar && est[i].z() == 0.0 && gt[i].z() == 0.0;
  }
  mu_e /= n;
  mu_g /= n;
  Alignment a;
  a.planar = planar;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  if (planar) {
    // SE(2): the angle that maximises sum(g_i . R e_i) over centred points.
    double dot = 0.0, cross = 0.0;
    for (std::size_t i = 0; i < est.size(); ++i) {
      const Eigen::Vector3d e = est[i] - mu_e, g = gt[i] - mu_g;
      dot += e.x() * g.x() + e.y() * g.y();
      cross += e.x() * g.y() - e.y() * g.x();
    }
    rotation = Eigen::AngleAxisd(std::atan2(cross, dot), Eigen::Vector3d::UnitZ()).matrix();
  } else {
    // Umeyama: the cross-covariance's SVD, with S flipping the last axis if U V^T would reflect.
    Eigen::Matrix3d sigma = Eigen::Matrix3d::Zero();
    for (std::size_t i = 0; i < est.size(); ++i) {
      sigma += (gt[i] - mu_g) * (est[i] - mu_e).transpose();
    }
    sigma /= n;
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(sigma, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d s = Eigen::Matrix3d::Identity();
    if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0) s(2, 2) = -1.0;
    rotation = svd.matrixU() * s * svd.matrixV().transpose();
  }
  a.transform.linear() = rotation;
  a.transform.translation() = mu_g - rotation * mu_e;
  return a;
}

std::vector<std::pair<std::size_t, std::size_t>> associate(const std::vector<StampedPose>& est,
                                                           const std::vector<StampedPose>& gt,
                                                           Time max_dt) {
  // Candidates within the window of each estimated stamp, then the closest first.
  std::vector<std::tuple<Time, std::size_t, std::size_t>> candidates;
  for (std::size_t i = 0; i < est.size(); ++i) {
    auto it = std::lower_bound(gt.begin(), gt.end(), est[i].stamp - max_dt,
                               [](const StampedPose& p, Time s) { return p.stamp < s; });
    for (; it != gt.end() && it->stamp <= est[i].stamp + max_dt; ++it) {
      candidates.emplace_back(std::abs(it->stamp - est[i].stamp), i,
                              static_cast<std::size_t>(it - gt.begin()));
    }
  }
  std::sort(candidates.begin(), candidates.end());
  std::vector<bool> used_e(est.size(), false), used_g(gt.size(), false);
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  for (const auto& [dt, i, j] : candidates) {
    if (used_e[i] || used_g[j]) continue;
    used_e[i] = used_g[j] = true;
    pairs.emplace_back(i, j);
  }
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

AteResult evaluateAte(const std::vector<StampedPose>& estimate,
                      const std::vector<StampedPose>& ground_truth, Time max_dt) {
  AteResult r;
  r.estimate_poses = estimate.size();
  r.ground_truth_poses = ground_truth.size();
  const auto pairs = associate(estimate, ground_truth, max_dt);
  r.pairs = pairs.size();
  if (pairs.size() < 2) {
    throw InputError("only " + std::to_string(pairs.size()) +
                     " pose(s) of the estimate have a ground-truth stamp within " +
                     std::to_string(toSeconds(max_dt)) + " s; at least 2 are needed (--max-dt?)");
  }
  std::vector<Eigen::Vector3d> e, g;
  for (const auto& [i, j] : pairs) {
    e.push_back(estimate[i].pose.translation());
    g.push_back(ground_truth[j].pose.translation());
  }
  r.alignment = alignRigid(e, g);
  std::vector<double> errors;
  double ss = 0.0;
  for (std::size_t k = 0; k < e.size(); ++k) {
    const double d = (r.alignment.transform * e[k] - g[k]).norm();
    errors.push_back(d);
    ss += d * d;
  }
  r.rmse = std::sqrt(ss / static_cast<double>(errors.size()));
  r.mean = std::accumulate(errors.begin(), errors.end(), 0.0) / static_cast<double>(errors.size());
  r.max = *std::max_element(errors.begin(), errors.end());
  std::vector<double> sorted = errors;
  std::sort(sorted.begin(), sorted.end());
  const std::size_t m = sorted.size() / 2;
  r.median = sorted.size() % 2 == 1 ? sorted[m] : 0.5 * (sorted[m - 1] + sorted[m]);
  return r;
}

}  // namespace strata::eval
