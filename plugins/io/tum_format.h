// The TUM trajectory format (Sturm et al., RGB-D benchmark): one pose per line,
//   timestamp tx ty tz qx qy qz qw
// timestamp in seconds, position in metres, orientation as a unit quaternion (Hamilton,
// scalar last). Lines starting with '#' are comments.
//
// Contract
// - formatTumStamp() prints a Time (int64 ns) as seconds with exactly 9 decimals, from the
//   integer, so no nanosecond is lost to floating point (1121707553.943463000).
// - tumQuaternion(yaw) is the rotation about +z by yaw (REP 103: counter-clockwise), with the
//   angle first wrapped to [-pi, pi) so that qw >= 0: (0, 0, sin(yaw/2), cos(yaw/2)).
// - formatTumLine() prints a planar pose as a TUM line (z = 0) without the newline:
//   position with 6 decimals (micrometres), quaternion with 9.
#pragma once

#include <array>
#include <string>

#include "strata/geometry.h"
#include "strata/message.h"

namespace strata::io {

std::string formatTumStamp(Time stamp);

// {qx, qy, qz, qw}
std::array<double, 4> tumQuaternion(double yaw);

std::string formatTumLine(Time stamp, const Pose2d& pose);

}  // namespace strata::io
