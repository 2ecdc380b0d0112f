#include "tum_format.h"

#include <cinttypes>
#include <cmath>
#include <cstdio>

namespace strata::io {

std::string formatTumStamp(Time stamp) {
  // Split on the magnitude so that negative stamps print as "-0.500000000", not "0.-5...".
  const bool negative = stamp < 0;
  const std::uint64_t mag =
      negative ? static_cast<std::uint64_t>(-(stamp + 1)) + 1 : static_cast<std::uint64_t>(stamp);
  char buf[48];
  std::snprintf(buf, sizeof buf, "%s%" PRIu64 ".%09" PRIu64, negative ? "-" : "",
                mag / static_cast<std::uint64_t>(kNanosPerSecond),
                mag % static_cast<std::uint64_t>(kNanosPerSecond));
  return buf;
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
  return formatTumStamp(stamp) + buf;
}

}  // namespace strata::io
