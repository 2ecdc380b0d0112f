// What the calib sources share: printf-style text for their reasons and messages, and the
// radians-to-degrees factor.
#pragma once

#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <string>

namespace strata::calib::detail {

constexpr double kRadToDeg = 180.0 / M_PI;

inline std::string format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
inline std::string format(const char* fmt, ...) {
  char buf[512];
  va_list args;
  va_start(args, fmt);
  std::vsnprintf(buf, sizeof buf, fmt, args);
  va_end(args);
  return buf;
}

}  // namespace strata::calib::detail
