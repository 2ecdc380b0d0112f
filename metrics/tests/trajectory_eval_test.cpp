// ATE on synthetic trajectories with known answers (the relations metric's tests are
// formats/tests/relations_metric_test.cpp).
#include "trajectory_eval.h"

#include <gtest/gtest.h>

#include <cmath>

#include "strata/error.h"
#include "strata/formats/relations.h"
#include "trajectory_fixture.h"

namespace strata::eval {
namespace {

using formats::poseFromXyzRpy;

constexpr Time kSec = kNanosPerSecond;

using strata::testing::groundTruth;  // tests/support/trajectory_fixture.h
using strata::testing::planar;

TEST(Ate, AlignmentRecoversARotatedTranslatedCopy) {
  const auto truth = groundTruth();
  const Eigen::Isometry3d moved = planar(5.0, -3.0, M_PI / 6);
  std::vector<StampedPose> estimate = truth;
  for (auto& p : estimate) {
    p.pose = moved * p.pose;
    p.stamp += kSec / 200;  // 5 ms late: within max_dt
  }
  const AteResult r = evaluateAte(estimate, truth, kSec / 50);
  EXPECT_EQ(r.pairs, truth.size());
  EXPECT_TRUE(r.alignment.planar);
  EXPECT_LT(r.rmse, 1e-9);
  EXPECT_LT(r.max, 1e-9);
  // The alignment is the inverse of the displacement.
  EXPECT_TRUE(r.alignment.transform.isApprox(moved.inverse(), 1e-9));
}

TEST(Ate, SpatialAlignmentForANonPlanarTrajectory) {
  std::vector<StampedPose> truth;
  for (int i = 0; i < 100; ++i) {
    const double s = i * 0.1;
    truth.push_back({i * kSec, poseFromXyzRpy(std::cos(s), std::sin(2 * s), 0.1 * s, 0, 0, 0)});
  }
  const Eigen::Isometry3d moved = poseFromXyzRpy(1.0, 2.0, 3.0, 0.3, -0.2, 1.0);
  std::vector<StampedPose> estimate = truth;
  for (auto& p : estimate) p.pose = moved * p.pose;
  const AteResult r = evaluateAte(estimate, truth, kSec / 50);
  EXPECT_FALSE(r.alignment.planar);
  EXPECT_LT(r.rmse, 1e-9);
  EXPECT_TRUE(r.alignment.transform.isApprox(moved.inverse(), 1e-9));
}

TEST(Ate, KnownErrorsAfterAlignment) {
  // Four corners of a square, the estimate's square larger by 0.1 m on every side: rigid
  // alignment cannot absorb scale, so each corner is off by 0.1 * sqrt(2).
  const std::vector<std::pair<double, double>> corners = {{1, 1}, {-1, 1}, {-1, -1}, {1, -1}};
  std::vector<StampedPose> truth, estimate;
  for (std::size_t i = 0; i < corners.size(); ++i) {
    const auto [x, y] = corners[i];
    truth.push_back({static_cast<Time>(i) * kSec, planar(x, y, 0)});
    estimate.push_back({static_cast<Time>(i) * kSec, planar(1.1 * x, 1.1 * y, 0)});
  }
  const AteResult r = evaluateAte(estimate, truth, 0);
  EXPECT_NEAR(r.rmse, 0.1 * std::sqrt(2.0), 1e-9);
  EXPECT_NEAR(r.median, 0.1 * std::sqrt(2.0), 1e-9);
  EXPECT_NEAR(r.max, 0.1 * std::sqrt(2.0), 1e-9);
}

TEST(Ate, AssociationRespectsMaxDtAndUsesEachPoseOnce) {
  std::vector<StampedPose> gt, est;
  for (int i = 0; i < 10; ++i) gt.push_back({i * kSec, planar(i, 0, 0)});
  // Two estimates near gt 3: only the closer pairs with it; one 0.5 s off pairs with nothing.
  est = {{3 * kSec - kSec / 100, planar(3, 0, 0)},
         {3 * kSec + kSec / 200, planar(3, 0, 0)},
         {5 * kSec + kSec / 2, planar(5, 0, 0)},
         {7 * kSec, planar(7, 0, 0)}};
  const auto pairs = associate(est, gt, kSec / 50);
  ASSERT_EQ(pairs.size(), 2u);
  EXPECT_EQ(pairs[0], (std::pair<std::size_t, std::size_t>{1, 3}));
  EXPECT_EQ(pairs[1], (std::pair<std::size_t, std::size_t>{3, 7}));
  EXPECT_THROW(evaluateAte({est[2]}, gt, kSec / 50), InputError);
}

}  // namespace
}  // namespace strata::eval
