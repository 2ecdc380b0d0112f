// The relations metric and ATE on synthetic trajectories with known answers.
#include "trajectory_eval.h"

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "strata/error.h"

namespace strata::eval {
namespace {

constexpr Time kSec = kNanosPerSecond;

Eigen::Isometry3d planar(double x, double y, double yaw) {
  return poseFromXyzRpy(x, y, 0.0, 0.0, 0.0, yaw);
}

// A wavy loop, one pose per 0.1 s.
std::vector<StampedPose> groundTruth(int n = 200) {
  std::vector<StampedPose> out;
  for (int i = 0; i < n; ++i) {
    const double s = i * 0.05;
    out.push_back({1000 * kSec + i * kSec / 10,
                   planar(5 * std::cos(s), 3 * std::sin(s) + 0.3 * std::sin(7 * s), s + M_PI / 2)});
  }
  return out;
}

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

TEST(RelationsFile, ParsesLinesLikeTheBenchmarkFiles) {
  std::stringstream in(
      "1134864645.90321 1134864646.32420 0.31293 0.02935 0.00000  0.00000 0.00000 0.24198\n"
      "# comment\n\n"
      "1 2 0 0 0 0 0 -3.0\n");
  const auto rel = readRelations(in, "x.relations");
  ASSERT_EQ(rel.size(), 2u);
  EXPECT_EQ(rel[0].t1, 1134864645903210000);
  EXPECT_EQ(rel[0].t2, 1134864646324200000);
  EXPECT_DOUBLE_EQ(rel[0].delta.translation().x(), 0.31293);
  EXPECT_NEAR(Eigen::AngleAxisd(rel[0].delta.rotation()).angle(), 0.24198, 1e-12);
  EXPECT_EQ(rel[1].line, 4u);
  std::stringstream bad("1 2 0 0 0\n");
  try {
    readRelations(bad, "x.relations");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("x.relations:1: expected 8 fields", 0), 0u) << e.what();
  }
}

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
