// Renders a scene into a dataset folder (docs/formats.md, "Dataset folder").
//
// Contract
// - writeDataset(scene, out_dir) writes, for the scene's path sampled at the laser and camera
//   rates (Trajectory::sampleTimes), every file of the dataset folder:
//     scan.clf          CARMEN log: per laser sample an ODOM line (noisy odometry) and a
//                       ROBOTLASER1 line (ranges, the laser geometry, laser and robot poses in
//                       the odometry frame), written by formats::CarmenWriter
//                       (strata/formats/carmen.h): odometry to 1 um and 1 urad, ranges to
//                       0.1 mm, the geometry exactly. Read by driver.carmen, driver.dataset.
//     stereo/           NNNNNN_left.png, NNNNNN_right.png (8-bit grey), times.txt, and the true
//                       left disparity as disparity/NNNNNN.png (16-bit, pixels x 256, 0 where
//                       there is no surface or the disparity is 256 px or more).
//     calibration.yaml  intrinsics, baseline, laser_to_camera, laser_height
//                       (formats::saveCalibration, strata/formats/calibration_yaml.h).
//     trajectory.txt    true pose of base_link in the world at every laser sample (TUM).
//     ground_truth.pgm  map_server trinary map over the boxes' x-y bounds: a cell is occupied
//     ground_truth.yaml (0) when a box overlaps the cell's footprint and the height band
//                       (z_min, z_max), else free (254); PGM row 0 is the largest y
//                       (formats::saveMapServerMap, strata/formats/map_server.h).
//     ground_truth.bt   the scene in 3D: an OctoMap OcTree (max-likelihood binary file,
//                       OcTree::writeBinary) at ground_truth.resolution, on OctoMap's lattice
//                       (voxel k spans [k * res, (k + 1) * res), centre (k + 0.5) * res, key
//                       from coordToKey). A voxel is occupied when a box overlaps its cube with
//                       positive volume (overlap, not centre-in-box: a 3 cm table top fills every
//                       voxel it passes through), else free; only voxels of the scene's extent are
//                       in the tree: x-y the boxes' bounds, z from the floor (0) to the highest
//                       box top (or the ceiling's voxel layer, occupied: the voxels just above
//                       its height); below the floor, above that top and beyond the bounds is unknown
//                       (no node). Occupied voxels hold the tree's clamping max, free ones its
//                       clamping min; the tree is pruned (toMaxLikelihood + prune) before writing.
//     camera_trajectory.txt
//                       TUM line per stereo frame (stamp as in times.txt): the pose in the world
//                       of the left camera's optical frame (z forward, x right, y down) that
//                       rendered the frame (cameraPose()), position with 9 decimals, quaternion
//                       normalised with qw >= 0.
//     scene.yaml        the scene file as read, for provenance.
//     .strata-sim       marks the folder as strata sim output (scene name and the seed used,
//                       which differs from scene.yaml's after `--seed`).
// - A capture (a scene with a `calibration:` section, capture.h) writes instead, the robot
//   standing still at captureRobotPose() and the board at capturePoses()' pose i in frame i:
//     scan.clf          per scan an ODOM line (the still, exact pose; tv = rv = 0) and a
//                       ROBOTLASER1 line, scans_per_pose scans per pose: pose i's scan j at
//                       frame i's stamp + j / laser rate (ranges as above, the board a triangle).
//     stereo/           one pair per pose, the board drawn anti-aliased (render.h), stamped
//                       kEpochSeconds + i * interval; disparity/ as above.
//     calibration.yaml  as above: the TRUE extrinsics the images were rendered with.
//     trajectory.txt, camera_trajectory.txt  as above (one still pose).
//     board.yaml        the board and, per pose, its true pose and A, B, C, E, F in the laser
//                       frame (formatBoardYaml(), docs/formats.md "Capture folder").
//     scene.yaml, .strata-sim  as above. No ground_truth.* (a capture maps nothing).
// - Time: stamp of sample k at rate f is kEpochSeconds + k / f, rounded to the nanosecond and
//   written with nine decimals (formats::formatDecimalSeconds), so the readers, which convert
//   decimal text exactly by the same rules (strata/formats/time_text.h), get the same integer
//   nanoseconds on every stream.
// - Determinism: every random stream is seeded from scene.seed (laser noise, odometry noise,
//   and one stream per camera image), frames are independent of the thread that renders them,
//   and no file holds a wall-clock time: the same scene and seed give byte-identical files.
// - Atomicity: everything is written into a temporary sibling folder, which then replaces
//   out_dir by rename; a failure leaves out_dir as it was. An out_dir that exists, is not
//   empty and is not a previous strata sim output is refused (InputError) unless `force`.
// - Frames render on `threads` worker threads (0: one per core).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "scene.h"

namespace strata::sim {

constexpr std::int64_t kEpochSeconds = 1000000000;  // 2001-09-09: a plausible IPC clock

struct WriteOptions {
  bool force = false;
  int threads = 0;
  // Called as work advances (from worker threads, one call at a time).
  std::function<void(const std::string& phase, std::size_t done, std::size_t total)> progress;
};

struct WriteSummary {
  std::size_t scans = 0;
  std::size_t frames = 0;
  std::uintmax_t bytes = 0;  // total size of the files written
  double seconds = 0.0;      // wall time
  double duration = 0.0;     // simulated seconds
};

WriteSummary writeDataset(const Scene& scene, const std::filesystem::path& out_dir,
                          const WriteOptions& options = {});

// Parts of writeDataset, for tests.
// The ground-truth grid: row-major, row 0 = lowest y, true = occupied; origin = lower-left.
struct GroundTruthGrid {
  int width = 0, height = 0;
  double resolution = 0.05;
  double origin_x = 0.0, origin_y = 0.0;
  std::vector<bool> occupied;
  bool at(int col, int row) const { return occupied[static_cast<std::size_t>(row) * width + col]; }
};
GroundTruthGrid groundTruth(const Scene& scene);

}  // namespace strata::sim
