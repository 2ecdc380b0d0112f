#include "strata/formats/field_lines.h"

#include <charconv>
#include <cmath>
#include <system_error>
#include <utility>

#include "strata/error.h"
#include "strata/formats/time_text.h"

namespace strata::formats {

std::vector<std::string_view> splitFields(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
  return out;
}

std::optional<double> parseNumber(std::string_view text) {
  // from_chars takes a leading '-' but not a '+'.
  if (!text.empty() && text.front() == '+') {
    text.remove_prefix(1);
    if (!text.empty() && (text.front() == '-' || text.front() == '+')) return std::nullopt;
  }
  double v = 0.0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (r.ec != std::errc() || r.ptr != text.data() + text.size()) return std::nullopt;
  return v;
}

FieldLineReader::FieldLineReader(std::istream& in, std::string name, std::size_t expected,
                                 std::string layout)
    : in_(in), name_(std::move(name)), expected_(expected), layout_(std::move(layout)) {}

bool FieldLineReader::next() {
  std::string line;
  while (std::getline(in_, line)) {
    ++line_;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    fields_.clear();
    for (const std::string_view f : splitFields(line)) fields_.emplace_back(f);
    if (fields_.empty() || fields_.front().front() == '#') continue;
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
  throw InputError(name_ + ":" + std::to_string(line_) + ": " + why);
}

Time FieldLineReader::stamp(std::size_t field) const {
  const std::optional<Time> t = parseDecimalSeconds(text(field));
  if (!t) {
    fail("field " + std::to_string(field + 1) + " '" + text(field) + "' is not a stamp in seconds");
  }
  return *t;
}

double FieldLineReader::number(std::size_t field) const {
  const std::optional<double> v = parseNumber(text(field));
  if (!v || !std::isfinite(*v)) {
    fail("field " + std::to_string(field + 1) + " '" + text(field) + "' is not a finite number");
  }
  return *v;
}

}  // namespace strata::formats
