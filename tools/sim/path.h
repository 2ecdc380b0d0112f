// The robot's true motion along a scene's waypoints, and odometry corrupted by noise.
//
// Contract
// - Trajectory: the robot starts at waypoint 0 facing waypoint 1. For each next waypoint it
//   first turns in place (shortest way) at turn_rate until it faces the waypoint, then drives
//   straight at `speed` until it is there. It stops at the last waypoint. at(t) is the true
//   pose of base_link in the world at t seconds from the start (clamped to [0, duration()]).
// - sampleTimes(rate): k / rate for k = 0, 1, ... while k / rate <= duration().
// - OdometryModel: integrates the true relative motion between consecutive samples, corrupted
//   the way wheel odometry errs (a random walk, so that the error does not depend on the
//   sampling rate): with ds the distance driven and dth the angle turned in a step,
//     distance error ~ N(0, trans_sigma^2 * ds)               (trans_sigma m after 1 m)
//     heading error  ~ N(0, rot_sigma^2 * |dth| + drift^2 * ds)  (rot_sigma rad after 1 rad)
//   The first odometry pose is the true first pose, so odometry and ground truth share their
//   origin. Draws come from std::mt19937_64 seeded with the scene seed, through a polar Box-Muller
//   transform written here (std::normal_distribution differs between standard libraries), so
//   the same seed gives the same odometry everywhere.
#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include "scene.h"
#include "strata/geometry.h"

namespace strata::sim {

class Trajectory {
 public:
  explicit Trajectory(const PathConfig& path);
  double duration() const { return segments_.empty() ? 0.0 : segments_.back().t1; }
  Pose2d at(double t) const;
  std::vector<double> sampleTimes(double rate_hz) const;

 private:
  struct Segment {
    double t0, t1;
    Pose2d start;
    double v, w;  // forward speed or turn rate during the segment (one of them is zero)
  };
  std::vector<Segment> segments_;
};

// Standard normal draws from a 64-bit Mersenne Twister (polar Box-Muller, both outputs used).
class Gaussian {
 public:
  explicit Gaussian(std::uint64_t seed) : rng_(seed) {}
  double operator()();

 private:
  double uniform();  // in (0, 1)
  std::mt19937_64 rng_;
  bool have_spare_ = false;
  double spare_ = 0.0;
};

class OdometryModel {
 public:
  OdometryModel(const OdometryNoise& noise, const Pose2d& start, std::uint64_t seed);
  // Advances from the previous true pose to `truth`; returns the odometry pose.
  const Pose2d& step(const Pose2d& truth);
  const Pose2d& pose() const { return odom_; }

 private:
  OdometryNoise noise_;
  Pose2d last_truth_, odom_;
  Gaussian gauss_;
};

// Seeds for independent random streams derived from one scene seed (SplitMix64 finaliser,
// Steele, Lea and Flood, "Fast splittable pseudorandom number generators", OOPSLA 2014).
std::uint64_t mixSeed(std::uint64_t seed, std::uint64_t stream);

}  // namespace strata::sim
