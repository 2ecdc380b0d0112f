// loadCalibration(): reads a stereo calibration.yaml (docs/formats.md) into a StereoCalibration.
//
// Contract
// - Required keys: camera.{width, height, fx, fy, cx, cy, baseline},
//   laser_to_camera.{rotation (9 numbers, row-major), translation (3 numbers)}.
//   Optional: laser_height (metres, >= 0, default 0). Other keys are not errors (calibration
//   files often carry notes from the tool that made them); they are listed in `unknown_keys`
//   so the caller can warn about a misspelt key.
// - Every problem is a strata::InputError "FILE:LINE: key 'camera.fx': reason", LINE being the
//   1-based line of the offending value (of the enclosing map when the key is missing):
//   a file that does not exist or is not YAML, a missing key, a value of the wrong type
//   (width/height must be positive integers, the rest finite numbers), fx, fy or baseline
//   not positive, a rotation that is not orthonormal with determinant +1 within 1e-6 (the
//   message says how far off it is).
// - A rotation that passes the check is re-orthonormalised, so that consumers get an exact
//   rotation from a matrix written with a few decimals.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "strata/error.h"
#include "strata/messages.h"

namespace strata::drivers {

struct Calibration {
  msg::StereoCalibration stereo;
  double laser_height = 0.0;  // laser above the floor, metres
  std::filesystem::path path;
  std::vector<std::string> unknown_keys;  // "FILE:LINE: unknown key 'camera.k1' (ignored)"
};

// Largest deviation from orthonormality a rotation matrix may have: max |R^T R - I| and
// |det R - 1|.
constexpr double kRotationTolerance = 1e-6;

Calibration loadCalibration(const std::filesystem::path& path);

}  // namespace strata::drivers
