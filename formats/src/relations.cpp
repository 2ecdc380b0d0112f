#include "strata/formats/relations.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "strata/error.h"
#include "strata/formats/field_lines.h"
#include "strata/formats/time_text.h"

namespace strata::formats {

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

std::array<double, 6> xyzRpyOf(const Eigen::Isometry3d& pose) {
  // ZYX angles from R = Rz(yaw) Ry(pitch) Rx(roll): R(2,0) = -sin(pitch). Not Eigen's
  // eulerAngles(), whose first angle lies in [0, pi] and would turn a yaw of -1 rad into
  // (pi - 1, pi, pi).
  const Eigen::Matrix3d r = pose.linear();
  const double pitch = std::asin(std::clamp(-r(2, 0), -1.0, 1.0));
  const double roll = std::atan2(r(2, 1), r(2, 2));
  const double yaw = std::atan2(r(1, 0), r(0, 0));
  const Eigen::Vector3d t = pose.translation();
  return {t.x(), t.y(), t.z(), roll, pitch, yaw};
}

std::vector<Relation> readRelations(std::istream& in, const std::string& name) {
  std::vector<Relation> out;
  FieldLineReader f(in, name, 8, "t1 t2 x y z roll pitch yaw");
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

std::string formatRelationLine(const Relation& relation) {
  std::array<double, 6> v = xyzRpyOf(relation.delta);
  for (double& x : v) {
    if (std::abs(x) < 5e-7) x = 0.0;  // would print as "-0.000000"
  }
  char buf[160];
  std::snprintf(buf, sizeof buf, " %.6f %.6f %.6f %.6f %.6f %.6f", v[0], v[1], v[2], v[3], v[4],
                v[5]);
  return formatDecimalSeconds(relation.t1) + " " + formatDecimalSeconds(relation.t2) + buf;
}

}  // namespace strata::formats
