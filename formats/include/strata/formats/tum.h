// The TUM trajectory format (Sturm et al., "A benchmark for the evaluation of RGB-D SLAM
// systems", IROS 2012): one pose per line,
//   timestamp tx ty tz qx qy qz qw
// the stamp in seconds, the position in metres, the orientation a unit quaternion (Hamilton,
// scalar last) of the body in the world. Lines starting with '#' are comments.
//
// Contract
// - readTumTrajectory() parses TUM text through FieldLineReader (field_lines.h: blank lines,
//   '#' comments and CRLF skipped, fields separated by spaces or tabs): every other line must
//   hold exactly 8 fields, a stamp (time_text.h: exact decimal ns) and 7 finite numbers whose
//   quaternion has a non-zero norm (it is normalised). Poses are kept in file order; with
//   StampOrder::kNonDecreasing (a player that emits them in time) a stamp earlier than the
//   line before is an error. Every problem is an InputError "NAME:LINE: reason";
//   loadTumTrajectory() reads a file and names it (a missing or unreadable one is an
//   InputError "cannot open trajectory 'PATH'").
// - loadSortedTrajectory() is a file's poses as rigid transforms sorted by stamp (stable: equal
//   stamps keep file order), the form the trajectory metrics take (relations_metric.h,
//   metrics/'s ATE).
// - TumPose::planar() is (x, y, yaw), yaw the heading of the body's x axis in the plane (the
//   first angle of a ZYX Euler decomposition), in [-pi, pi).
// - tumQuaternion(yaw) is the rotation about +z by yaw (REP 103: counter-clockwise), the angle
//   first wrapped to [-pi, pi) so that qw >= 0: {0, 0, sin(yaw/2), cos(yaw/2)}.
// - formatTumLine() writes a planar pose as a TUM line (z = 0) without the newline: the stamp
//   with 9 decimals (formatDecimalSeconds), the position with 6 (micrometres), the quaternion
//   with 9. readTumTrajectory() reads it back to the same stamp, the position to 0.5 um and
//   the yaw to 1e-8 rad; written again, its stamp and position are the same text (the
//   quaternion, renormalised on reading, may move by 1 in its 9th decimal).
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstddef>
#include <filesystem>
#include <istream>
#include <string>
#include <vector>

#include "strata/geometry.h"
#include "strata/message.h"

namespace strata::formats {

struct TumPose {
  Time stamp = 0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  std::size_t line = 0;  // 1-based line in the file, for messages

  Pose2d planar() const;
  Eigen::Isometry3d isometry() const;
};

// A trajectory's pose as the metrics take it: the body in the world.
struct StampedPose {
  Time stamp = 0;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
};

enum class StampOrder {
  kAny,            // file order, as TUM's tools accept
  kNonDecreasing,  // equal stamps allowed, none earlier than the line before
};

std::vector<TumPose> readTumTrajectory(std::istream& in, const std::string& name,
                                       StampOrder order = StampOrder::kAny);
std::vector<TumPose> loadTumTrajectory(const std::filesystem::path& path,
                                       StampOrder order = StampOrder::kAny);

std::vector<StampedPose> loadSortedTrajectory(const std::filesystem::path& path);

// {qx, qy, qz, qw}
std::array<double, 4> tumQuaternion(double yaw);

std::string formatTumLine(Time stamp, const Pose2d& pose);

}  // namespace strata::formats
