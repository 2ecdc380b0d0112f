// The TUM trajectory format (Sturm et al., RGB-D benchmark): one pose per line,
//   timestamp tx ty tz qx qy qz qw
// timestamp in seconds, position in metres, orientation as a unit quaternion (Hamilton,
// scalar last). Lines starting with '#' are comments.
//
// Contract
// - formatTumStamp() prints a Time (int64 ns) as seconds with exactly 9 decimals, from the
//   integer, so no nanosecond is lost to floating point (1121707553.943463000).
// - tumQuaternion(yaw) is the rotation about +z by yaw (REP 103: counter-clockwise), with the
//   angle first wrapped to [-pi, pi) so that qw >= 0: (0, 0, sin(yaw/2), cos(yaw/2)).
// - formatTumLine() prints a planar pose as a TUM line (z = 0) without the newline:
//   position with 6 decimals (micrometres), quaternion with 9.
// - parseStampSeconds() reads a stamp in seconds ("1134864645.90321", "-0.5", "1e3") into ns:
//   plain decimals exactly from their digits (rounded half away from zero at the 10th decimal),
//   anything else through strtod; nullopt for text that is not a finite number.
// - readTumTrajectory() parses TUM text: blank lines and '#' comments are skipped, fields are
//   separated by spaces or tabs, every other line must hold exactly 8 finite numbers whose
//   quaternion has a non-zero norm (it is normalised). Stamps may come in any order (they are
//   kept in file order). A bad line is an InputError "NAME:LINE: reason"; loadTumTrajectory()
//   reads a file (a missing or unreadable one is an InputError naming it).
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstddef>
#include <filesystem>
#include <istream>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "strata/geometry.h"
#include "strata/message.h"

namespace strata::io {

struct TumPose {
  Time stamp = 0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  std::size_t line = 0;  // 1-based line in the file, for messages
};

std::optional<Time> parseStampSeconds(std::string_view text);

// Reads text records of a fixed number of whitespace-separated fields, as TUM
// trajectories and relations files are: blank lines and '#' comments are
// skipped, CRLF is accepted, and every problem is an InputError "NAME:LINE: why".
class FieldLineReader {
 public:
  // `layout` names the fields for the wrong-count message: "t x y z qx qy qz qw".
  FieldLineReader(std::istream& in, std::string name, std::size_t expected, std::string layout);
  // Advances to the next record; false at the end (a read error throws).
  bool next();
  std::size_t line() const { return number_; }
  [[noreturn]] void fail(const std::string& why) const;
  Time stamp(std::size_t field) const;     // field (0-based) as seconds -> ns
  double number(std::size_t field) const;  // field (0-based) as a finite number

 private:
  std::istream& in_;
  std::string name_;
  std::size_t expected_;
  std::string layout_;
  std::size_t number_ = 0;
  std::vector<std::string> fields_;
};

std::vector<TumPose> readTumTrajectory(std::istream& in, const std::string& name);
std::vector<TumPose> loadTumTrajectory(const std::filesystem::path& path);

std::string formatTumStamp(Time stamp);

// {qx, qy, qz, qw}
std::array<double, 4> tumQuaternion(double yaw);

std::string formatTumLine(Time stamp, const Pose2d& pose);

}  // namespace strata::io
