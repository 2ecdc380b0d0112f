#include "strata/pose_buffer.h"

#include <gtest/gtest.h>

namespace strata {
namespace {

TEST(PoseBuffer, InterpolatesBetweenSamplesAndIsExactAtThem) {
  PoseBuffer buffer;
  ASSERT_TRUE(buffer.add(fromSeconds(1.0), {0.0, 0.0, 0.0}));
  ASSERT_TRUE(buffer.add(fromSeconds(2.0), {1.0, 2.0, 1.0}));
  const auto mid = buffer.lookup(fromSeconds(1.25));
  ASSERT_EQ(mid.status, PoseBuffer::Status::kOk);
  EXPECT_NEAR(mid.pose.x, 0.25, 1e-12);
  EXPECT_NEAR(mid.pose.y, 0.5, 1e-12);
  EXPECT_NEAR(mid.pose.theta, 0.25, 1e-12);
  const auto exact = buffer.lookup(fromSeconds(2.0));
  ASSERT_EQ(exact.status, PoseBuffer::Status::kOk);
  EXPECT_DOUBLE_EQ(exact.pose.y, 2.0);
}

TEST(PoseBuffer, InterpolatesRotationAcrossPi) {
  PoseBuffer buffer;
  buffer.add(0, {0.0, 0.0, 3.0});
  buffer.add(100, {0.0, 0.0, -3.0});  // 0.283 rad apart through +pi, not 6 rad through 0
  const auto mid = buffer.lookup(50);
  ASSERT_EQ(mid.status, PoseBuffer::Status::kOk);
  EXPECT_NEAR(std::abs(mid.pose.theta), M_PI, 1e-9);
}

TEST(PoseBuffer, ReportsTooOldAndNotYet) {
  PoseBuffer buffer;
  EXPECT_EQ(buffer.lookup(5).status, PoseBuffer::Status::kNotYet);
  buffer.add(10, {});
  buffer.add(20, {});
  EXPECT_EQ(buffer.lookup(5).status, PoseBuffer::Status::kTooOld);
  EXPECT_EQ(buffer.lookup(21).status, PoseBuffer::Status::kNotYet);
  EXPECT_FALSE(buffer.at(21).has_value());
}

TEST(PoseBuffer, RejectsOutOfOrderPosesAndCountsThem) {
  PoseBuffer buffer;
  buffer.add(10, {1.0, 0.0, 0.0});
  EXPECT_FALSE(buffer.add(5, {9.0, 0.0, 0.0}));
  EXPECT_EQ(buffer.rejected(), 1u);
  EXPECT_EQ(buffer.size(), 1u);
}

TEST(PoseBuffer, TrimKeepsTheSampleBeforeTheCut) {
  PoseBuffer buffer;
  for (int i = 0; i < 10; ++i) buffer.add(i * 10, {double(i), 0.0, 0.0});
  buffer.trimBefore(45);
  EXPECT_EQ(buffer.oldest(), 40);
  EXPECT_NEAR(buffer.at(45)->x, 4.5, 1e-12);
}

}  // namespace
}  // namespace strata
