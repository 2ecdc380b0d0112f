#include "tum_format.h"

#include <gtest/gtest.h>

#include <cmath>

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

}  // namespace
}  // namespace strata::io
