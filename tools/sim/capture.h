// Calibration captures: the triangle board of Lin, Chang, Dopfer and Wang (JISE 2012), section
// 2.3, after Li and Liu, placed in front of a robot that stands still, one pose per frame.
//
// The paper's method: the laser plane crosses the board's slanted sides AB and AC at E and F;
// in the left image the two sides are lines; the laser-to-camera extrinsics minimise the
// distances of the projected E, F to those lines over all poses. This file says where the board
// is at every pose, so that the simulator can render it (writer.h) and the capture can state
// the true A, B, C, E and F (board.yaml, docs/formats.md "Capture folder").
//
// Contract
// - Frames. The laser frame is the scans' (REP 103, origin at the laser, z = 0 the laser
//   plane, `laser.height` above the floor). The board frame and its vertices are scene.h's
//   BoardConfig; a BoardPose places it: laserToBoard() = Tr(distance, lateral, elevation -
//   laser.height) * Rz(yaw) * Ry(tilt) (the pose of the board frame in the laser frame).
// - captureRobotPose(): where the robot stands in the world: robot.path's start (waypoint 0,
//   facing waypoint 1) when the scene has a path, else the origin facing +x.
// - placeBoard(): A, B, C in the laser frame; E and F where the plane z = 0 cuts AB and AC
//   (has_e / has_f false when a side does not cross it strictly between its ends); A, B, C in
//   the left image (pixel centres at integer coordinates; laserToCamera(), render.h).
// - placementProblem(): "" when a pose is usable, else why not, one clause:
//   the laser plane misses side AB or AC; E or F lies outside the laser's field of view or
//   beyond max_range; fewer than kMinBoardBeams beams fall between E and F; a box is nearer
//   than the board along E's, F's or their midpoint's beam; A, B or C is not in front of the
//   left camera or less than kImageMargin pixels inside its image; the camera sees the board
//   within about 6 degrees of edge-on; a box lies between the left camera and A, B or C.
// - capturePoses(): the listed poses, or `count` random ones drawn from
//   std::mt19937_64(mixSeed(scene.seed, kBoardPoseStream)), each value uniform in its range
//   (53-bit uniforms). A pose draws its distance, then lateral, yaw, tilt and elevation (in that
//   order) until placementProblem() is ""; after every kDrawsPerDistance failures it draws a
//   new distance first, so that the distances spread over their range although near poses fit
//   the view less often; at most kMaxDraws draws per pose, else an InputError saying the last
//   reason. Same scene and seed, same poses.
// - boardTriangle(): the world triangle to draw for a pose (Triangle, scene.h): the texture
//   fixed to the board (s along its y, t along its z, from its origin), seeded by the scene seed.
// - formatBoardYaml(): the text of board.yaml (docs/formats.md): numbers with 12 significant
//   digits, |v| < 1e-15 written 0.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "path.h"
#include "scene.h"

namespace strata::sim {

constexpr int kMinBoardBeams = 3;       // beams that must hit the board between E and F
constexpr double kImageMargin = 2.0;    // pixels between A, B, C and the image's border
constexpr int kMaxDraws = 1000;         // random draws per pose before giving up
constexpr int kDrawsPerDistance = 100;  // draws of the other values per drawn distance
constexpr std::uint64_t kBoardPoseStream = 3, kBoardTextureStream = 4;

// A, B, C in the board frame (scene.h BoardConfig).
std::array<Eigen::Vector3d, 3> boardVertices(const BoardConfig& board);

Eigen::Isometry3d laserToBoard(const Scene& scene, const BoardPose& pose);
Pose2d captureRobotPose(const Scene& scene);

struct BoardPlacement {
  Eigen::Isometry3d laser_to_board = Eigen::Isometry3d::Identity();
  Eigen::Vector3d a, b, c;  // laser frame
  bool has_e = false, has_f = false;
  Eigen::Vector3d e, f;  // laser frame, z = 0
  bool in_front[3] = {false, false, false};
  Eigen::Vector2d pixel[3];  // A, B, C in the left image (valid where in_front)
};
BoardPlacement placeBoard(const Scene& scene, const BoardPose& pose);

std::string placementProblem(const Scene& scene, const BoardPose& pose);

std::vector<BoardPose> capturePoses(const Scene& scene);

Triangle boardTriangle(const Scene& scene, const BoardPose& pose);

// stamps[i]: frame i's stamp (nanoseconds), the stamp of pose i's first scan too.
std::string formatBoardYaml(const Scene& scene, const std::vector<BoardPose>& poses,
                            const std::vector<std::int64_t>& stamps);

}  // namespace strata::sim
