// Limits that more than one reader enforces (docs/fuzzing.md lists every reader's).
#pragma once

#include <cstddef>

namespace strata::formats {

// Beams in one scan: CARMEN lines (every count field) and ROS LaserScan messages. Far above
// any scanner (SICK LMS: 361-1081, Hokuyo UTM: 1081, a 3D lidar ring: a few thousand); a
// count above it is damage, not data.
inline constexpr std::size_t kMaxBeamsPerScan = std::size_t{1} << 20;

}  // namespace strata::formats
