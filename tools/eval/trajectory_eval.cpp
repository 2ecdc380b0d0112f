#include "trajectory_eval.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <numeric>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include "strata/error.h"
#include "tum_format.h"

namespace strata::eval {
namespace {

// Mean and population standard deviation.
void meanStd(const std::vector<double>& v, double* mean, double* stddev, double* max) {
  *mean = *stddev = *max = 0.0;
  if (v.empty()) return;
  *mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  double ss = 0.0;
  for (const double x : v) ss += (x - *mean) * (x - *mean);
  *stddev = std::sqrt(ss / static_cast<double>(v.size()));
  *max = *std::max_element(v.begin(), v.end());
}

// Index of the pose whose stamp is nearest `t`, if within `tolerance`.
std::optional<std::size_t> findStamp(const std::vector<StampedPose>& poses, Time t,
                                     Time tolerance) {
  const auto it = std::lower_bound(poses.begin(), poses.end(), t,
                                   [](const StampedPose& p, Time s) { return p.stamp < s; });
  std::optional<std::size_t> best;
  Time best_dt = tolerance;
  if (it != poses.end() && it->stamp - t <= best_dt) {
    best = static_cast<std::size_t>(it - poses.begin());
    best_dt = it->stamp - t;
  }
  if (it != poses.begin() && t - std::prev(it)->stamp <= best_dt) {
    best = static_cast<std::size_t>(it - poses.begin()) - 1;
  }
  return best;
}

}  // namespace

std::vector<StampedPose> loadTrajectory(const std::filesystem::path& path) {
  const std::vector<io::TumPose> tum = io::loadTumTrajectory(path);
  std::vector<StampedPose> out;
  out.reserve(tum.size());
  for (const io::TumPose& p : tum) {
    StampedPose s;
    s.stamp = p.stamp;
    s.pose.linear() = p.orientation.toRotationMatrix();
    s.pose.translation() = p.position;
    out.push_back(s);
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const StampedPose& a, const StampedPose& b) { return a.stamp < b.stamp; });
  return out;
}

Eigen::Isometry3d poseFromXyzRpy(double x, double y, double z, double roll, double pitch,
                                 double yaw) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  t.translation() = Eigen::Vector3d(x, y, z);
  return t;
}

std::vector<Relation> readRelations(std::istream& in, const std::string& name) {
  std::vector<Relation> out;
  io::FieldLineReader f(in, name, 8, "t1 t2 x y z roll pitch yaw");
  while (f.next()) {
    Relation r;
    r.line = f.line();
    r.t1 = f.stamp(0);
    r.t2 = f.stamp(1);
    double v[6];
    for (int k = 0; k < 6; ++k) v[k] = f.number(k + 2);
    r.delta = poseFromXyzRpy(v[0], v[1], v[2], v[3], v[4], v[5]);
    out.push_back(r);
  }
  return out;
}

std::vector<Relation> loadRelations(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw InputError("cannot open relations file '" + path.string() + "'");
  return readRelations(in, path.string());
}

RelationsResult evaluateRelations(const std::vector<StampedPose>& estimate,
                                  const std::vector<Relation>& relations, Time tolerance) {
  RelationsResult r;
  r.relations = relations.size();
  for (const Relation& rel : relations) {
    const std::optional<std::size_t> i1 = findStamp(estimate, rel.t1, tolerance);
    const std::optional<std::size_t> i2 = findStamp(estimate, rel.t2, tolerance);
    if (!i1 || !i2) {
      ++r.unmatched;
      continue;
    }
    const Eigen::Isometry3d est = estimate[*i1].pose.inverse() * estimate[*i2].pose;
    const Eigen::Isometry3d err = rel.delta.inverse() * est;
    r.trans_errors.push_back(err.translation().norm());
    r.rot_errors.push_back(Eigen::AngleAxisd(err.rotation()).angle());
  }
  r.matched = r.trans_errors.size();
  meanStd(r.trans_errors, &r.trans_mean, &r.trans_std, &r.trans_max);
  meanStd(r.rot_errors, &r.rot_mean, &r.rot_std, &r.rot_max);
  return r;
}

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
