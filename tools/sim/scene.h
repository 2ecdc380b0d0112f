// Scene files of the simulator: parsing, validation and the in-memory scene.
//
// Contract
// - loadScene(file, overrides) / parseScene(text, name, overrides) read one YAML document,
//   apply the overrides, check it against schemas/scene.schema.json (embedded at build time),
//   fill in the schema's defaults, and then check what a schema cannot say:
//   - every box has min < max on each axis ("box 'wall_s': min.z 2.5 is not below max.z 0.1");
//   - box names are unique;
//   - consecutive waypoints differ;
//   - the path does not collide: every path segment stays farther than robot.radius from the
//     footprint of every box lower than robot.height (table tops above the robot do not count);
//   - ground_truth.z_min < ground_truth.z_max;
//   - robot.path is there, unless the scene has a `calibration:` section (a capture: the robot
//     stands still and a triangle board is placed in front of it, capture.h);
//   - in a capture: every range [lo, hi] has lo <= hi, scans_per_pose fit in the interval, and
//     every listed board pose is valid (capture.h, placementProblem(): the laser plane crosses
//     both slanted sides, the whole triangle is in the left camera's view, ...), each problem
//     at the pose's line; random poses must be drawable (capturePoses()) from the file's seed.
// - Every problem is a strata::InputError with ONE line "FILE:LINE:COL: what", LINE:COL being
//   where the offending key or value was written; a box is named by its `name`. When a file
//   has several problems, the first in file order is reported and the count of the others is
//   appended ("(and 2 more problems)").
// - Units in the Scene are SI (metres, radians, seconds); the file's *_deg keys are converted.
// - `overrides` are `strata sim --set` flags, "KEY=VALUE": KEY a dotted path of mapping keys
//   (robot.laser.step_deg, seed; segments of letters, digits, '_' and '-'), VALUE parsed as
//   YAML (5, 0.5, true, [1, 2], text; empty is null). In order, each replaces or adds its value
//   in the parsed document before the schema check, creating missing mappings on the way, so
//   its value is checked like the file's. A flag without '=', with an empty or odd key segment,
//   a line break or a value that is not YAML, or whose key walks into a list (boxes: set the
//   whole list) or into a value that is not a mapping, is an InputError "--set KEY=VALUE:
//   what". Any other problem at or below what a flag wrote (schema or scene check) is reported
//   as "--set KEY=VALUE: what" instead of FILE:LINE:COL, the flags' problems before the file's.
// - Scene::text is the file's text; with overrides, one comment line "# strata sim --set
//   KEY=VALUE" per flag and a note come first. It stays the same YAML: re-read without the
//   flags it is the unvaried scene; the comments say how to render the variant again.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace strata::sim {

struct Texture {
  enum class Kind { kNoise, kPlain };
  Kind kind = Kind::kPlain;
  double scale = 0.04;    // texel size of the coarsest octave, metres
  double contrast = 0.8;  // peak-to-peak amplitude, fraction of 255
  double shade = 128.0;   // mean grey level
};

struct Box {
  std::string name;
  Eigen::Vector3d min, max;
  Texture texture;
  int line = 0;  // where the box was written, for messages
};

// A planar triangle seen from both sides: the calibration board of a capture (capture.h), not a
// scene-file primitive. Vertices in the world. Its texture lives in its own frame, the point
// origin + s * s_axis + t * t_axis having texture coordinates (s, t), so it moves with the
// triangle; plain textures are one shade (no orientation shading).
struct Triangle {
  Eigen::Vector3d a, b, c;
  Texture texture;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d s_axis = Eigen::Vector3d::UnitY(), t_axis = Eigen::Vector3d::UnitZ();
  std::uint64_t seed = 0;  // of its noise texture
};

struct LaserConfig {
  double height = 0.2;  // laser plane above the floor, m
  double fov = 0.0;     // rad
  double step = 0.0;    // rad between beams
  double max_range = 50.0;
  double range_sigma = 0.01;
  double rate_hz = 10.0;
  // Beams: the first at -fov/2, then one per step while within fov/2 (+1e-9 slack).
  int beams() const;
  double startAngle() const { return -0.5 * fov; }
};

struct CameraConfig {
  double above_laser = 0.23;
  // The rest of the mount, all 0 in the paper's robot: the camera's origin ahead of and left of
  // the laser, m, and its yaw (positive turns left) and roll (about the viewing axis, positive
  // raises the camera's left side: REP 103 roll about the body's x axis). The camera body
  // (x forward, y left, z up) is Rz(yaw) * Ry(pitch) * Rx(roll) in the laser frame.
  double ahead_of_laser = 0.0, left_of_laser = 0.0;
  double yaw = 0.0, roll = 0.0;  // rad
  double baseline = 0.12;
  double hfov = 0.0;  // rad
  int width = 640, height = 480;
  double rate_hz = 4.0;
  double pitch = 0.0;  // rad, positive looks down
  double noise_sigma = 1.0;
  // Pinhole intrinsics of the rectified left camera: square pixels, principal point at the
  // image centre ((w-1)/2, (h-1)/2: pixel centres at integer coordinates).
  double fx() const;
  double cx() const { return 0.5 * (width - 1); }
  double cy() const { return 0.5 * (height - 1); }
};

struct OdometryNoise {
  double trans_sigma = 0.02;  // m after 1 m driven
  double rot_sigma = 0.0;     // rad after 1 rad turned
  double drift = 0.0;         // rad after 1 m driven
};

struct PathConfig {
  std::vector<Eigen::Vector2d> waypoints;
  double speed = 0.3;      // m/s
  double turn_rate = 0.5;  // rad/s
};

struct Surface {
  bool present = false;
  double height = 0.0;
  Texture texture;
};

// The planar triangular calibration board of the paper's section 2.3 (after Li and Liu): A the
// apex, B and C the base's ends, AB and AC the slanted sides that the laser plane crosses.
// Board frame: x the board's normal (away from the sensors at zero yaw), y along the base
// towards B, z up the board; origin at the middle of the board's lower end: the base's
// midpoint (apex up) or the apex (apex down). Vertices in that frame (capture.h):
//   apex up:   A = (0, 0, height), B = (0, base/2, 0), C = (0, -base/2, 0)
//   apex down: A = (0, 0, 0),      B = (0, base/2, height), C = (0, -base/2, height)
struct BoardConfig {
  bool apex_up = true;
  double base = 0.8;        // |BC|, m
  double height = 0.8;      // from A to the line BC, m
  double elevation = 0.05;  // the origin's height above the floor, m (per pose, by default)
  Texture texture;          // default plain, shade 230: a white board
};

// Where the board stands for one capture frame, in the laser frame: its origin at
// (distance, lateral, elevation - laser height), turned by yaw about the vertical and tilted by
// `tilt` about its own y axis (positive leans the top away): T = Tr * Rz(yaw) * Ry(tilt).
struct BoardPose {
  double distance = 0.0, lateral = 0.0;  // m
  double yaw = 0.0, tilt = 0.0;          // rad
  double elevation = 0.05;               // m above the floor
  int line = 0;                          // where a listed pose was written, for messages
};

struct Range {
  double lo = 0.0, hi = 0.0;
};

// The `calibration:` section: a capture instead of a drive (capture.h, writer.h).
struct CalibrationConfig {
  bool present = false;
  BoardConfig board;
  bool random = false;
  std::vector<BoardPose> poses;  // listed poses (random: none)
  // Random poses: `count` draws, uniform in each range, redrawn until valid.
  int count = 0;
  Range distance, lateral, yaw, tilt, elevation;  // yaw and tilt in rad
  double interval = 1.0;                          // seconds between board poses (frames)
  int scans_per_pose = 1;  // scans per pose at the laser's rate, the first at the frame's stamp
};

struct GroundTruthConfig {
  double resolution = 0.05;
  double z_min = 0.05, z_max = 1.2;
};

struct Scene {
  std::string name;
  std::string file;  // where it was read from (for messages)
  std::uint64_t seed = 0;
  std::vector<Box> boxes;
  Surface floor;    // always present, at z = 0
  Surface ceiling;  // optional
  double robot_radius = 0.2;
  double robot_height = 0.5;
  LaserConfig laser;
  CameraConfig camera;
  OdometryNoise odometry;
  PathConfig path;
  GroundTruthConfig ground_truth;
  CalibrationConfig calibration;  // present: a capture (the robot stands still, capture.h)
  std::string text;  // the file's text (and the overrides as comments), copied into the dataset

  // x-y bounds of all boxes: (min x, min y, max x, max y).
  std::array<double, 4> bounds() const;
};

Scene loadScene(const std::filesystem::path& file, const std::vector<std::string>& overrides = {});
Scene parseScene(const std::string& text, const std::string& name,
                 const std::vector<std::string>& overrides = {});

// Boxes entirely above the laser plane (table tops, seats) that no camera frame of the path
// ever has in view within `max_distance` metres: one line each, "box 'x' ...". The scene is
// not refused for this (the camera may be meant to miss it), but the CLI warns. None for a
// capture (it has no path to see them from).
std::vector<std::string> unseenBoxes(const Scene& scene, double max_distance = 5.0);

}  // namespace strata::sim
