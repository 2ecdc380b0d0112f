#include "capture.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include "laser.h"
#include "render.h"
#include "strata/error.h"
#include "strata/formats/time_text.h"

namespace strata::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;

std::string fmt(double v, const char* format = "%.4g") {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

// board.yaml's numbers: 12 significant digits, no "-0".
std::string num(double v) { return fmt(std::abs(v) < 1e-15 ? 0.0 : v, "%.12g"); }

std::string vec(const Eigen::Vector3d& v) {
  return "[" + num(v.x()) + ", " + num(v.y()) + ", " + num(v.z()) + "]";
}

// Where segment p-q crosses z = 0 strictly between its ends.
bool crossLaserPlane(const Eigen::Vector3d& p, const Eigen::Vector3d& q, Eigen::Vector3d& out) {
  if (!((p.z() < 0.0 && q.z() > 0.0) || (p.z() > 0.0 && q.z() < 0.0))) return false;
  const double t = p.z() / (p.z() - q.z());
  out = p + t * (q - p);
  out.z() = 0.0;  // exactly in the plane
  return true;
}

// Whether segment p-q passes through an axis-aligned box, ends excluded (slab clipping).
bool segmentHitsBox(const Eigen::Vector3d& p, const Eigen::Vector3d& q, const Box& box) {
  double t0 = 1e-9, t1 = 1.0 - 1e-9;
  const Eigen::Vector3d d = q - p;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < 1e-15) {
      if (p[k] < box.min[k] || p[k] > box.max[k]) return false;
      continue;
    }
    double ta = (box.min[k] - p[k]) / d[k], tb = (box.max[k] - p[k]) / d[k];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

Eigen::Isometry3d laserInWorld(const Scene& scene) {
  const Pose2d robot = captureRobotPose(scene);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::AngleAxisd(robot.theta, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  t.translation() = Eigen::Vector3d(robot.x, robot.y, scene.laser.height);
  return t;
}

// A uniform double in [0, 1) from the top 53 bits (std::uniform_real_distribution differs
// between standard libraries).
double uniform01(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0);
}

double draw(std::mt19937_64& rng, const Range& r) { return r.lo + uniform01(rng) * (r.hi - r.lo); }

}  // namespace

std::array<Eigen::Vector3d, 3> boardVertices(const BoardConfig& b) {
  const double half = 0.5 * b.base;
  if (b.apex_up) {
    return {Eigen::Vector3d(0, 0, b.height), Eigen::Vector3d(0, half, 0),
            Eigen::Vector3d(0, -half, 0)};
  }
  return {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0, half, b.height),
          Eigen::Vector3d(0, -half, b.height)};
}

Eigen::Isometry3d laserToBoard(const Scene& scene, const BoardPose& pose) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = (Eigen::AngleAxisd(pose.yaw, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(pose.tilt, Eigen::Vector3d::UnitY()))
                   .toRotationMatrix();
  t.translation() =
      Eigen::Vector3d(pose.distance, pose.lateral, pose.elevation - scene.laser.height);
  return t;
}

Pose2d captureRobotPose(const Scene& scene) {
  const auto& wp = scene.path.waypoints;
  if (wp.size() < 2) return {0.0, 0.0, 0.0};
  return {wp[0].x(), wp[0].y(), std::atan2(wp[1].y() - wp[0].y(), wp[1].x() - wp[0].x())};
}

BoardPlacement placeBoard(const Scene& scene, const BoardPose& pose) {
  BoardPlacement p;
  p.laser_to_board = laserToBoard(scene, pose);
  const auto v = boardVertices(scene.calibration.board);
  p.a = p.laser_to_board * v[0];
  p.b = p.laser_to_board * v[1];
  p.c = p.laser_to_board * v[2];
  p.has_e = crossLaserPlane(p.a, p.b, p.e);
  p.has_f = crossLaserPlane(p.a, p.c, p.f);
  const Eigen::Isometry3d camera_to_laser = laserToCamera(scene.camera).inverse();
  const Eigen::Vector3d corners[3] = {p.a, p.b, p.c};
  for (int k = 0; k < 3; ++k) {
    p.in_front[k] = projectToImage(scene.camera, camera_to_laser * corners[k], p.pixel[k]);
  }
  return p;
}

std::string placementProblem(const Scene& scene, const BoardPose& pose) {
  const BoardPlacement p = placeBoard(scene, pose);
  const LaserConfig& laser = scene.laser;
  static const char* kName[3] = {"A", "B", "C"};

  // The laser plane across both slanted sides.
  const struct {
    bool has;
    const Eigen::Vector3d& from;
    const Eigen::Vector3d& to;
    const char* side;
  } sides[2] = {{p.has_e, p.a, p.b, "AB"}, {p.has_f, p.a, p.c, "AC"}};
  for (const auto& s : sides) {
    if (!s.has) {
      const double h0 = s.from.z() + laser.height, h1 = s.to.z() + laser.height;
      return "the laser plane (" + fmt(laser.height) +
             " m above the floor) misses the board's side " + s.side + ", which runs from " +
             fmt(std::min(h0, h1)) + " to " + fmt(std::max(h0, h1)) + " m";
    }
  }
  // E and F where the scanner sees them, with enough beams between them.
  const double be = std::atan2(p.e.y(), p.e.x()), bf = std::atan2(p.f.y(), p.f.x());
  const Eigen::Vector3d ef[2] = {p.e, p.f};
  const double bearing[2] = {be, bf};
  for (int k = 0; k < 2; ++k) {
    const char* name = k == 0 ? "E" : "F";
    if (std::abs(bearing[k]) > 0.5 * laser.fov + 1e-9) {
      return std::string("the laser crosses the board at ") + name + ", bearing " +
             fmt(bearing[k] / kDeg) + " deg, outside the scanner's field of view";
    }
    if (ef[k].norm() >= laser.max_range) {
      return std::string("the laser crosses the board at ") + name + ", " + fmt(ef[k].norm()) +
             " m away, beyond max_range " + fmt(laser.max_range) + " m";
    }
  }
  const double lo = std::min(be, bf), hi = std::max(be, bf);
  int beams = 0;
  for (int i = 0; i < laser.beams(); ++i) {
    const double a = laser.startAngle() + i * laser.step;
    beams += a > lo && a < hi;
  }
  if (beams < kMinBoardBeams) {
    return "only " + std::to_string(beams) + " laser beam" + (beams == 1 ? "" : "s") +
           " fall between E and F (at least " + std::to_string(kMinBoardBeams) + " needed)";
  }
  const Pose2d robot = captureRobotPose(scene);
  const LaserSim boxes(scene);
  const Eigen::Vector3d mid = 0.5 * (p.e + p.f);
  for (const Eigen::Vector3d& q : {p.e, p.f, mid}) {
    const double r = boxes.cast(robot.x, robot.y, robot.theta + std::atan2(q.y(), q.x()));
    if (r < q.norm()) return "a box is nearer to the laser than the board along its beams";
  }

  // The whole triangle in the left image.
  for (int k = 0; k < 3; ++k) {
    if (!p.in_front[k]) {
      return std::string("corner ") + kName[k] + " is not in front of the left camera";
    }
    const Eigen::Vector2d& px = p.pixel[k];
    if (px.x() < kImageMargin || px.x() > scene.camera.width - 1 - kImageMargin ||
        px.y() < kImageMargin || px.y() > scene.camera.height - 1 - kImageMargin) {
      return std::string("corner ") + kName[k] + " falls outside the left image, at pixel (" +
             fmt(px.x(), "%.1f") + ", " + fmt(px.y(), "%.1f") + ") of " +
             std::to_string(scene.camera.width) + " x " + std::to_string(scene.camera.height);
    }
  }
  const Eigen::Isometry3d camera_in_laser = laserToCamera(scene.camera);
  const Eigen::Vector3d normal = p.laser_to_board.linear().col(0);
  const Eigen::Vector3d sight = (p.a + p.b + p.c) / 3.0 - camera_in_laser.translation();
  if (std::abs(normal.dot(sight)) < 0.1 * sight.norm()) {
    return "the left camera sees the board nearly edge-on";
  }
  const Eigen::Isometry3d world = laserInWorld(scene);
  const Eigen::Vector3d cam = world * camera_in_laser.translation();
  const Eigen::Vector3d corners[3] = {p.a, p.b, p.c};
  for (const Box& box : scene.boxes) {
    for (int k = 0; k < 3; ++k) {
      if (segmentHitsBox(cam, world * corners[k], box)) {
        return "box '" + box.name + "' hides corner " + kName[k] + " from the left camera";
      }
    }
  }
  return "";
}

std::vector<BoardPose> capturePoses(const Scene& scene) {
  const CalibrationConfig& cal = scene.calibration;
  if (!cal.random) return cal.poses;
  std::mt19937_64 rng(mixSeed(scene.seed, kBoardPoseStream));
  std::vector<BoardPose> poses;
  for (int i = 0; i < cal.count; ++i) {
    std::string why;
    bool found = false;
    BoardPose p;
    for (int k = 0; k < kMaxDraws && !found; ++k) {
      // A distance is kept for a while: near poses fit the view less often, and redrawing it
      // with the rest would crowd the poses at the far end of the range.
      if (k % kDrawsPerDistance == 0) p.distance = draw(rng, cal.distance);
      p.lateral = draw(rng, cal.lateral);
      p.yaw = draw(rng, cal.yaw);
      p.tilt = draw(rng, cal.tilt);
      p.elevation = draw(rng, cal.elevation);
      why = placementProblem(scene, p);
      if (why.empty()) {
        poses.push_back(p);
        found = true;
      }
    }
    if (!found) {
      throw InputError("calibration.poses: no valid board pose in " + std::to_string(kMaxDraws) +
                       " random draws for pose " + std::to_string(i) + " (seed " +
                       std::to_string(scene.seed) + "); the last: " + why + "; narrow the ranges");
    }
  }
  return poses;
}

Triangle boardTriangle(const Scene& scene, const BoardPose& pose) {
  const Eigen::Isometry3d t = laserInWorld(scene) * laserToBoard(scene, pose);
  const auto v = boardVertices(scene.calibration.board);
  Triangle tri;
  tri.a = t * v[0];
  tri.b = t * v[1];
  tri.c = t * v[2];
  tri.texture = scene.calibration.board.texture;
  tri.origin = t.translation();
  tri.s_axis = t.linear().col(1);
  tri.t_axis = t.linear().col(2);
  tri.seed = mixSeed(scene.seed, kBoardTextureStream);
  return tri;
}

std::string formatBoardYaml(const Scene& scene, const std::vector<BoardPose>& poses,
                            const std::vector<std::int64_t>& stamps) {
  const CalibrationConfig& cal = scene.calibration;
  const BoardConfig& b = cal.board;
  const auto v = boardVertices(b);
  std::string out;
  out += "# The calibration board of a strata sim capture (scene " + scene.name + ", seed " +
         std::to_string(scene.seed) +
         ")\n# and its true pose at every stereo frame; docs/formats.md, 'Capture folder'.\n"
         "# Laser frame: the scans' (x forward, y left, z up; z = 0 the laser plane).\n"
         "# Board frame: x its normal, y along the base towards B, z up the board, origin at the\n"
         "# middle of its lower end. Metres, radians.\n";
  out += "board:\n";
  out += std::string("  apex: ") + (b.apex_up ? "up" : "down") + "\n";
  out += "  base: " + num(b.base) + "\n";
  out += "  height: " + num(b.height) + "\n";
  out += "  A: " + vec(v[0]) + "\n";
  out += "  B: " + vec(v[1]) + "\n";
  out += "  C: " + vec(v[2]) + "\n";
  out += "laser_height: " + num(scene.laser.height) + "\n";
  out += "scans_per_pose: " + std::to_string(cal.scans_per_pose) + "\n";
  out += "poses:\n";
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const BoardPose& pose = poses[i];
    const BoardPlacement p = placeBoard(scene, pose);
    const Eigen::Matrix3d r = p.laser_to_board.linear();
    out += "  - frame: " + std::to_string(i) + "\n";
    out += "    stamp: \"" + formats::formatDecimalSeconds(stamps[i]) + "\"\n";
    out += "    first_scan: " + std::to_string(i * static_cast<std::size_t>(cal.scans_per_pose)) +
           "\n";
    out += "    distance: " + num(pose.distance) + "\n";
    out += "    lateral: " + num(pose.lateral) + "\n";
    out += "    yaw: " + num(pose.yaw) + "\n";
    out += "    tilt: " + num(pose.tilt) + "\n";
    out += "    elevation: " + num(pose.elevation) + "\n";
    out += "    laser_to_board:\n";
    out += "      rotation: [" + num(r(0, 0)) + ", " + num(r(0, 1)) + ", " + num(r(0, 2)) + ",\n";
    out += "                 " + num(r(1, 0)) + ", " + num(r(1, 1)) + ", " + num(r(1, 2)) + ",\n";
    out += "                 " + num(r(2, 0)) + ", " + num(r(2, 1)) + ", " + num(r(2, 2)) + "]\n";
    out += "      translation: " + vec(p.laser_to_board.translation()) + "\n";
    out += "    A: " + vec(p.a) + "\n";
    out += "    B: " + vec(p.b) + "\n";
    out += "    C: " + vec(p.c) + "\n";
    out += "    E: " + vec(p.e) + "\n";
    out += "    F: " + vec(p.f) + "\n";
    out += "    image_A: [" + num(p.pixel[0].x()) + ", " + num(p.pixel[0].y()) + "]\n";
    out += "    image_B: [" + num(p.pixel[1].x()) + ", " + num(p.pixel[1].y()) + "]\n";
    out += "    image_C: [" + num(p.pixel[2].x()) + ", " + num(p.pixel[2].y()) + "]\n";
  }
  return out;
}

}  // namespace strata::sim
