// The relations metric on synthetic trajectories with known answers.
#include "strata/formats/relations_metric.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "trajectory_fixture.h"

namespace strata::formats {
namespace {

constexpr Time kSec = kNanosPerSecond;

using strata::testing::groundTruth;  // tests/support/trajectory_fixture.h
using strata::testing::planar;

// Relations from a trajectory: consecutive poses and some far apart.
std::vector<Relation> relationsOf(const std::vector<StampedPose>& truth) {
  std::vector<Relation> out;
  for (std::size_t i = 0; i + 1 < truth.size(); ++i) {
    out.push_back(
        {truth[i].stamp, truth[i + 1].stamp, truth[i].pose.inverse() * truth[i + 1].pose, i + 1});
    if (i + 50 < truth.size()) {
      out.push_back({truth[i].stamp, truth[i + 50].stamp,
                     truth[i].pose.inverse() * truth[i + 50].pose, i + 1});
    }
  }
  return out;
}

TEST(RelationsMetric, PerfectEstimateInAnyFrameScoresZero) {
  const auto truth = groundTruth();
  const auto relations = relationsOf(truth);
  // Another fixed frame: the relations metric needs no alignment.
  const Eigen::Isometry3d frame = poseFromXyzRpy(12.0, -7.0, 0.0, 0.0, 0.0, 2.1);
  std::vector<StampedPose> estimate = truth;
  for (auto& p : estimate) p.pose = frame * p.pose;
  const RelationsResult r = evaluateRelations(estimate, relations, kSec / 1000);
  EXPECT_EQ(r.relations, relations.size());
  EXPECT_EQ(r.matched, relations.size());
  EXPECT_EQ(r.unmatched, 0u);
  EXPECT_LT(r.trans_mean, 1e-9);
  EXPECT_LT(r.trans_max, 1e-9);
  EXPECT_LT(r.rot_mean, 1e-9);
}

TEST(RelationsMetric, ConstantDriftGivesItsSize) {
  // True: 1 m forward per step, straight. Estimate: 1.1 m and 1 deg left per step.
  std::vector<StampedPose> truth, trans_drift, rot_drift;
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity(), d = t, r = t;
  for (int i = 0; i < 100; ++i) {
    truth.push_back({i * kSec, t});
    trans_drift.push_back({i * kSec, d});
    rot_drift.push_back({i * kSec, r});
    t = t * planar(1.0, 0.0, 0.0);
    d = d * planar(1.1, 0.0, 0.0);
    r = r * planar(1.0, 0.0, M_PI / 180);
  }
  std::vector<Relation> consecutive;
  for (int i = 0; i + 1 < 100; ++i) {
    consecutive.push_back({i * kSec, (i + 1) * kSec, planar(1.0, 0.0, 0.0), 0});
  }
  const RelationsResult a = evaluateRelations(trans_drift, consecutive, 0);
  EXPECT_EQ(a.matched, 99u);
  EXPECT_NEAR(a.trans_mean, 0.1, 1e-9);
  EXPECT_NEAR(a.trans_std, 0.0, 1e-9);
  EXPECT_NEAR(a.rot_mean, 0.0, 1e-9);
  const RelationsResult b = evaluateRelations(rot_drift, consecutive, 0);
  EXPECT_NEAR(b.rot_mean, M_PI / 180, 1e-9);
  EXPECT_NEAR(b.rot_std, 0.0, 1e-9);
  EXPECT_NEAR(b.trans_mean, 0.0, 1e-9);  // the rotation comes after the step

  // Relations over 1 and 3 steps: errors 0.1 and 0.3 m, mean 0.2, population std 0.1.
  const std::vector<Relation> mixed = {{0, 1 * kSec, planar(1.0, 0.0, 0.0), 0},
                                       {10 * kSec, 13 * kSec, planar(3.0, 0.0, 0.0), 0}};
  const RelationsResult c = evaluateRelations(trans_drift, mixed, 0);
  EXPECT_NEAR(c.trans_mean, 0.2, 1e-9);
  EXPECT_NEAR(c.trans_std, 0.1, 1e-9);
  EXPECT_NEAR(c.trans_max, 0.3, 1e-9);
}

TEST(RelationsMetric, UnmatchedStampsAreCounted) {
  const auto truth = groundTruth(20);
  std::vector<Relation> relations = relationsOf(truth);
  const std::size_t good = relations.size();
  Relation off_by_half_ms = relations[0];
  off_by_half_ms.t1 += kSec / 2000;  // within 1 ms: still matched
  Relation off_by_5ms = relations[1];
  off_by_5ms.t2 -= kSec / 200;
  Relation before_start = relations[2];
  before_start.t1 = truth.front().stamp - kSec;
  Relation after_end = relations[3];
  after_end.t2 = truth.back().stamp + kSec;
  relations.insert(relations.end(), {off_by_half_ms, off_by_5ms, before_start, after_end});
  const RelationsResult r = evaluateRelations(truth, relations, kSec / 1000);
  EXPECT_EQ(r.relations, good + 4);
  EXPECT_EQ(r.matched, good + 1);
  EXPECT_EQ(r.unmatched, 3u);
  EXPECT_LT(r.trans_max, 1e-9);
}

TEST(RelationsMetric, NearestPoseWithinTheToleranceEarlierOnATie) {
  // Poses 1 s apart, each at x = its second; a relation between x = 0 and x = 2 as truth.
  std::vector<StampedPose> est;
  for (int i = 0; i < 5; ++i) {
    est.push_back({i * kSec, poseFromXyzRpy(i, 0, 0, 0, 0, 0)});
  }
  auto score = [&](Time t1, Time t2, Time tolerance) {
    return evaluateRelations(est, {{t1, t2, poseFromXyzRpy(2, 0, 0, 0, 0, 0)}}, tolerance);
  };
  EXPECT_EQ(score(0, 2 * kSec, 0).matched, 1u);  // exact stamps, no tolerance
  EXPECT_EQ(score(0, 2 * kSec + 1, 0).matched, 0u);
  EXPECT_EQ(score(0, 2 * kSec + kSec / 10, kSec / 10).matched, 1u);  // inclusive
  // Halfway between the poses at 2 s and 3 s: the earlier one, so no error.
  const RelationsResult tie = score(0, 2 * kSec + kSec / 2, kSec);
  EXPECT_EQ(tie.matched, 1u);
  EXPECT_LT(tie.trans_max, 1e-12);
  EXPECT_NEAR(score(0, 2 * kSec + kSec * 6 / 10, kSec).trans_mean, 1.0, 1e-12);  // the later
}

TEST(RelationsMetric, PlanarErrorsAreTheSE2Ones) {
  // In the plane the metric is the SE(2) one: |t| of delta*^-1 delta and |yaw| of it.
  const std::vector<StampedPose> est = {{0, poseFromXyzRpy(1, 2, 0, 0, 0, 0.3)},
                                        {kSec, poseFromXyzRpy(2, 2.5, 0, 0, 0, 0.9)}};
  const Pose2d a{1, 2, 0.3}, b{2, 2.5, 0.9}, truth{1.0, -0.2, 0.5};
  const Pose2d e = truth.inverse() * (a.inverse() * b);
  const RelationsResult r =
      evaluateRelations(est, {{0, kSec, poseFromXyzRpy(1.0, -0.2, 0, 0, 0, 0.5)}}, 0);
  ASSERT_EQ(r.matched, 1u);
  EXPECT_NEAR(r.trans_mean, std::hypot(e.x, e.y), 1e-12);
  EXPECT_NEAR(r.rot_mean, std::abs(e.theta), 1e-12);
  EXPECT_EQ(r.trans_errors.size(), 1u);
  EXPECT_DOUBLE_EQ(r.trans_std, 0.0);
}

// A run that left scans out: with interpolate_gap, a relation stamp without a pose is
// interpolated between the poses around it (exact on a straight line at constant speed), and a
// gap wider than interpolate_gap still leaves it unmatched.
TEST(RelationsMetric, InterpolatesAcrossALeftOutPose) {
  std::vector<StampedPose> truth;
  for (int i = 0; i < 10; ++i) {
    truth.push_back({i * kSec, poseFromXyzRpy(0.3 * i, 0.1 * i, 0.0, 0.0, 0.0, 0.5)});
  }
  const std::vector<Relation> relations = relationsOf(truth);
  std::vector<StampedPose> kept;
  for (int i = 0; i < 10; i += 3) kept.push_back(truth[static_cast<std::size_t>(i)]);  // 0 3 6 9
  const RelationsResult none = evaluateRelations(kept, relations, kSec / 1000);
  EXPECT_EQ(none.matched, 0u);
  const RelationsResult within = evaluateRelations(kept, relations, kSec / 1000, 3 * kSec);
  EXPECT_EQ(within.matched, relations.size());
  EXPECT_LT(within.trans_max, 1e-9);
  EXPECT_LT(within.rot_max, 1e-9);
  const RelationsResult narrow = evaluateRelations(kept, relations, kSec / 1000, 2 * kSec);
  EXPECT_EQ(narrow.matched, 0u);
}

}  // namespace
}  // namespace strata::formats
