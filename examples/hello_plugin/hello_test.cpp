// hello.pose_offset under strata::testing::StageRunner: the stage's real schema and defaults,
// its ports as declared, what it emits.
#include <gtest/gtest.h>

#include "hello.h"
#include "strata/testing.h"

namespace {

using strata::msg::Odometry;
using strata::testing::StageRunner;

std::shared_ptr<Odometry> odom(strata::Time stamp, double x, double y) {
  auto m = std::make_shared<Odometry>();
  m->header.stamp = stamp;
  m->pose.x = x;
  m->pose.y = y;
  return m;
}

TEST(PoseOffset, ShiftsEveryPoseByTheOffsetAndLeavesTheInputAlone) {
  auto runner = StageRunner::of<hello::PoseOffset>({{"dx", 100.0}, {"dy", -50.0}});
  const auto in = odom(1000, 1.5, 2.0);
  runner.push("odom", in);
  runner.push("odom", odom(2000, -3.0, 0.25));
  const auto out = runner.outputs<Odometry>("odom");
  ASSERT_EQ(out.size(), 2u);
  EXPECT_DOUBLE_EQ(out[0]->pose.x, 101.5);
  EXPECT_DOUBLE_EQ(out[0]->pose.y, -48.0);
  EXPECT_EQ(out[0]->header.stamp, 1000);
  EXPECT_DOUBLE_EQ(out[1]->pose.x, 97.0);
  EXPECT_DOUBLE_EQ(out[1]->pose.y, -49.75);
  EXPECT_DOUBLE_EQ(in->pose.x, 1.5);  // a published message is never modified
}

TEST(PoseOffset, DefaultsComeFromTheSchemaAndBadParamsAreRefused) {
  auto runner = StageRunner::of<hello::PoseOffset>();
  EXPECT_EQ(runner.params()["dx"], 0);
  EXPECT_EQ(runner.params()["dy"], 0);
  runner.push("odom", odom(1, 4.0, 5.0));
  ASSERT_EQ(runner.count("odom"), 1u);
  EXPECT_DOUBLE_EQ(runner.outputs<Odometry>("odom")[0]->pose.x, 4.0);
  EXPECT_THROW(StageRunner::of<hello::PoseOffset>({{"dx", "far"}}), strata::InputError);
  EXPECT_THROW(StageRunner::of<hello::PoseOffset>({{"dz", 1.0}}), strata::InputError);
}

}  // namespace
