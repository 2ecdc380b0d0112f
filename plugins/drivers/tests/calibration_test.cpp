// Tests of loadCalibration(): values, and one clear FILE:LINE error per kind of bad input.
#include "calibration.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "stereo_fixtures.h"

namespace strata::drivers {
namespace {

using strata::testing::TempDir;
using strata::testing::writeCalibration;
using strata::testing::writeText;

// The message of the InputError that loading `file` throws ("" if it loads).
std::string loadError(const std::filesystem::path& file) {
  try {
    loadCalibration(file);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Calibration, ReadsEveryValue) {
  TempDir dir("calib");
  const auto file = dir / "calibration.yaml";
  writeCalibration(file);
  const Calibration c = loadCalibration(file);
  EXPECT_EQ(c.path, file);
  EXPECT_EQ(c.stereo.left.width, 640u);
  EXPECT_EQ(c.stereo.left.height, 480u);
  EXPECT_DOUBLE_EQ(c.stereo.left.fx, 554.256);
  EXPECT_DOUBLE_EQ(c.stereo.left.fy, 554.25);
  EXPECT_DOUBLE_EQ(c.stereo.left.cx, 319.5);
  EXPECT_DOUBLE_EQ(c.stereo.left.cy, 239.5);
  EXPECT_DOUBLE_EQ(c.stereo.baseline, 0.12);
  EXPECT_DOUBLE_EQ(c.laser_height, 0.2);
  // Columns of the rotation are the camera's axes in the laser frame: optical z forward is the
  // laser's x, optical x (right) is the laser's -y, optical y (down) the laser's -z.
  const Eigen::Matrix3d r = c.stereo.laser_to_camera.linear();
  EXPECT_TRUE(r.col(2).isApprox(Eigen::Vector3d(1, 0, 0)));
  EXPECT_TRUE(r.col(0).isApprox(Eigen::Vector3d(0, -1, 0)));
  EXPECT_TRUE(r.col(1).isApprox(Eigen::Vector3d(0, 0, -1)));
  EXPECT_TRUE(c.stereo.laser_to_camera.translation().isApprox(Eigen::Vector3d(0.05, -0.01, 0.23)));
  // A point 2 m ahead on the camera's optical axis is 2 m ahead of the laser, 23 cm up.
  const Eigen::Vector3d p = c.stereo.laser_to_camera * Eigen::Vector3d(0, 0, 2);
  EXPECT_TRUE(p.isApprox(Eigen::Vector3d(2.05, -0.01, 0.23)));
  EXPECT_TRUE(c.unknown_keys.empty());
}

TEST(Calibration, LaserHeightIsOptionalAndUnknownKeysAreListed) {
  TempDir dir("calib");
  const auto file = dir / "calibration.yaml";
  writeCalibration(file, {{12, "distortion: [0, 0]"}});
  const Calibration c = loadCalibration(file);
  EXPECT_DOUBLE_EQ(c.laser_height, 0.0);
  ASSERT_EQ(c.unknown_keys.size(), 1u);
  EXPECT_EQ(c.unknown_keys[0], file.string() + ":12: unknown key 'distortion' (ignored)");
}

TEST(Calibration, RotationWithinToleranceIsSnappedToAnExactRotation) {
  TempDir dir("calib");
  const auto file = dir / "calibration.yaml";
  writeCalibration(file, {{10, "  rotation: [0, 0, 1.0000004, -1, 0, 0, 0, -1, 0]"}});
  const Calibration c = loadCalibration(file);
  const Eigen::Matrix3d r = c.stereo.laser_to_camera.linear();
  EXPECT_LT((r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
}

TEST(Calibration, MissingKeyNamesTheKeyAndTheLineOfItsMap) {
  TempDir dir("calib");
  const auto file = dir / "calibration.yaml";
  writeCalibration(file, {{4, "  # fx removed"}});
  EXPECT_EQ(loadError(file), file.string() + ":2: key 'camera.fx': missing from 'camera'");

  writeCalibration(file, {{11, "  # translation removed"}});
  EXPECT_EQ(
      loadError(file),
      file.string() + ":10: key 'laser_to_camera.translation': missing from 'laser_to_camera'");

  writeText(file, "camera: {width: 640, height: 480, fx: 1, fy: 1, cx: 1, cy: 1, baseline: 0.1}\n");
  EXPECT_EQ(loadError(file), file.string() + ":1: key 'laser_to_camera': missing");
}

TEST(Calibration, WrongTypesNameKeyAndLine) {
  TempDir dir("calib");
  const auto file = dir / "calibration.yaml";
  writeCalibration(file, {{4, "  fx: fast"}});
  EXPECT_EQ(loadError(file), file.string() + ":4: key 'camera.fx': expected a number, got 'fast'");

  writeCalibration(file, {{2, "  width: 640.5"}});
  EXPECT_EQ(loadError(file), file.string() +
                                 ":2: key 'camera.width': expected a positive integer (pixels), "
                                 "got '640.5'");

  writeCalibration(file, {{6, "  cx: [1, 2]"}});
  EXPECT_EQ(loadError(file), file.string() + ":6: key 'camera.cx': expected a number, got a list");

  writeCalibration(file, {{7, "  cy: .nan"}});
  EXPECT_EQ(loadError(file),
            file.string() + ":7: key 'camera.cy': expected a finite number, got '.nan'");

  writeCalibration(file, {{10, "  rotation: [0, 0, 1, -1, 0, 0, 0, -1]"}});
  EXPECT_EQ(loadError(file), file.string() +
                                 ":10: key 'laser_to_camera.rotation': expected a list of 9 "
                                 "numbers, got a list of 8");

  writeCalibration(file, {{11, "  translation: [0, zero, 0]"}});
  EXPECT_EQ(loadError(file), file.string() +
                                 ":11: key 'laser_to_camera.translation[1]': expected a number, "
                                 "got 'zero'");

  writeCalibration(file, {{9, "laser_to_camera: 3"}, {10, "#"}, {11, "#"}});
  EXPECT_EQ(loadError(file), file.string() + ":9: key 'laser_to_camera': expected a map of keys");
}

TEST(Calibration, NonPositiveFocalLengthBaselineOrSizeIsRefused) {
  TempDir dir("calib");
  const auto file = dir / "calibration.yaml";
  writeCalibration(file, {{5, "  fy: -554.25"}});
  EXPECT_EQ(loadError(file),
            file.string() + ":5: key 'camera.fy': a focal length must be positive, got -554.25");

  writeCalibration(file, {{8, "  baseline: -0.12"}});
  EXPECT_EQ(loadError(file), file.string() +
                                 ":8: key 'camera.baseline': the baseline (metres, right camera "
                                 "at +baseline along x) must be positive, got -0.12");

  writeCalibration(file, {{3, "  height: 0"}});
  EXPECT_EQ(loadError(file), file.string() +
                                 ":3: key 'camera.height': expected a positive integer (pixels), "
                                 "got 0");

  writeCalibration(file, {{12, "laser_height: -0.2"}});
  EXPECT_NE(loadError(file).find(":12: key 'laser_height': must not be negative"),
            std::string::npos);
}

TEST(Calibration, RotationThatIsNotOrthonormalSaysHowFarOff) {
  TempDir dir("calib");
  const auto file = dir / "calibration.yaml";
  // Scaled by 1.01: R^T R = 1.0201 I, det = 1.030301.
  writeCalibration(file, {{10, "  rotation: [0, 0, 1.01, -1.01, 0, 0, 0, -1.01, 0]"}});
  const std::string e = loadError(file);
  EXPECT_EQ(e.rfind(file.string() + ":10: key 'laser_to_camera.rotation': not a rotation matrix: "
                                    "max |R^T R - I| = 0.0201, det = 1.0303",
                    0),
            0u)
      << e;
  EXPECT_NE(e.find("within 1e-06"), std::string::npos) << e;

  // Orthonormal but a reflection (det -1).
  writeCalibration(file, {{10, "  rotation: [0, 0, 1, 1, 0, 0, 0, -1, 0]"}});
  const std::string r = loadError(file);
  EXPECT_NE(r.find(":10: key 'laser_to_camera.rotation': not a rotation matrix: max |R^T R - I| "
                   "= 0, det = -1"),
            std::string::npos)
      << r;
  EXPECT_NE(r.find("reflection"), std::string::npos) << r;

  // Off by 1e-5 in one entry: beyond the 1e-6 tolerance.
  writeCalibration(file, {{10, "  rotation: [0, 0, 1.00001, -1, 0, 0, 0, -1, 0]"}});
  EXPECT_NE(loadError(file).find("not a rotation matrix"), std::string::npos);
}

TEST(Calibration, MissingFileAndBrokenYaml) {
  TempDir dir("calib");
  EXPECT_EQ(loadError(dir / "nope.yaml"),
            "calibration file '" + (dir / "nope.yaml").string() + "' does not exist");
  const auto file = dir / "calibration.yaml";
  writeText(file, "camera:\n  width: 640\n  height: [480\n");
  const std::string e = loadError(file);
  EXPECT_EQ(e.rfind(file.string() + ":", 0), 0u) << e;
  EXPECT_NE(e.find("not valid YAML"), std::string::npos) << e;
  writeText(file, "- 1\n- 2\n");
  EXPECT_NE(loadError(file).find(":1: a calibration file is a map"), std::string::npos);
}

}  // namespace
}  // namespace strata::drivers
