#include "triangle_calibration.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "calib_test_util.h"

namespace strata::calib {
namespace {

using test::Board;
using test::Noise;

constexpr double kDeg = M_PI / 180;

// Errors of an estimate: the camera's position in the laser frame (m) and its orientation error
// about the laser axes (rad, Log(R_est R_true^T) of the camera's rotation in the laser frame),
// the quantities whose standard deviations the calibration reports.
struct Errors {
  Eigen::Vector3d position, rotation;
};

Errors errors(const Extrinsics& estimate, const Eigen::Isometry3d& truth) {
  const Eigen::Isometry3d est = toLaserToCamera(estimate);
  const Eigen::AngleAxisd d(est.linear() * truth.linear().transpose());
  return {est.translation() - truth.translation(), d.angle() * d.axis()};
}

// The truth moved by `offset` metres and turned by `angle` radians, both in random directions.
Extrinsics perturbed(const Eigen::Isometry3d& truth, double offset, double angle,
                     std::mt19937& rng) {
  Eigen::Isometry3d guess = truth;
  guess.linear() = test::randomRotation(angle, rng) * truth.linear();
  guess.translation() += offset * test::randomDirection(rng);
  return fromLaserToCamera(guess);
}

struct Trial {
  CalibrationResult result;
  Errors err;
};

Trial runTrial(int poses, unsigned seed, const Noise& noise = {}) {
  std::mt19937 rng(seed);
  const Eigen::Isometry3d truth = test::trueLaserToCamera();
  const Intrinsics k = test::paperCamera();
  const auto obs = test::observeVariedPoses(Board{}, poses, truth, k, noise, rng);
  const Extrinsics init = perturbed(truth, 0.10, 10 * kDeg, rng);
  Trial t;
  t.result = calibrateTriangle(obs, k, init);
  t.err = errors(t.result.estimate, truth);
  return t;
}

TEST(TriangleCalibration, LaserToCameraIsTheCameraPoseInTheLaserFrame) {
  // calibration.yaml's laser_to_camera maps camera points to laser points: the nominal camera,
  // 0.23 m above the laser, sees a point 2 m ahead of it on its optical axis at laser (2, 0,
  // 0.23); the paper's Phi, T map that laser point back onto the optical axis.
  Eigen::Isometry3d nominal = Eigen::Isometry3d::Identity();
  nominal.linear() = test::nominalLaserToCameraRotation();
  nominal.translation() = Eigen::Vector3d(0, 0, 0.23);
  const Extrinsics e = fromLaserToCamera(nominal);
  EXPECT_TRUE((e.R * Eigen::Vector3d(2, 0, 0.23) + e.t).isApprox(Eigen::Vector3d(0, 0, 2)));
  EXPECT_TRUE((e.R * Eigen::Vector3d(2, 1, 0.23) + e.t).isApprox(Eigen::Vector3d(-1, 0, 2)))
      << "laser +y (left) is optical -x";
  const Eigen::Isometry3d back = toLaserToCamera(e);
  EXPECT_TRUE(back.matrix().isApprox(nominal.matrix(), 1e-12));
  EXPECT_TRUE((back * Eigen::Vector3d(0, 0, 2)).isApprox(Eigen::Vector3d(2, 0, 0.23)));
}

TEST(TriangleCalibration, NoiseFreePosesGiveTheTruth) {
  const Trial t = runTrial(10, 1, Noise{0.0, 0.0});
  ASSERT_EQ(t.result.status, CalibrationStatus::kOk) << t.result.message;
  EXPECT_TRUE(t.result.converged);
  EXPECT_LT(t.err.position.norm(), 1e-6);
  EXPECT_LT(t.err.rotation.norm(), 1e-6);
  EXPECT_LT(t.result.final_cost, 1e-12);
  ASSERT_EQ(t.result.residuals.size(), 10u);
  for (const PoseResidual& r : t.result.residuals) {
    EXPECT_TRUE(r.used);
    EXPECT_LT(std::abs(r.ab), 1e-5);
    EXPECT_LT(std::abs(r.ac), 1e-5);
  }
}

// The paper's setting: laser range noise 1 cm on E and F, 0.3 px on the image lines' vertices,
// from a guess 10 cm and 10 deg off.
void expectAccuracy(int poses, double max_position, double max_rotation_deg) {
  double worst_p = 0, worst_r = 0;
  for (unsigned seed = 1; seed <= 8; ++seed) {
    const Trial t = runTrial(poses, 100 * poses + seed);
    ASSERT_EQ(t.result.status, CalibrationStatus::kOk)
        << "seed " << seed << ": " << t.result.message;
    EXPECT_TRUE(t.result.converged);
    const double p = t.err.position.norm(), r = t.err.rotation.norm() / kDeg;
    EXPECT_LT(p, max_position) << "seed " << seed;
    EXPECT_LT(r, max_rotation_deg) << "seed " << seed;
    worst_p = std::max(worst_p, p);
    worst_r = std::max(worst_r, r);
  }
  std::printf("%d poses, 8 seeds: worst position error %.2f mm, worst rotation error %.3f deg\n",
              poses, worst_p * 1e3, worst_r);
}

TEST(TriangleCalibration, TenPosesRecoverTheExtrinsicsWithinOneCentimetreAndPointThreeDegrees) {
  expectAccuracy(10, 0.01, 0.3);
}

TEST(TriangleCalibration, TwentyPosesRecoverTheExtrinsicsWithinFiveMillimetresAndPointTwoDegrees) {
  expectAccuracy(20, 0.005, 0.2);
}

TEST(TriangleCalibration, ReportedStandardDeviationsMatchTheActualErrors) {
  // Over 20 seeds, per parameter: the RMS of the actual errors against the mean reported
  // standard deviation, which must agree within a factor of 2.
  const int seeds = 20;
  Eigen::Matrix<double, 6, 1> sq = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 1> sigma = Eigen::Matrix<double, 6, 1>::Zero();
  for (int s = 0; s < seeds; ++s) {
    const Trial t = runTrial(10, 5000 + s);
    ASSERT_EQ(t.result.status, CalibrationStatus::kOk) << t.result.message;
    for (int i = 0; i < 3; ++i) {
      sq(i) += std::pow(t.err.rotation(i) / kDeg, 2);
      sq(3 + i) += std::pow(t.err.position(i), 2);
      sigma(i) += t.result.rotation_sigma_deg(i);
      sigma(3 + i) += t.result.position_sigma(i);
    }
  }
  const char* names[6] = {"roll", "pitch", "yaw", "x", "y", "z"};
  double group_sq[2] = {0, 0}, group_sigma[2] = {0, 0};
  for (int i = 0; i < 6; ++i) {
    const double rms = std::sqrt(sq(i) / seeds), mean_sigma = sigma(i) / seeds;
    const double ratio = rms / mean_sigma;
    std::printf("%-5s RMS error %.4g, mean reported sigma %.4g %s, ratio %.2f\n", names[i], rms,
                mean_sigma, i < 3 ? "deg" : "m", ratio);
    EXPECT_GT(ratio, 0.5) << names[i];
    EXPECT_LT(ratio, 2.0) << names[i];
    group_sq[i / 3] += rms * rms;
    group_sigma[i / 3] += mean_sigma * mean_sigma;
  }
  for (int g = 0; g < 2; ++g) {
    const double ratio = std::sqrt(group_sq[g] / group_sigma[g]);
    std::printf("%s group: RMS error / mean reported sigma, over the 3 axes: %.2f\n",
                g ? "position" : "rotation", ratio);
    EXPECT_GT(ratio, 0.5);
    EXPECT_LT(ratio, 2.0);
  }
}

TEST(TriangleCalibration, RefusesFewerThanThreePoses) {
  std::mt19937 rng(7);
  const Eigen::Isometry3d truth = test::trueLaserToCamera();
  const Intrinsics k = test::paperCamera();
  auto obs = test::observeVariedPoses(Board{}, 3, truth, k, Noise{}, rng);
  const Extrinsics init = fromLaserToCamera(truth);
  for (std::size_t n = 0; n < 3; ++n) {
    const std::vector<PoseObservation> few(obs.begin(), obs.begin() + n);
    const CalibrationResult r = calibrateTriangle(few, k, init);
    EXPECT_EQ(r.status, CalibrationStatus::kTooFewPoses);
    EXPECT_NE(r.message.find("3 usable board poses are needed"), std::string::npos) << r.message;
    EXPECT_NE(r.message.find("got " + std::to_string(n)), std::string::npos) << r.message;
    EXPECT_TRUE(r.estimate.R.isApprox(init.R));
  }
  // Three poses of which one is unusable are two.
  obs[1].l_ab = Eigen::Vector3d(0, 0, 1);
  const CalibrationResult r = calibrateTriangle(obs, k, init);
  EXPECT_EQ(r.status, CalibrationStatus::kTooFewPoses);
  EXPECT_NE(r.message.find("got 2 of 3"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("pose 1: an image line has a = b = 0"), std::string::npos) << r.message;
  EXPECT_FALSE(r.residuals[1].used);
}

TEST(TriangleCalibration, RefusesPosesAtOneDistanceAndAngle) {
  std::mt19937 rng(11);
  const Eigen::Isometry3d truth = test::trueLaserToCamera();
  const Intrinsics k = test::paperCamera();
  std::vector<PoseObservation> obs;
  for (int i = 0; i < 10; ++i) obs.push_back(test::observe(Board{}, {}, truth, k, Noise{}, rng));
  const Extrinsics init = perturbed(truth, 0.10, 10 * kDeg, rng);
  const CalibrationResult r = calibrateTriangle(obs, k, init);
  EXPECT_EQ(r.status, CalibrationStatus::kDegenerate);
  EXPECT_NE(r.message.find("the board poses do not constrain the extrinsics: 10 poses at one "
                           "distance and angle"),
            std::string::npos)
      << r.message;
  EXPECT_NE(r.message.find("move and turn the board between poses"), std::string::npos);
  EXPECT_TRUE(r.estimate.R.isApprox(init.R)) << "a refused calibration returns no answer";
  EXPECT_TRUE(r.estimate.t.isApprox(init.t));
  // Noise-free copies of one pose: exactly rank deficient, refused the same way.
  obs.assign(5, test::observe(Board{}, {}, truth, k, Noise{0, 0}, rng));
  const CalibrationResult exact = calibrateTriangle(obs, k, init);
  EXPECT_EQ(exact.status, CalibrationStatus::kDegenerate) << exact.message;
  EXPECT_NE(exact.message.find("5 poses at one distance and angle"), std::string::npos)
      << exact.message;
}

TEST(TriangleCalibration, RefusesPosesThatOnlyTurnTheBoard) {
  // One distance, straight ahead, turned from -30 to 30 deg: the camera's forward offset stays
  // free (tens of metres per pixel of noise), and the message names it.
  std::mt19937 rng(13);
  const Eigen::Isometry3d truth = test::trueLaserToCamera();
  const Intrinsics k = test::paperCamera();
  std::vector<PoseObservation> obs;
  for (int i = 0; i < 10; ++i) {
    test::BoardPose p;
    p.distance = 2.0;
    p.yaw = (-30 + 60 * i / 9.0) * kDeg;
    obs.push_back(test::observe(Board{}, p, truth, k, Noise{}, rng));
  }
  const CalibrationResult r = calibrateTriangle(obs, k, fromLaserToCamera(truth));
  EXPECT_EQ(r.status, CalibrationStatus::kDegenerate);
  EXPECT_EQ(r.message.rfind("the board poses do not constrain the extrinsics: the camera's "
                            "forward (x) position would be uncertain by ",
                            0),
            0u)
      << r.message;
}

TEST(TriangleCalibration, ThreeSpreadPosesDetermineTheExtrinsicsWithoutStandardDeviations) {
  // 3 poses are the minimum: 6 equations for 6 unknowns. Noise-free, they give the truth; with
  // no redundancy left the residual variance, and so the standard deviations, are unknown.
  std::mt19937 rng(19);
  const Eigen::Isometry3d truth = test::trueLaserToCamera();
  const Intrinsics k = test::paperCamera();
  std::vector<PoseObservation> obs;
  const double d[3] = {1.2, 2.0, 2.8}, b[3] = {-12, 0, 12}, y[3] = {-30, 10, 30};
  for (int i = 0; i < 3; ++i) {
    test::BoardPose p;
    p.distance = d[i];
    p.bearing = b[i] * kDeg;
    p.yaw = y[i] * kDeg;
    obs.push_back(test::observe(Board{}, p, truth, k, Noise{0, 0}, rng));
  }
  const Extrinsics init = perturbed(truth, 0.05, 5 * kDeg, rng);
  // By default they are judged too weak: the camera's depth would be uncertain by decimetres
  // per pixel of image noise.
  const CalibrationResult weak = calibrateTriangle(obs, k, init);
  EXPECT_EQ(weak.status, CalibrationStatus::kDegenerate);
  EXPECT_NE(weak.message.find("the camera's forward (x) position would be uncertain by"),
            std::string::npos)
      << weak.message;
  CalibrationOptions lenient;
  lenient.max_position_sigma = 10;
  lenient.max_rotation_sigma_deg = 90;
  const CalibrationResult r = calibrateTriangle(obs, k, init, lenient);
  ASSERT_EQ(r.status, CalibrationStatus::kOk) << r.message;
  const Errors e = errors(r.estimate, truth);
  EXPECT_LT(e.position.norm(), 1e-6);
  EXPECT_LT(e.rotation.norm(), 1e-6);
  EXPECT_TRUE(std::isnan(r.residual_sigma));
  EXPECT_TRUE(std::isnan(r.position_sigma.x()));
  EXPECT_TRUE(std::isnan(r.rotation_sigma_deg.z()));
}

TEST(TriangleCalibration, HuberLossResistsAWrongImageLine) {
  std::mt19937 rng(17);
  const Eigen::Isometry3d truth = test::trueLaserToCamera();
  const Intrinsics k = test::paperCamera();
  auto obs = test::observeVariedPoses(Board{}, 20, truth, k, Noise{}, rng);
  obs[3].l_ab.z() += 15.0;  // the detector took a line 15 px away
  const Extrinsics init = perturbed(truth, 0.10, 10 * kDeg, rng);
  const CalibrationResult r = calibrateTriangle(obs, k, init);
  ASSERT_EQ(r.status, CalibrationStatus::kOk) << r.message;
  const Errors e = errors(r.estimate, truth);
  EXPECT_LT(e.position.norm(), 0.01);
  EXPECT_LT(e.rotation.norm(), 0.3 * kDeg);
  EXPECT_GT(std::abs(r.residuals[3].ab), 10.0) << "the wrong line keeps its residual";
}

}  // namespace
}  // namespace strata::calib
