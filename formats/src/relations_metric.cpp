#include "strata/formats/relations_metric.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <numeric>
#include <optional>

namespace strata::formats {
namespace {

// Mean, population standard deviation and maximum; all 0 for no values.
void summarize(const std::vector<double>& v, double* mean, double* stddev, double* max) {
  *mean = *stddev = *max = 0.0;
  if (v.empty()) return;
  *mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  double ss = 0.0;
  for (const double x : v) ss += (x - *mean) * (x - *mean);
  *stddev = std::sqrt(ss / static_cast<double>(v.size()));
  *max = *std::max_element(v.begin(), v.end());
}

// Index of the pose whose stamp is nearest `t`, if within `tolerance`; of two equally near,
// the earlier.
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

// The pose at `t`: the nearest within `tolerance`, else (gap > 0) interpolated between the poses
// around t if they are at most `gap` apart.
std::optional<Eigen::Isometry3d> poseAt(const std::vector<StampedPose>& poses, Time t,
                                        Time tolerance, Time gap) {
  if (const auto i = findStamp(poses, t, tolerance)) return poses[*i].pose;
  if (gap <= 0) return std::nullopt;
  const auto it = std::lower_bound(poses.begin(), poses.end(), t,
                                   [](const StampedPose& p, Time s) { return p.stamp < s; });
  if (it == poses.begin() || it == poses.end()) return std::nullopt;
  const StampedPose& a = *std::prev(it);
  const StampedPose& b = *it;
  if (b.stamp - a.stamp > gap || b.stamp <= a.stamp) return std::nullopt;
  const double f = static_cast<double>(t - a.stamp) / static_cast<double>(b.stamp - a.stamp);
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.translation() = (1.0 - f) * a.pose.translation() + f * b.pose.translation();
  out.linear() = Eigen::Quaterniond(a.pose.rotation())
                     .slerp(f, Eigen::Quaterniond(b.pose.rotation()))
                     .toRotationMatrix();
  return out;
}

}  // namespace

RelationsResult evaluateRelations(const std::vector<StampedPose>& estimate,
                                  const std::vector<Relation>& relations, Time tolerance,
                                  Time interpolate_gap) {
  RelationsResult r;
  r.relations = relations.size();
  for (const Relation& rel : relations) {
    const auto p1 = poseAt(estimate, rel.t1, tolerance, interpolate_gap);
    const auto p2 = poseAt(estimate, rel.t2, tolerance, interpolate_gap);
    if (!p1 || !p2) {
      ++r.unmatched;
      continue;
    }
    const Eigen::Isometry3d est = p1->inverse() * *p2;
    const Eigen::Isometry3d err = rel.delta.inverse() * est;
    r.trans_errors.push_back(err.translation().norm());
    r.rot_errors.push_back(Eigen::AngleAxisd(err.rotation()).angle());
  }
  r.matched = r.trans_errors.size();
  summarize(r.trans_errors, &r.trans_mean, &r.trans_std, &r.trans_max);
  summarize(r.rot_errors, &r.rot_mean, &r.rot_std, &r.rot_max);
  return r;
}

}  // namespace strata::formats
