// The simulated 2D laser scanner: exact ray casting in the laser plane.
//
// Contract
// - The laser sits at the robot's origin, `height` above the floor, beams in the robot's x-y
//   plane. Beam i points at startAngle() + i * step in the robot frame (counter-clockwise,
//   REP 103), i = 0 .. beams() - 1.
// - A beam hits a box whose z range contains the laser height (min.z <= h <= max.z); its true
//   range is the exact distance to the first box face it crosses (2D slab intersection,
//   Kay and Kajiya, "Ray tracing complex scenes", SIGGRAPH 1986). A beam that hits nothing
//   within max_range reads max_range (a max-range miss, as real scanners report).
// - Triangles (the calibration board, scene.h Triangle), passed per scan: a beam is the 3D ray
//   from the laser along its bearing in the plane z = height, and its range to a triangle the
//   exact ray parameter of Moeller and Trumbore ("Fast, minimum storage ray/triangle
//   intersection", JGT 1997), from either side; the nearest of boxes and triangles counts. A
//   triangle in the laser plane itself (the beam grazing it) is not hit. Without triangles the
//   ranges are exactly those of the boxes alone.
// - Noise: a hit reads true + N(0, range_sigma^2), clamped to [0, max_range); misses stay
//   exactly max_range. With range_sigma 0 the readings are the analytic distances.
#pragma once

#include <vector>

#include "path.h"
#include "scene.h"

namespace strata::sim {

class LaserSim {
 public:
  explicit LaserSim(const Scene& scene);
  // True range of one ray from (x, y) along `angle` (world frame): max_range on a miss.
  double cast(double x, double y, double angle, const std::vector<Triangle>& triangles = {}) const;
  // All beams from `pose` (true pose of the robot); `noise` may be null for exact ranges.
  std::vector<float> scan(const Pose2d& pose, Gaussian* noise,
                          const std::vector<Triangle>& triangles = {}) const;
  const LaserConfig& config() const { return laser_; }

 private:
  struct Rect {
    double x0, y0, x1, y1;
  };
  std::vector<Rect> rects_;
  LaserConfig laser_;
};

}  // namespace strata::sim
