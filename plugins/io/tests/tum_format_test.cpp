#include "tum_format.h"

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <utility>
#include <vector>

#include "strata/error.h"

namespace strata::io {
namespace {

TEST(TumFormat, QuaternionOfYaw) {
  const auto q90 = tumQuaternion(M_PI / 2);
  EXPECT_DOUBLE_EQ(q90[0], 0.0);
  EXPECT_DOUBLE_EQ(q90[1], 0.0);
  EXPECT_NEAR(q90[2], 0.70710678, 1e-8);
  EXPECT_NEAR(q90[3], 0.70710678, 1e-8);
  const auto q0 = tumQuaternion(0.0);
  EXPECT_DOUBLE_EQ(q0[2], 0.0);
  EXPECT_DOUBLE_EQ(q0[3], 1.0);
  // -90 deg and +270 deg are the same rotation and give the same quaternion, with qw >= 0.
  const auto qm = tumQuaternion(-M_PI / 2);
  const auto q270 = tumQuaternion(3 * M_PI / 2);
  EXPECT_NEAR(qm[2], -0.70710678, 1e-8);
  EXPECT_NEAR(q270[2], qm[2], 1e-12);
  EXPECT_NEAR(q270[3], qm[3], 1e-12);
  EXPECT_GE(tumQuaternion(3.0)[3], 0.0);
  EXPECT_GE(tumQuaternion(-3.1)[3], 0.0);
}

TEST(TumFormat, StampKeepsEveryNanosecond) {
  EXPECT_EQ(formatTumStamp(1121707553943463000), "1121707553.943463000");
  EXPECT_EQ(formatTumStamp(1134864629895182001), "1134864629.895182001");
  EXPECT_EQ(formatTumStamp(0), "0.000000000");
  EXPECT_EQ(formatTumStamp(32906800000), "32.906800000");
  EXPECT_EQ(formatTumStamp(-500000000), "-0.500000000");
  EXPECT_EQ(formatTumStamp(-1500000001), "-1.500000001");
  EXPECT_EQ(formatTumStamp(INT64_MIN), "-9223372036.854775808");
}

TEST(TumFormat, LineIsStampPositionAndQuaternion) {
  EXPECT_EQ(formatTumLine(1121707553943463000, {1.0, -2.5, M_PI / 2}),
            "1121707553.943463000 1.000000 -2.500000 0.000000 0.000000000 0.000000000 "
            "0.707106781 0.707106781");
  EXPECT_EQ(formatTumLine(1000000000, {0.1234567, 0.0, 0.0}),
            "1.000000000 0.123457 0.000000 0.000000 0.000000000 0.000000000 0.000000000 "
            "1.000000000");
}

TEST(TumFormat, ParsesStampsExactly) {
  EXPECT_EQ(parseStampSeconds("1134864645.90321"), 1134864645903210000);
  EXPECT_EQ(parseStampSeconds("1121707553.943463000"), 1121707553943463000);
  EXPECT_EQ(parseStampSeconds("-0.5"), -500000000);
  EXPECT_EQ(parseStampSeconds("7"), 7000000000);
  EXPECT_EQ(parseStampSeconds("0.0000000015"), 2);  // rounded at the 10th decimal
  EXPECT_EQ(parseStampSeconds("1.5e3"), 1500000000000);
  EXPECT_FALSE(parseStampSeconds(""));
  EXPECT_FALSE(parseStampSeconds("abc"));
  EXPECT_FALSE(parseStampSeconds("1.2.3"));
  EXPECT_FALSE(parseStampSeconds("nan"));
  // What formatTumStamp prints, parseStampSeconds reads back.
  for (const Time t : {Time{0}, Time{1121707553943463001}, Time{-1}, Time{-1500000000}}) {
    EXPECT_EQ(parseStampSeconds(formatTumStamp(t)), t) << t;
  }
}

TEST(TumFormat, ReadsWhatItWrites) {
  std::stringstream text;
  text << "# a comment\n\n"
       << formatTumLine(5000000000, {1.0, -2.0, M_PI / 2}) << "\n"
       << "6.25\t0.5 0.25 0.1 0 0 0 2\r\n";  // tabs, CRLF, unnormalised quaternion
  const std::vector<TumPose> poses = readTumTrajectory(text, "t.tum");
  ASSERT_EQ(poses.size(), 2u);
  EXPECT_EQ(poses[0].stamp, 5000000000);
  EXPECT_EQ(poses[0].line, 3u);
  EXPECT_DOUBLE_EQ(poses[0].position.x(), 1.0);
  EXPECT_DOUBLE_EQ(poses[0].position.y(), -2.0);
  EXPECT_NEAR(poses[0].orientation.toRotationMatrix().eulerAngles(0, 1, 2).z(), M_PI / 2, 1e-8);
  EXPECT_EQ(poses[1].stamp, 6250000000);
  EXPECT_DOUBLE_EQ(poses[1].position.z(), 0.1);
  EXPECT_DOUBLE_EQ(poses[1].orientation.w(), 1.0);
}

TEST(TumFormat, BadLinesNameTheFileAndLine) {
  const std::pair<const char*, const char*> cases[] = {
      {"1 2 3\n", "t.tum:1: expected 8 fields"},
      {"\nx 0 0 0 0 0 0 1\n", "t.tum:2: bad timestamp 'x'"},
      {"1 0 0 0 0 0 0 0\n", "t.tum:1: the quaternion has zero norm"},
      {"1 0 inf 0 0 0 0 1\n", "t.tum:1: field 3 'inf' is not a finite number"},
  };
  for (const auto& [text, message] : cases) {
    std::stringstream in(text);
    try {
      readTumTrajectory(in, "t.tum");
      ADD_FAILURE() << "no error for " << text;
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()).rfind(message, 0), 0u) << e.what();
    }
  }
  EXPECT_THROW(loadTumTrajectory("/nonexistent/t.tum"), InputError);
}

}  // namespace
}  // namespace strata::io
