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

}  // namespace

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
  summarize(r.trans_errors, &r.trans_mean, &r.trans_std, &r.trans_max);
  summarize(r.rot_errors, &r.rot_mean, &r.rot_std, &r.rot_max);
  return r;
}

}  // namespace strata::formats
