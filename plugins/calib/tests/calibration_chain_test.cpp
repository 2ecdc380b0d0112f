// The three parts together on synthetic data: per board pose, a scan ray-cast against the board's
// chord and an image rendered from the projected triangle; extractBoardSegment() and
// detectBoardEdges() measure E, F and l_AB, l_AC, and calibrateTriangle() recovers the camera.
// This checks that the detectors' left/right conventions agree (E with l_AB) and shows what the
// detectors' own errors cost: with a 0.5 deg scanner the edge between two beams (uniform over a
// beam spacing, 5 mm RMS at 2 m) is the largest error source.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "board_edges.h"
#include "board_laser.h"
#include "calib_test_util.h"
#include "triangle_calibration.h"

namespace strata::calib {
namespace {

constexpr double kDeg = M_PI / 180;

struct ChainResult {
  CalibrationResult result;
  Eigen::Vector3d position_error, rotation_error_deg;  // camera in the laser frame, per axis
};

ChainResult runChain(int poses, unsigned seed, double scan_step) {
  std::mt19937 rng(seed);
  const Eigen::Isometry3d truth = test::trueLaserToCamera();
  const Intrinsics k = test::paperCamera();
  std::uniform_real_distribution<double> dist(1.5, 3.0), yaw(-30 * kDeg, 30 * kDeg),
      bearing(-15 * kDeg, 15 * kDeg);
  std::vector<PoseObservation> obs;
  int tries = 0;
  while (static_cast<int>(obs.size()) < poses && ++tries < 10 * poses) {
    test::BoardPose p;
    p.distance = dist(rng);
    p.yaw = yaw(rng);
    p.bearing = bearing(rng);
    const test::BoardCorners c = test::boardCorners(test::Board{}, p);
    const Eigen::Vector3d e = test::crossScanPlane(c.a, c.b), f = test::crossScanPlane(c.a, c.c);
    const msg::LaserScan scan =
        test::makeScan({{f.head<2>(), e.head<2>()}}, 6.0, 0.01, rng, scan_step);
    const auto seg = extractBoardSegment(scan, {});
    const cv::Mat img = test::renderTriangle(
        {test::project(truth, k, c.a), test::project(truth, k, c.b), test::project(truth, k, c.c)},
        220, 30, 1.0, 3.0, rng());
    const auto edges = detectBoardEdges(img, {});
    if (!seg || !edges) continue;  // board partly out of view
    obs.push_back({Eigen::Vector3d(seg->e.x(), seg->e.y(), 0),
                   Eigen::Vector3d(seg->f.x(), seg->f.y(), 0), edges->ab.abc, edges->ac.abc});
  }
  EXPECT_EQ(static_cast<int>(obs.size()), poses);
  Eigen::Isometry3d guess = truth;
  guess.linear() = test::randomRotation(10 * kDeg, rng) * truth.linear();
  guess.translation() += 0.1 * test::randomDirection(rng);
  ChainResult out;
  out.result = calibrateTriangle(obs, k, fromLaserToCamera(guess));
  const Eigen::Isometry3d est = toLaserToCamera(out.result.estimate);
  out.position_error = est.translation() - truth.translation();
  const Eigen::AngleAxisd d(est.linear() * truth.linear().transpose());
  out.rotation_error_deg = d.angle() * d.axis() / kDeg;
  return out;
}

TEST(CalibrationChain, ScansAndImagesOfTwentyPosesGiveTheCamera) {
  // Every axis within 3.5 of its reported standard deviations (the detectors' errors are not the
  // Gaussian noise the covariance assumes, but they are unbiased), and within 3 cm and 1 deg
  // overall.
  for (const double step : {0.5 * kDeg, 0.25 * kDeg}) {
    for (unsigned seed = 1; seed <= 2; ++seed) {
      const ChainResult r = runChain(20, seed, step);
      ASSERT_EQ(r.result.status, CalibrationStatus::kOk) << r.result.message;
      const Eigen::Vector3d& sp = r.result.position_sigma;
      const Eigen::Vector3d& sr = r.result.rotation_sigma_deg;
      std::printf(
          "%.2f deg scan, 20 poses, seed %u: position error %.1f mm, rotation error %.3f "
          "deg, residual %.2f px; reported sigma %.1f %.1f %.1f mm, %.2f %.2f %.2f deg\n",
          step / kDeg, seed, r.position_error.norm() * 1e3, r.rotation_error_deg.norm(),
          r.result.residual_sigma, sp.x() * 1e3, sp.y() * 1e3, sp.z() * 1e3, sr.x(), sr.y(),
          sr.z());
      for (int i = 0; i < 3; ++i) {
        EXPECT_LT(std::abs(r.position_error(i)), 3.5 * sp(i)) << "axis " << i;
        EXPECT_LT(std::abs(r.rotation_error_deg(i)), 3.5 * sr(i)) << "axis " << i;
      }
      EXPECT_LT(r.position_error.norm(), 0.03);
      EXPECT_LT(r.rotation_error_deg.norm(), 1.0);
    }
  }
}

}  // namespace
}  // namespace strata::calib
