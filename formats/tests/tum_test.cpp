// The TUM trajectory format: written by io.trajectory_writer, read by driver.dataset,
// `strata eval traj` and `strata eval voxels --camera-path`.
#include "strata/formats/tum.h"

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "strata/error.h"
#include "test_support.h"

namespace strata::formats {
namespace {

using strata::testing::TempDir;

std::string errorOf(const std::string& text, StampOrder order = StampOrder::kAny) {
  std::stringstream in(text);
  try {
    readTumTrajectory(in, "t.tum", order);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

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

TEST(TumFormat, LineIsStampPositionAndQuaternion) {
  EXPECT_EQ(formatTumLine(1121707553943463000, {1.0, -2.5, M_PI / 2}),
            "1121707553.943463000 1.000000 -2.500000 0.000000 0.000000000 0.000000000 "
            "0.707106781 0.707106781");
  EXPECT_EQ(formatTumLine(1000000000, {0.1234567, 0.0, 0.0}),
            "1.000000000 0.123457 0.000000 0.000000 0.000000000 0.000000000 0.000000000 "
            "1.000000000");
}

TEST(TumFormat, RoundTripThroughAFile) {
  const std::vector<std::pair<Time, Pose2d>> poses = {
      {1121707553943463000, {1.0, -2.5, M_PI / 2}},
      {1121707554000000001, {-3.25, 0.000001, -3.0}},
      {1121707554100000000, {12.345678, 7.0, 3.1}},
      {1121707554100000000, {0.0, 0.0, -M_PI / 4}},  // equal stamps are kept, in order
  };
  std::string text = "# t x y z qx qy qz qw\n";
  for (const auto& [t, p] : poses) text += formatTumLine(t, p) + "\n";
  TempDir dir("tum");
  const auto file = dir.write("t.tum", text);

  const std::vector<TumPose> read = loadTumTrajectory(file, StampOrder::kNonDecreasing);
  ASSERT_EQ(read.size(), poses.size());
  std::string again = "# t x y z qx qy qz qw\n";
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const Pose2d p = read[i].planar();
    EXPECT_EQ(read[i].stamp, poses[i].first);
    EXPECT_EQ(read[i].line, i + 2);
    EXPECT_NEAR(p.x, poses[i].second.x, 5e-7);
    EXPECT_NEAR(p.y, poses[i].second.y, 5e-7);
    EXPECT_NEAR(normalizeAngle(p.theta - poses[i].second.theta), 0.0, 1e-8);
    EXPECT_DOUBLE_EQ(read[i].position.z(), 0.0);
    EXPECT_NEAR(read[i].orientation.norm(), 1.0, 1e-12);
    again += formatTumLine(read[i].stamp, p) + "\n";
  }
  // Stamp and position come back as the same text; the quaternion within its last decimal.
  std::istringstream a(text), b(again);
  std::vector<std::string> fa, fb;
  for (std::string w; a >> w;) fa.push_back(w);
  for (std::string w; b >> w;) fb.push_back(w);
  ASSERT_EQ(fa.size(), fb.size());
  for (std::size_t i = 0; i < fa.size(); ++i) {
    // The header's 9 words, then 8 a line: t x y z exact, qx qy qz qw numerically.
    if (i < 9 || (i - 9) % 8 < 4) {
      EXPECT_EQ(fb[i], fa[i]) << "word " << i;
    } else {
      EXPECT_NEAR(std::stod(fb[i]), std::stod(fa[i]), 1.5e-9) << "word " << i;
    }
  }

  // loadSortedTrajectory: the same poses as rigid transforms, by stamp.
  const std::vector<StampedPose> sorted = loadSortedTrajectory(file);
  ASSERT_EQ(sorted.size(), poses.size());
  EXPECT_TRUE(sorted[0].pose.isApprox(read[0].isometry()));
  EXPECT_NEAR(sorted[1].pose.translation().x(), -3.25, 1e-12);
}

TEST(TumFormat, ReadsTabsCrlfAndUnnormalisedQuaternions) {
  std::stringstream text(
      "\n# comment\n1.5 1 2 3 0 0 0 2\n1.6\t1 2 3 0 0 1 0\r\n+1.7 +1 2 3 0 0 0 1\n");
  const std::vector<TumPose> poses = readTumTrajectory(text, "t.tum");
  ASSERT_EQ(poses.size(), 3u);
  EXPECT_EQ(poses[0].stamp, 1'500'000'000);
  EXPECT_EQ(poses[0].line, 3u);
  EXPECT_DOUBLE_EQ(poses[0].orientation.w(), 1.0);  // normalised
  EXPECT_NEAR(poses[0].planar().theta, 0.0, 1e-12);
  EXPECT_NEAR(std::fabs(poses[1].planar().theta), M_PI, 1e-12);
  EXPECT_DOUBLE_EQ(poses[1].position.z(), 3.0);
  EXPECT_EQ(poses[2].stamp, 1'700'000'000);
}

TEST(TumFormat, StampsInAnyOrderUnlessTimeOrderIsAsked) {
  const std::string text = "2.0 0 0 0 0 0 0 1\n\n1.0 0 0 0 0 0 0 1\n";
  std::stringstream in(text);
  const auto poses = readTumTrajectory(in, "t.tum");
  ASSERT_EQ(poses.size(), 2u);
  EXPECT_EQ(poses[1].stamp, kNanosPerSecond);  // file order
  EXPECT_EQ(errorOf(text, StampOrder::kNonDecreasing),
            "t.tum:3: stamp goes backwards (1.000000000 s after 2.000000000 s on line 1)");
}

TEST(TumFormat, BadLinesNameTheFileAndLine) {
  const std::pair<const char*, const char*> cases[] = {
      {"1 2 3\n", "t.tum:1: expected 8 fields (t x y z qx qy qz qw), got 3"},
      {"1 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1 9\n",
       "t.tum:2: expected 8 fields (t x y z qx qy qz qw), got 9"},
      {"\nx 0 0 0 0 0 0 1\n", "t.tum:2: field 1 'x' is not a stamp in seconds"},
      {"1 0 0 0 0 0 0 0\n", "t.tum:1: the quaternion has zero norm"},
      {"1 0 inf 0 0 0 0 1\n", "t.tum:1: field 3 'inf' is not a finite number"},
      {"1 0 0 0 0 0 0 1x\n", "t.tum:1: field 8 '1x' is not a finite number"},
      {"1 0 0 nan 0 0 0 1\n", "t.tum:1: field 4 'nan' is not a finite number"},
  };
  for (const auto& [text, message] : cases) EXPECT_EQ(errorOf(text), message) << text;
  try {
    loadTumTrajectory("/nonexistent/t.tum");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "cannot open trajectory '/nonexistent/t.tum'");
  }
  // A file's errors carry its path.
  TempDir dir("tum");
  const auto file = dir.write("bad.tum", "# header\n1 0 0 0 0 0 1\n");
  try {
    loadTumTrajectory(file);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              file.string() + ":2: expected 8 fields (t x y z qx qy qz qw), got 7");
  }
}

}  // namespace
}  // namespace strata::formats
