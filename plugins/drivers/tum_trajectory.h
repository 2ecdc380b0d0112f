// loadTumTrajectory(): reads a TUM trajectory file (`t x y z qx qy qz qw` per line).
//
// Contract
// - Blank lines and lines starting with '#' are skipped; fields are separated by spaces or
//   tabs. Stamps are seconds, converted to ns exactly (parseCarmenStamp).
// - Every other line must hold exactly 8 finite numbers with a quaternion of non-zero norm
//   (it is normalised), and stamps must not go backwards; otherwise strata::InputError
//   "FILE:LINE: reason". A missing file is an InputError naming it.
// - The planar pose is (x, y, yaw of the quaternion about z).
#pragma once

#include <Eigen/Geometry>
#include <filesystem>
#include <vector>

#include "strata/geometry.h"
#include "strata/message.h"

namespace strata::drivers {

struct TumPose {
  Time stamp = 0;
  std::size_t line = 0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  Pose2d planar() const;
};

std::vector<TumPose> loadTumTrajectory(const std::filesystem::path& path);

}  // namespace strata::drivers
