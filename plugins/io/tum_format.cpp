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

std::vector<TumPose> readTumTrajectory(std::istream& in, const std::string& name) {
  std::vector<TumPose> poses;
  std::string line;
  std::size_t number = 0;
  auto fail = [&](const std::string& why) {
    throw InputError(name + ":" + std::to_string(number) + ": " + why);
  };
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::size_t first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    std::istringstream fields(line);
    std::vector<std::string> f;
    for (std::string token; fields >> token;) f.push_back(token);
    if (f.size() != 8) {
      fail("expected 8 fields (t x y z qx qy qz qw), got " + std::to_string(f.size()));
    }
    TumPose p;
    p.line = number;
    const std::optional<Time> stamp = parseStampSeconds(f[0]);
    if (!stamp) fail("bad timestamp '" + f[0] + "'");
    p.stamp = *stamp;
    double v[7];
    for (int k = 0; k < 7; ++k) {
      char* end = nullptr;
      v[k] = std::strtod(f[k + 1].c_str(), &end);
      if (end == f[k + 1].c_str() || *end != '\0' || !std::isfinite(v[k])) {
        fail("field " + std::to_string(k + 2) + " '" + f[k + 1] + "' is not a finite number");
      }
    }
    p.position = {v[0], v[1], v[2]};
    Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);  // w first in Eigen's constructor
    if (!(q.norm() > 1e-9)) fail("the quaternion has zero norm");
    p.orientation = q.normalized();
    poses.push_back(p);
  }
  if (in.bad()) throw InputError(name + ": read error");
  return poses;
}

std::vector<TumPose> loadTumTrajectory(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw InputError("cannot open trajectory '" + path.string() + "'");
  return readTumTrajectory(in, path.string());
}

}  // namespace strata::io
