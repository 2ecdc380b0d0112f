// Reading text records of a fixed number of whitespace-separated fields, as TUM trajectories
// and relations files are, with every problem located at its file and line.
//
// Contract
// - splitFields() splits a line on spaces and tabs (runs of them; none leading or trailing
//   count); the views point into the line.
// - parseNumber() reads one decimal number as C++ writes it (std::from_chars, general format:
//   "12", "-0.5", "1e-3"; locale-independent, no hex), with an optional leading '+' that some
//   writers emit; the whole text must be the number. "inf" and "nan" are numbers here: callers
//   that need a finite value say so (FieldLineReader::number does).
// - FieldLineReader reads records from a stream: blank lines, lines whose first non-blank
//   character is '#', and a trailing '\r' (CRLF files) are skipped; fields are separated by
//   spaces or tabs. Every other line must hold exactly `expected` fields. Every problem is a
//   strata::InputError "NAME:LINE: why" (LINE 1-based, counting every line of the stream):
//     wrong count    "expected 8 fields (t x y z qx qy qz qw), got 7"
//     a stamp        "field 1 'x' is not a stamp in seconds" (time_text.h's rule)
//     a number       "field 3 'inf' is not a finite number"
//   and, from the format that reads the record, fail(why). A stream that fails to read (not
//   its end) is an InputError "NAME: read error".
#pragma once

#include <cstddef>
#include <istream>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "strata/message.h"

namespace strata::formats {

std::vector<std::string_view> splitFields(std::string_view line);

std::optional<double> parseNumber(std::string_view text);

class FieldLineReader {
 public:
  // `name` starts every message (a file's path); `layout` names the fields for the wrong-count
  // message ("t x y z qx qy qz qw").
  FieldLineReader(std::istream& in, std::string name, std::size_t expected, std::string layout);

  // Advances to the next record; false at the end of the stream.
  bool next();
  // 1-based line number of the current record.
  std::size_t line() const { return line_; }
  const std::string& name() const { return name_; }

  // The current record's field `field` (0-based; messages count from 1).
  const std::string& text(std::size_t field) const { return fields_.at(field); }
  Time stamp(std::size_t field) const;
  double number(std::size_t field) const;

  // Throws the InputError "NAME:LINE: why" for the current record.
  [[noreturn]] void fail(const std::string& why) const;

 private:
  std::istream& in_;
  std::string name_;
  std::size_t expected_;
  std::string layout_;
  std::size_t line_ = 0;
  std::vector<std::string> fields_;
};

}  // namespace strata::formats
