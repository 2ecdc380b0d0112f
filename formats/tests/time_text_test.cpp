// Decimal seconds <-> int64 ns: the one stamp rule of every text format.
#include "strata/formats/time_text.h"

#include <gtest/gtest.h>

#include <climits>

namespace strata::formats {
namespace {

TEST(DecimalSeconds, PlainDecimalsAreExactWithRoundingAtTheTenthDecimal) {
  EXPECT_EQ(parseDecimalSeconds("1121707553.943463"), 1121707553943463000);
  EXPECT_EQ(parseDecimalSeconds("1134864645.90321"), 1134864645903210000);
  EXPECT_EQ(parseDecimalSeconds("1134864645.903210"), 1134864645903210000);  // the log's text
  EXPECT_EQ(parseDecimalSeconds("1134864629.895182"), 1134864629895182000);
  EXPECT_EQ(parseDecimalSeconds("1121707553.943463000"), 1121707553943463000);
  EXPECT_EQ(parseDecimalSeconds("0.000246"), 246000);
  EXPECT_EQ(parseDecimalSeconds("32"), 32000000000);
  EXPECT_EQ(parseDecimalSeconds("7."), 7000000000);
  EXPECT_EQ(parseDecimalSeconds(".5"), 500000000);
  EXPECT_EQ(parseDecimalSeconds("+2.25"), 2250000000);
  EXPECT_EQ(parseDecimalSeconds("0.1"), 100000000);   // not 0.1 as a double, 1e8 ns exactly
  EXPECT_EQ(parseDecimalSeconds("0.0000000005"), 1);  // rounds, not truncates
  EXPECT_EQ(parseDecimalSeconds("0.0000000015"), 2);
  EXPECT_EQ(parseDecimalSeconds("0.0000000004999"), 0);  // only the tenth decimal counts
  EXPECT_EQ(parseDecimalSeconds("1.9999999999"), 2000000000);
  EXPECT_EQ(parseDecimalSeconds("-0.0587938"), -58793800);
  EXPECT_EQ(parseDecimalSeconds("-0.5"), -500000000);
  EXPECT_EQ(parseDecimalSeconds("-0.0000000005"), -1);  // half away from zero
}

TEST(DecimalSeconds, ExponentsAndLongIntegersGoThroughADouble) {
  EXPECT_EQ(parseDecimalSeconds("3.44361e-86"), 0);  // seen in orebro-corrected logs
  EXPECT_EQ(parseDecimalSeconds("1.5e3"), 1500000000000);
  EXPECT_EQ(parseDecimalSeconds("-1.5E3"), -1500000000000);
  EXPECT_EQ(parseDecimalSeconds("1.037359e-01"), 103735900);  // KITTI's times.txt
  EXPECT_EQ(parseDecimalSeconds("00000000001"), 1000000000);  // 11 integer digits
  EXPECT_FALSE(parseDecimalSeconds("1e10"));                  // beyond int64 ns
  EXPECT_FALSE(parseDecimalSeconds("99999999999"));
}

TEST(DecimalSeconds, RejectsWhatIsNotOneFiniteNumber) {
  for (const char* bad : {"", "abc", "1.2.3", ".", "12x", "nan", "inf", "-inf", "+", "-", "+-5",
                          "--5", " 5", "5 ", "0x10", "1e", "9999999999.9"}) {
    EXPECT_FALSE(parseDecimalSeconds(bad)) << "'" << bad << "'";
  }
}

TEST(DecimalSeconds, FormatKeepsEveryNanosecond) {
  EXPECT_EQ(formatDecimalSeconds(1121707553943463000), "1121707553.943463000");
  EXPECT_EQ(formatDecimalSeconds(1134864629895182001), "1134864629.895182001");
  EXPECT_EQ(formatDecimalSeconds(1000000000100000000), "1000000000.100000000");
  EXPECT_EQ(formatDecimalSeconds(0), "0.000000000");
  EXPECT_EQ(formatDecimalSeconds(32906800000), "32.906800000");
  EXPECT_EQ(formatDecimalSeconds(-500000000), "-0.500000000");
  EXPECT_EQ(formatDecimalSeconds(-1500000001), "-1.500000001");
  EXPECT_EQ(formatDecimalSeconds(INT64_MIN), "-9223372036.854775808");
  EXPECT_EQ(formatDecimalSeconds(INT64_MAX), "9223372036.854775807");
}

TEST(DecimalSeconds, WhatIsWrittenReadsBackToTheSameNanosecond) {
  for (const Time t : {Time{0}, Time{1}, Time{-1}, Time{999999999}, Time{1121707553943463001},
                       Time{-1500000000}, Time{INT64_MAX}, Time{INT64_MIN}}) {
    EXPECT_EQ(parseDecimalSeconds(formatDecimalSeconds(t)), t) << t;
  }
  // Just past what int64 ns hold, on either side.
  EXPECT_FALSE(parseDecimalSeconds("9223372036.854775808"));
  EXPECT_FALSE(parseDecimalSeconds("-9223372036.854775809"));
}

}  // namespace
}  // namespace strata::formats
