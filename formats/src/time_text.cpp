#include "strata/formats/time_text.h"

#include <algorithm>
#include <charconv>
#include <cinttypes>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <system_error>

namespace strata::formats {

std::optional<Time> parseDecimalSeconds(std::string_view text) {
  std::string_view body = text;
  bool negative = false;
  if (!body.empty() && (body.front() == '-' || body.front() == '+')) {
    negative = body.front() == '-';
    body.remove_prefix(1);
  }
  if (body.empty() || body.front() == '-' || body.front() == '+') return std::nullopt;

  // Exact path: [digits][.digits] with at most 10 integer digits (int64 ns to year 2286).
  constexpr std::size_t kMaxIntegerDigits = 10;
  std::size_t i = 0;
  std::uint64_t whole = 0;
  while (i < body.size() && body[i] >= '0' && body[i] <= '9' && i <= kMaxIntegerDigits) {
    whole = whole * 10 + (body[i] - '0');
    ++i;
  }
  const std::size_t int_digits = i;
  std::uint64_t frac = 0;
  std::size_t frac_digits = 0;
  bool round_up = false;
  if (int_digits <= kMaxIntegerDigits && i < body.size() && body[i] == '.') {
    for (++i; i < body.size() && body[i] >= '0' && body[i] <= '9'; ++i, ++frac_digits) {
      if (frac_digits < 9) {
        frac = frac * 10 + (body[i] - '0');
      } else if (frac_digits == 9) {
        round_up = body[i] >= '5';  // half up at the tenth decimal; later digits do not count
      }
    }
  }
  if (int_digits <= kMaxIntegerDigits && i == body.size() && int_digits + frac_digits > 0) {
    for (std::size_t k = std::min<std::size_t>(frac_digits, 9); k < 9; ++k) frac *= 10;
    // Unsigned: 10 integer digits in ns reach 1e19, past int64 but within uint64.
    const std::uint64_t magnitude =
        whole * static_cast<std::uint64_t>(kNanosPerSecond) + frac + (round_up ? 1 : 0);
    const std::uint64_t limit = static_cast<std::uint64_t>(INT64_MAX) + (negative ? 1 : 0);
    if (magnitude > limit) return std::nullopt;
    if (!negative) return static_cast<Time>(magnitude);
    return magnitude == limit ? INT64_MIN : -static_cast<Time>(magnitude);
  }

  // Exponents and very long integers: through a double.
  double v = 0.0;
  const auto r = std::from_chars(body.data(), body.data() + body.size(), v);
  if (r.ec != std::errc() || r.ptr != body.data() + body.size() || !std::isfinite(v) || v > 9.2e9) {
    return std::nullopt;
  }
  return fromSeconds(negative ? -v : v);
}

std::string formatDecimalSeconds(Time stamp) {
  // Split on the magnitude so that negative stamps print as "-0.500000000", not "0.-5...";
  // -(stamp + 1) + 1 keeps INT64_MIN in range.
  const bool negative = stamp < 0;
  const std::uint64_t magnitude =
      negative ? static_cast<std::uint64_t>(-(stamp + 1)) + 1 : static_cast<std::uint64_t>(stamp);
  const auto ns = static_cast<std::uint64_t>(kNanosPerSecond);
  char buf[48];
  std::snprintf(buf, sizeof buf, "%s%" PRIu64 ".%09" PRIu64, negative ? "-" : "", magnitude / ns,
                magnitude % ns);
  return buf;
}

}  // namespace strata::formats
