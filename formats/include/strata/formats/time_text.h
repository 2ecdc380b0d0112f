// Time as decimal text: stamps in seconds ("1134864645.90321") <-> Time (int64 nanoseconds).
// Every text format of Strata that carries stamps (CARMEN logs, TUM trajectories, relations
// files, a stereo sequence's times.txt) reads and writes them through these two functions, so
// that a stamp written by one and read by another is the same nanosecond.
//
// Contract
// - parseDecimalSeconds() reads a stamp in seconds into ns; nullopt for text that is not one
//   finite number (empty, "abc", "1.2.3", ".", "12x", "nan", "+-5").
//   - Plain decimals ([+-][digits][.digits], at least one digit, at most 10 before the point:
//     up to the year 2286 of Unix time) are converted exactly from their digits, rounded half
//     up at the tenth decimal ("0.0000000005" -> 1 ns, "0.0000000004999" -> 0) and then given
//     their sign. A double holds only ~16 significant digits, and Unix stamps already use 10
//     before the point, so going through one would lose microseconds' last digits: with this
//     rule a relations file's "1134864645.90321" equals a log's "1134864645.903210" exactly.
//   - Anything else that is one number (exponents, "4.4e-38" as GMapping-corrected logs write;
//     "1.037359e-01" as KITTI's times.txt; more than 10 integer digits) goes through a double
//     (std::from_chars: locale-independent, no hex) and is rounded to the nanosecond; it must
//     be finite and within +-9.2e9 s (what int64 ns hold).
// - formatDecimalSeconds() prints a Time as seconds with exactly 9 decimals, from the integer,
//   so that no nanosecond is lost ("1121707553.943463000", "-0.500000000"); every Time value,
//   INT64_MIN included, prints, and parseDecimalSeconds() reads the text back to the same Time.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "strata/message.h"

namespace strata::formats {

std::optional<Time> parseDecimalSeconds(std::string_view text);

std::string formatDecimalSeconds(Time stamp);

}  // namespace strata::formats
