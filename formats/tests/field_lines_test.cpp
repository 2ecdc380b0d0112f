// FieldLineReader and parseNumber: the record reader under the TUM and relations formats.
#include "strata/formats/field_lines.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "strata/error.h"

namespace strata::formats {
namespace {

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(SplitFields, SplitsOnRunsOfSpacesAndTabs) {
  EXPECT_EQ(splitFields(" a\t\tb  c \t"), (std::vector<std::string_view>{"a", "b", "c"}));
  EXPECT_TRUE(splitFields(" \t ").empty());
  EXPECT_TRUE(splitFields("").empty());
}

TEST(ParseNumber, ReadsWhatCppWritesAndALeadingPlus) {
  EXPECT_EQ(parseNumber("12"), 12.0);
  EXPECT_EQ(parseNumber("-0.5"), -0.5);
  EXPECT_EQ(parseNumber("+0.25"), 0.25);
  EXPECT_EQ(parseNumber("1e-3"), 1e-3);
  EXPECT_EQ(parseNumber(".5"), 0.5);
  EXPECT_TRUE(std::isinf(*parseNumber("inf")));  // a number; finiteness is the caller's rule
  for (const char* bad : {"", "+", "-", "+-1", "++1", "--1", "1x", "0x10", " 1", "1,5"}) {
    EXPECT_FALSE(parseNumber(bad)) << "'" << bad << "'";
  }
}

TEST(FieldLineReader, SkipsBlanksCommentsAndCarriageReturns) {
  std::stringstream in("# header\n\n   \n\t# indented comment\n1\t2  3\r\n4 5 6\n");
  FieldLineReader r(in, "x.txt", 3, "a b c");
  ASSERT_TRUE(r.next());
  EXPECT_EQ(r.line(), 5u);
  EXPECT_EQ(r.number(0), 1.0);
  EXPECT_EQ(r.text(2), "3");  // no '\r' left on the last field
  ASSERT_TRUE(r.next());
  EXPECT_EQ(r.line(), 6u);
  EXPECT_EQ(r.stamp(1), 5 * kNanosPerSecond);
  EXPECT_FALSE(r.next());
}

TEST(FieldLineReader, ProblemsNameTheFileAndLine) {
  std::stringstream count("1 2 3\n\n1 2\n");
  FieldLineReader a(count, "x.txt", 3, "a b c");
  ASSERT_TRUE(a.next());
  EXPECT_EQ(errorOf([&] { a.next(); }), "x.txt:3: expected 3 fields (a b c), got 2");

  std::stringstream values("1 inf 2x\n");
  FieldLineReader b(values, "y.txt", 3, "a b c");
  ASSERT_TRUE(b.next());
  EXPECT_EQ(errorOf([&] { b.number(1); }), "y.txt:1: field 2 'inf' is not a finite number");
  EXPECT_EQ(errorOf([&] { b.stamp(2); }), "y.txt:1: field 3 '2x' is not a stamp in seconds");
  EXPECT_EQ(errorOf([&] { b.fail("why"); }), "y.txt:1: why");
}

TEST(FieldLineReader, AReadErrorIsNotTheEnd) {
  std::stringstream in("1 2 3\n");
  FieldLineReader r(in, "z.txt", 3, "a b c");
  in.setstate(std::ios::badbit);
  EXPECT_EQ(errorOf([&] { r.next(); }), "z.txt: read error");
}

}  // namespace
}  // namespace strata::formats
