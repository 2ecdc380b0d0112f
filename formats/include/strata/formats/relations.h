// Relations files: the ground truth of the relations metric (Kümmerle et al., "On measuring
// the accuracy of SLAM algorithms", Autonomous Robots 27(4), 2009), as published with the
// benchmark logs (../shared/data/README.md). One relation per line,
//   t1 t2 x y z roll pitch yaw
// the true pose at stamp t2 in the robot's frame at t1: translation in metres, rotation
// R = Rz(yaw) Ry(pitch) Rx(roll) in radians. Lines starting with '#' are comments.
//
// Contract
// - readRelations() parses through FieldLineReader (field_lines.h): blank lines, '#' comments
//   and CRLF skipped; every other line holds two stamps (time_text.h: exact decimal ns, so a
//   relation's "1134864645.90321" is the log's "1134864645.903210") and six finite numbers.
//   Relations are kept in file order. A bad line is an InputError "NAME:LINE: reason";
//   loadRelations() reads a file and names it ("cannot open relations file 'PATH'").
// - formatRelationLine() writes one relation without the newline: stamps with 9 decimals,
//   x y z roll pitch yaw with 6 (micrometres, microradians; no "-0.000000"), the angles taken
//   back from the rotation with pitch in [-pi/2, pi/2]. A line written, read and written again
//   is the same text.
// - xyzRpyOf() is the inverse of poseFromXyzRpy() for pitch in (-pi/2, pi/2): {x, y, z, roll,
//   pitch, yaw}, roll and yaw in [-pi, pi].
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstddef>
#include <filesystem>
#include <istream>
#include <string>
#include <vector>

#include "strata/message.h"

namespace strata::formats {

struct Relation {
  Time t1 = 0;
  Time t2 = 0;
  Eigen::Isometry3d delta = Eigen::Isometry3d::Identity();  // true pose at t2 in the frame at t1
  std::size_t line = 0;                                     // 1-based line in the file
};

Eigen::Isometry3d poseFromXyzRpy(double x, double y, double z, double roll, double pitch,
                                 double yaw);
std::array<double, 6> xyzRpyOf(const Eigen::Isometry3d& pose);

std::vector<Relation> readRelations(std::istream& in, const std::string& name);
std::vector<Relation> loadRelations(const std::filesystem::path& path);

std::string formatRelationLine(const Relation& relation);

}  // namespace strata::formats
