#include "tum_format.h"

#include <cctype>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "strata/error.h"

namespace strata::io {

std::string formatTumStamp(Time stamp) {
  // Split on the magnitude so that negative stamps print as "-0.500000000", not "0.-5...".
  const bool negative = stamp < 0;
  const std::uint64_t mag =
      negative ? static_cast<std::uint64_t>(-(stamp + 1)) + 1 : static_cast<std::uint64_t>(stamp);
  char buf[48];
  std::snprintf(buf, sizeof buf, "%s%" PRIu64 ".%09" PRIu64, negative ? "-" : "",
                mag / static_cast<std::uint64_t>(kNanosPerSecond),
                mag % static_cast<std::uint64_t>(kNanosPerSecond));
  return buf;
}

std::array<double, 4> tumQuaternion(double yaw) {
  const double half = 0.5 * normalizeAngle(yaw);
  return {0.0, 0.0, std::sin(half), std::cos(half)};
}

std::string formatTumLine(Time stamp, const Pose2d& pose) {
  const std::array<double, 4> q = tumQuaternion(pose.theta);
  char buf[160];
  std::snprintf(buf, sizeof buf, " %.6f %.6f %.6f %.9f %.9f %.9f %.9f", pose.x, pose.y, 0.0, q[0],
                q[1], q[2], q[3]);
  return formatTumStamp(stamp) + buf;
}

std::optional<Time> parseStampSeconds(std::string_view text) {
  if (text.empty()) return std::nullopt;
  // Plain decimals exactly: a double has only ~16 significant digits, and Unix stamps in seconds
  // already use 10 before the point, so strtod would lose the microseconds' last digits.
  std::size_t i = 0;
  const bool negative = text[0] == '-';
  if (text[0] == '-' || text[0] == '+') i = 1;
  std::int64_t whole = 0, frac = 0;
  int int_digits = 0, frac_digits = 0;
  bool round_up = false, plain = true;
  for (; i < text.size() && std::isdigit(static_cast<unsigned char>(text[i])); ++i, ++int_digits) {
    if (int_digits >= 10) {  // beyond ~300 years in ns: leave it to strtod's range check
      plain = false;
      break;
    }
    whole = whole * 10 + (text[i] - '0');
  }
  if (plain && i < text.size() && text[i] == '.') {
    for (++i; i < text.size() && std::isdigit(static_cast<unsigned char>(text[i])); ++i) {
      if (frac_digits < 9) {
        frac = frac * 10 + (text[i] - '0');
      } else if (frac_digits == 9) {
        round_up = text[i] >= '5';
      }
      ++frac_digits;
    }
  }
  if (plain && i == text.size() && (int_digits > 0 || frac_digits > 0)) {
    for (int k = std::min(frac_digits, 9); k < 9; ++k) frac *= 10;
    const Time mag = whole * kNanosPerSecond + frac + (round_up ? 1 : 0);
    return negative ? -mag : mag;
  }
  // Scientific notation and other forms strtod understands.
  const std::string copy(text);
  char* end = nullptr;
  const double v = std::strtod(copy.c_str(), &end);
  if (end == copy.c_str() || *end != '\0' || !std::isfinite(v) || std::abs(v) > 9.2e9) {
    return std::nullopt;
  }
  return fromSeconds(v);
}

FieldLineReader::FieldLineReader(std::istream& in, std::string name, std::size_t expected,
                                 std::string layout)
    : in_(in), name_(std::move(name)), expected_(expected), layout_(std::move(layout)) {}

bool FieldLineReader::next() {
  std::string line;
  while (std::getline(in_, line)) {
    ++number_;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::size_t first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    std::istringstream fields(line);
    fields_.clear();
    for (std::string token; fields >> token;) fields_.push_back(token);
    if (fields_.size() != expected_) {
      fail("expected " + std::to_string(expected_) + " fields (" + layout_ + "), got " +
           std::to_string(fields_.size()));
    }
    return true;
  }
  if (in_.bad()) throw InputError(name_ + ": read error");
  return false;
}

void FieldLineReader::fail(const std::string& why) const {
  throw InputError(name_ + ":" + std::to_string(number_) + ": " + why);
}

Time FieldLineReader::stamp(std::size_t field) const {
  const std::optional<Time> t = parseStampSeconds(fields_[field]);
  if (!t) fail("bad timestamp '" + fields_[field] + "'");
  return *t;
}

double FieldLineReader::number(std::size_t field) const {
  const std::string& f = fields_[field];
  char* end = nullptr;
  const double v = std::strtod(f.c_str(), &end);
  if (end == f.c_str() || *end != '\0' || !std::isfinite(v)) {
    fail("field " + std::to_string(field + 1) + " '" + f + "' is not a finite number");
  }
  return v;
}

std::vector<TumPose> readTumTrajectory(std::istream& in, const std::string& name) {
  std::vector<TumPose> poses;
  FieldLineReader r(in, name, 8, "t x y z qx qy qz qw");
  while (r.next()) {
    TumPose p;
    p.line = r.line();
    p.stamp = r.stamp(0);
    p.position = {r.number(1), r.number(2), r.number(3)};
    const double qx = r.number(4), qy = r.number(5), qz = r.number(6), qw = r.number(7);
    Eigen::Quaterniond q(qw, qx, qy, qz);  // w first in Eigen's constructor
    if (!(q.norm() > 1e-9)) r.fail("the quaternion has zero norm");
    p.orientation = q.normalized();
    poses.push_back(p);
  }
  return poses;
}

std::vector<TumPose> loadTumTrajectory(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw InputError("cannot open trajectory '" + path.string() + "'");
  return readTumTrajectory(in, path.string());
}

}  // namespace strata::io
