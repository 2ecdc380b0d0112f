// Helpers of the slam tests: a synthetic 2D world with ray-cast scans, running a stage on a
// message sequence under StageRunner (strata/testing.h), and scoring a run with the relations
// metric of Kummerle et al., "On measuring the accuracy of SLAM algorithms", Autonomous Robots
// 27(4), 2009 (strata/formats/relations_metric.h: the same code as `strata eval traj`).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iterator>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "carmen_driver.h"
#include "pose_graph_stage.h"
#include "rosbag_driver.h"
#include "scan_matching_stage.h"
#include "strata/formats/relations.h"
#include "strata/formats/relations_metric.h"
#include "strata/geometry.h"
#include "strata/messages.h"
#include "strata/stage.h"
#include "strata/testing.h"

namespace strata::slam::testing {

// A world of line segments.
struct Segment {
  Eigen::Vector2d a, b;
};

// A 10 m x 7 m room with an L-shaped inner wall, two pillars and a box: enough structure in
// every direction that a scan pins all three pose components.
inline std::vector<Segment> roomWorld() {
  std::vector<Segment> w;
  auto box = [&w](double x0, double y0, double x1, double y1) {
    w.push_back({{x0, y0}, {x1, y0}});
    w.push_back({{x1, y0}, {x1, y1}});
    w.push_back({{x1, y1}, {x0, y1}});
    w.push_back({{x0, y1}, {x0, y0}});
  };
  box(-5.0, -3.5, 5.0, 3.5);
  w.push_back({{-2.0, 1.0}, {1.5, 1.0}});
  w.push_back({{1.5, 1.0}, {1.5, 2.5}});
  box(2.5, -2.0, 2.9, -1.6);
  box(-3.4, -2.2, -3.1, -1.9);
  box(-1.0, -3.5, 0.2, -2.6);
  return w;
}

// A scan of `beams` beams over [-fov/2, fov/2] from `pose` (laser at the base), exact ranges
// plus Gaussian noise from `noise` (0 for none; a simple LCG keeps tests deterministic).
inline msg::LaserScan castScan(const std::vector<Segment>& world, const Pose2d& pose, int beams,
                               double fov, double range_max, double noise = 0.0,
                               unsigned seed = 1) {
  msg::LaserScan scan;
  scan.header.frame_id = "base_laser";
  scan.angle_min = static_cast<float>(-fov / 2);
  scan.angle_increment = static_cast<float>(fov / (beams - 1));
  scan.range_min = 0.0f;
  scan.range_max = static_cast<float>(range_max);
  unsigned state = seed * 2654435761u + 1u;
  auto gauss = [&state]() {
    double s = 0;  // Irwin-Hall: sum of 12 uniforms minus 6 is close to a standard normal
    for (int i = 0; i < 12; ++i) {
      state = state * 1664525u + 1013904223u;
      s += (state >> 8) / 16777216.0;
    }
    return s - 6.0;
  };
  const Eigen::Vector2d o(pose.x, pose.y);
  for (int i = 0; i < beams; ++i) {
    const double a = pose.theta + scan.angle_min + i * static_cast<double>(scan.angle_increment);
    const Eigen::Vector2d d(std::cos(a), std::sin(a));
    double best = std::numeric_limits<double>::infinity();
    for (const auto& s : world) {
      const Eigen::Vector2d e = s.b - s.a;
      const double den = d.x() * e.y() - d.y() * e.x();
      if (std::abs(den) < 1e-12) continue;
      const Eigen::Vector2d w = s.a - o;
      const double t = (w.x() * e.y() - w.y() * e.x()) / den;
      const double u = (w.x() * d.y() - w.y() * d.x()) / den;
      if (t > 0 && u >= 0 && u <= 1) best = std::min(best, t);
    }
    const double r = best < range_max ? best + noise * gauss() : range_max;
    scan.ranges.push_back(static_cast<float>(r));
  }
  return scan;
}

// A message and the input port it goes to ("scan" or "odom").
struct Delivery {
  std::string port;
  MessagePtr message;
};

// Runs a stage the way the runtime does: each delivery to process() on its port, then finish().
// Returns the poses emitted, in order.
inline std::vector<Ptr<msg::Pose2D>> runStage(strata::testing::StageRunner& runner,
                                              const std::vector<Delivery>& deliveries) {
  for (const auto& d : deliveries) {
    if (d.port == ScanMatchingStage::kScan.name) {
      runner.push(ScanMatchingStage::kScan,
                  std::static_pointer_cast<const msg::LaserScan>(d.message));
    } else {
      runner.push(ScanMatchingStage::kOdom,
                  std::static_pointer_cast<const msg::Odometry>(d.message));
    }
  }
  runner.finish();
  return runner.outputs(ScanMatchingStage::kPose);
}

// Feeds a front end's run into a slam.pose_graph runner, as the runtime would (scan i, then
// the front end's pose i), and finishes it. Returns the graph's final trajectory as poses
// (empty if it emitted none).
// feedBackEnd() does the feeding alone, without finish(): the graph as it stands before its
// final optimisation.
// The deliveries as a network or a recorder that reorders them might hand them on: each held
// until the newest stamp so far is a pseudo-random 0 .. `window` past it (the perturbation of
// perturb.laser_odom's shuffle_window, without the stage), then passed on by that time.
inline std::vector<Delivery> shuffledWithin(const std::vector<Delivery>& deliveries, Time window) {
  std::vector<std::pair<std::pair<Time, std::size_t>, Delivery>> keyed;
  Time newest = std::numeric_limits<Time>::min();
  std::minstd_rand random(7);  // the same sequence on every platform
  for (std::size_t i = 0; i < deliveries.size(); ++i) {
    newest = std::max(newest, deliveries[i].message->header.stamp);
    const Time hold = static_cast<Time>(random() % 11) * (window / 10);
    keyed.push_back({{newest + hold, i}, deliveries[i]});
  }
  std::sort(keyed.begin(), keyed.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<Delivery> out;
  for (auto& k : keyed) out.push_back(std::move(k.second));
  return out;
}

inline void feedBackEnd(strata::testing::StageRunner& graph,
                        const std::vector<Delivery>& deliveries,
                        const std::vector<Ptr<msg::Pose2D>>& frontend) {
  std::size_t i = 0;
  for (const auto& d : deliveries) {
    if (d.port != ScanMatchingStage::kScan.name || i >= frontend.size()) continue;
    graph.push(PoseGraphStage::kScan, std::static_pointer_cast<const msg::LaserScan>(d.message));
    graph.push(PoseGraphStage::kPoseIn, frontend[i++]);
  }
}

inline std::vector<Ptr<msg::Pose2D>> runBackEnd(strata::testing::StageRunner& graph,
                                                const std::vector<Delivery>& deliveries,
                                                const std::vector<Ptr<msg::Pose2D>>& frontend) {
  feedBackEnd(graph, deliveries, frontend);
  graph.finish();
  std::vector<Ptr<msg::Pose2D>> out;
  const auto trajectories = graph.outputs(PoseGraphStage::kTrajectory);
  if (trajectories.empty()) return out;
  for (const auto& n : trajectories.back()->nodes) {
    auto p = std::make_shared<msg::Pose2D>();
    p->header.stamp = n.stamp;
    p->header.frame_id = "map";
    p->pose = n.pose;
    out.push_back(std::move(p));
  }
  return out;
}

// Plays a driver to its end under StageRunner with `params`; returns what it emitted on its
// scan and odom ports, in order. `unwired` names its other outputs (left unconnected).
template <class Driver>
std::vector<Delivery> playDriver(nlohmann::json params, std::set<std::string> unwired) {
  strata::testing::StageRunner::Options options;
  options.unconnected = std::move(unwired);
  auto runner = strata::testing::StageRunner::of<Driver>(std::move(params), std::move(options));
  runner.produceAll();
  runner.finish();
  std::vector<Delivery> out;
  for (const auto& e : runner.emitted()) {
    if (e.port == Driver::kScan.name || e.port == Driver::kOdom.name) {
      out.push_back({e.port, e.message});
    }
  }
  return out;
}

// The scans and odometry of a CARMEN log through driver.carmen, as pipelines/mit_csail_slam.yaml
// reads it: the front laser, odometry from the laser lines (MIT CSAIL has no ODOM lines).
inline std::vector<Delivery> readCarmen(const std::string& path) {
  return playDriver<drivers::CarmenDriver>(
      {{"path", path}, {"laser", "front"}, {"odom_from_laser", true}}, {});
}

// The scans and odometry of a ROS bag (the Intel log), in bag order, through driver.rosbag.
inline std::vector<Delivery> readRosbag(const std::string& path) {
  return playDriver<drivers::RosbagDriver>(
      {{"path", path}}, {drivers::RosbagDriver::kImage.name, drivers::RosbagDriver::kTf.name});
}

// The two benchmark logs, each read once per binary (the paths are the slam tests' compile
// definitions), and the skip of a test whose data is absent.
#ifdef STRATA_MIT_CSAIL_CLF
inline const std::vector<Delivery>& mitCsailLog() {
  static const std::vector<Delivery> d = readCarmen(STRATA_MIT_CSAIL_CLF);
  return d;
}
#endif
#ifdef STRATA_INTEL_BAG
inline const std::vector<Delivery>& intelLog() {
  static const std::vector<Delivery> d = readRosbag(STRATA_INTEL_BAG);
  return d;
}
#endif
#define SKIP_WITHOUT(path) \
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "data not found: " << (path)

// The relations metric of the SLAM figures: formats::evaluateRelations, the code behind
// `strata eval traj EST GT.relations`, with the CLI's default 1 ms stamp tolerance, over every
// relation and over those less than 60 s apart ("local": no loop between them).
struct RelationsScore {
  formats::RelationsResult all;
  formats::RelationsResult local;
};

constexpr Time kRelationsTolerance = kNanosPerSecond / 1000;
constexpr Time kLocalSpan = 60 * kNanosPerSecond;

inline formats::StampedPose stampedPose(Time stamp, const Pose2d& pose) {
  return {stamp, formats::poseFromXyzRpy(pose.x, pose.y, 0.0, 0.0, 0.0, pose.theta)};
}

// `trajectory` in any order (sorted here, stably, as formats::loadSortedTrajectory sorts a file).
// interpolate_gap: see formats::evaluateRelations (0: off).
inline RelationsScore scoreRelations(std::vector<formats::StampedPose> trajectory,
                                     const std::string& relations_path, Time interpolate_gap = 0) {
  std::stable_sort(trajectory.begin(), trajectory.end(),
                   [](const auto& a, const auto& b) { return a.stamp < b.stamp; });
  const std::vector<formats::Relation> relations = formats::loadRelations(relations_path);
  std::vector<formats::Relation> local;
  std::copy_if(relations.begin(), relations.end(), std::back_inserter(local),
               [](const formats::Relation& r) { return std::abs(r.t2 - r.t1) < kLocalSpan; });
  return {formats::evaluateRelations(trajectory, relations, kRelationsTolerance, interpolate_gap),
          formats::evaluateRelations(trajectory, local, kRelationsTolerance, interpolate_gap)};
}

inline std::vector<formats::StampedPose> trajectoryOf(const std::vector<Ptr<msg::Pose2D>>& poses) {
  std::vector<formats::StampedPose> out;
  for (const auto& p : poses) out.push_back(stampedPose(p->header.stamp, p->pose));
  return out;
}

}  // namespace strata::slam::testing
