// calibration.yaml: the stereo calibration of a dataset (docs/formats.md): the rectified left
// camera's intrinsics, the baseline, the pose of the left camera's optical frame in the laser
// frame and the laser's height above the floor. Written by `strata sim`, read by
// driver.stereo_sequence and driver.dataset.
//
//   camera:
//     width: 640              # pixels
//     height: 480
//     fx: 554.256             # pixels
//     fy: 554.256
//     cx: 319.5
//     cy: 239.5
//     baseline: 0.12          # metres, right camera at +baseline along the left's x axis
//   laser_to_camera:
//     rotation: [0, 0, 1,     # 3x3, row-major: columns are the camera's axes in the laser frame
//                -1, 0, 0,
//                0, -1, 0]
//     translation: [0, 0, 0.23]
//   laser_height: 0.2         # metres; optional, default 0
//
// Contract (reader, loadCalibration())
// - Required keys: camera.{width, height, fx, fy, cx, cy, baseline},
//   laser_to_camera.{rotation (9 numbers, row-major), translation (3 numbers)}.
//   Optional: laser_height (metres, >= 0, default 0), stored in stereo.laser_height. Other keys
//   are not errors (calibration files often carry notes from the tool that made them); they are
//   listed in `unknown_keys` so the caller can warn about a misspelt key.
// - Every problem is a strata::InputError "FILE:LINE: key 'camera.fx': reason", LINE being the
//   1-based line of the offending value (of the enclosing map when the key is missing):
//   a missing key, a value of the wrong type (width/height must be positive integers, the rest
//   finite numbers), fx, fy or baseline not positive, laser_height negative, a rotation that
//   is not orthonormal with determinant +1 within kRotationTolerance (the message says how far
//   off it is). A file that does not exist is "calibration file 'FILE' does not exist", one that
//   is not YAML "FILE:LINE: not valid YAML: reason", one whose document is not a map
//   "FILE:1: a calibration file is a map ...".
// - A rotation that passes the check is re-orthonormalised (the nearest rotation), so that
//   consumers get an exact rotation from a matrix written with a few decimals.
//
// Contract (writer, formatCalibration() / saveCalibration())
// - The layout above: an optional comment (each line of `comment` as "# line"), then every key,
//   the rotation on three lines, laser_height always written. Numbers with 12 significant
//   digits (%.12g; |v| < 1e-15 is written 0, never "-0"), so every value reads back to a
//   relative 5e-12 (integers and short decimals exactly), and the rotation, re-orthonormalised
//   on reading, to 1e-11 per entry.
// - The writer refuses (strata::RuntimeError naming the key, and the file for
//   saveCalibration()) what the reader would refuse: a size that is not positive, fx, fy or the
//   baseline not positive, a value that is not finite, a negative laser_height, a rotation
//   beyond kRotationTolerance.
// - saveCalibration() writes the file atomically (atomic_file.h).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "strata/messages.h"

namespace strata::formats {

struct Calibration {
  msg::StereoCalibration stereo;  // laser_height included
  std::filesystem::path path;
  std::vector<std::string> unknown_keys;  // "FILE:LINE: unknown key 'camera.k1' (ignored)"
};

// Largest deviation from orthonormality a rotation matrix may have: max |R^T R - I| and
// |det R - 1|.
constexpr double kRotationTolerance = 1e-6;

Calibration loadCalibration(const std::filesystem::path& path);

std::string formatCalibration(const msg::StereoCalibration& calibration,
                              const std::string& comment = "");
void saveCalibration(const std::filesystem::path& path, const msg::StereoCalibration& calibration,
                     const std::string& comment = "");

}  // namespace strata::formats
