#include "tum_trajectory.h"

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

#include "carmen_reader.h"
#include "strata/error.h"

namespace strata::drivers {

Pose2d TumPose::planar() const {
  const Eigen::Quaterniond& q = orientation;
  // Yaw of a ZYX Euler decomposition: the heading of the body's x axis in the plane.
  const double yaw = std::atan2(2.0 * (q.w() * q.z() + q.x() * q.y()),
                                1.0 - 2.0 * (q.y() * q.y() + q.z() * q.z()));
  return {position.x(), position.y(), normalizeAngle(yaw)};
}

std::vector<TumPose> loadTumTrajectory(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw InputError("cannot open trajectory '" + path.string() + "'");
  std::vector<TumPose> out;
  std::string line;
  std::size_t n = 0;
  while (std::getline(in, line)) {
    ++n;
    std::istringstream fields(line);
    std::vector<std::string> f;
    for (std::string w; fields >> w;) f.push_back(w);
    if (f.empty() || f.front().front() == '#') continue;
    const std::string where = path.string() + ":" + std::to_string(n) + ": ";
    if (f.size() != 8) {
      throw InputError(where + "expected 8 fields 't x y z qx qy qz qw', got " +
                       std::to_string(f.size()));
    }
    TumPose p;
    p.line = n;
    const std::optional<Time> t = parseCarmenStamp(f[0]);
    if (!t) throw InputError(where + "stamp '" + f[0] + "' is not a number");
    p.stamp = *t;
    double v[7];
    for (int i = 0; i < 7; ++i) {
      const std::string& s = f[i + 1];
      const char* b = s.data() + (s.front() == '+' ? 1 : 0);
      const auto r = std::from_chars(b, s.data() + s.size(), v[i]);
      if (r.ec != std::errc() || r.ptr != s.data() + s.size() || !std::isfinite(v[i])) {
        throw InputError(where + "field " + std::to_string(i + 2) + " '" + s +
                         "' is not a finite number");
      }
    }
    p.position = {v[0], v[1], v[2]};
    Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);  // Eigen takes w first; TUM writes it last
    if (q.norm() < 1e-9) throw InputError(where + "quaternion has zero norm");
    p.orientation = q.normalized();
    if (!out.empty() && p.stamp < out.back().stamp) {
      throw InputError(where + "stamp goes backwards (" + f[0] + " s after line " +
                       std::to_string(out.back().line) + ")");
    }
    out.push_back(p);
  }
  return out;
}

}  // namespace strata::drivers
