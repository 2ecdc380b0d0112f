#include "strata/formats/tum.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "strata/error.h"
#include "strata/formats/field_lines.h"
#include "strata/formats/time_text.h"

namespace strata::formats {

Pose2d TumPose::planar() const {
  const Eigen::Quaterniond& q = orientation;
  const double yaw = std::atan2(2.0 * (q.w() * q.z() + q.x() * q.y()),
                                1.0 - 2.0 * (q.y() * q.y() + q.z() * q.z()));
  return {position.x(), position.y(), normalizeAngle(yaw)};
}

Eigen::Isometry3d TumPose::isometry() const {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = orientation.toRotationMatrix();
  t.translation() = position;
  return t;
}

std::vector<TumPose> readTumTrajectory(std::istream& in, const std::string& name,
                                       StampOrder order) {
  std::vector<TumPose> poses;
  FieldLineReader r(in, name, 8, "t x y z qx qy qz qw");
  while (r.next()) {
    TumPose p;
    p.line = r.line();
    p.stamp = r.stamp(0);
    p.position = {r.number(1), r.number(2), r.number(3)};
    const double qx = r.number(4), qy = r.number(5), qz = r.number(6), qw = r.number(7);
    const Eigen::Quaterniond q(qw, qx, qy, qz);  // Eigen takes w first; TUM writes it last
    if (!(q.norm() > 1e-9)) r.fail("the quaternion has zero norm");
    p.orientation = q.normalized();
    if (order == StampOrder::kNonDecreasing && !poses.empty() && p.stamp < poses.back().stamp) {
      r.fail("stamp goes backwards (" + formatDecimalSeconds(p.stamp) + " s after " +
             formatDecimalSeconds(poses.back().stamp) + " s on line " +
             std::to_string(poses.back().line) + ")");
    }
    poses.push_back(p);
  }
  return poses;
}

std::vector<TumPose> loadTumTrajectory(const std::filesystem::path& path, StampOrder order) {
  std::ifstream in(path);
  if (!in) throw InputError("cannot open trajectory '" + path.string() + "'");
  return readTumTrajectory(in, path.string(), order);
}

std::vector<StampedPose> loadSortedTrajectory(const std::filesystem::path& path) {
  const std::vector<TumPose> tum = loadTumTrajectory(path);
  std::vector<StampedPose> out;
  out.reserve(tum.size());
  for (const TumPose& p : tum) out.push_back({p.stamp, p.isometry()});
  std::stable_sort(out.begin(), out.end(),
                   [](const StampedPose& a, const StampedPose& b) { return a.stamp < b.stamp; });
  return out;
}

std::array<double, 4> tumQuaternion(double yaw) {
  const double half = 0.5 * normalizeAngle(yaw);
  return {0.0, 0.0, std::sin(half), std::cos(half)};
}

std::string formatTumLine(Time stamp, const Pose2d& pose) {
  const std::array<double, 4> q = tumQuaternion(pose.theta);
  char buf[160];
  std::snprintf(buf, sizeof buf, " %.6f %.6f %.6f %.9f %.9f %.9f %.9f", pose.x, pose.y, 0.0, q[0],
                q[1], q[2], q[3]);
  return formatDecimalSeconds(stamp) + buf;
}

}  // namespace strata::formats
