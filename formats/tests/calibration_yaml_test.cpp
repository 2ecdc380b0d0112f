// calibration.yaml: the reader's values and its one clear FILE:LINE error per kind of bad
// input, and the writer's files read back value for value.
#include "strata/formats/calibration_yaml.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "calibration_fixture.h"
#include "strata/error.h"
#include "test_support.h"

namespace strata::formats {
namespace {

namespace fs = std::filesystem;

using strata::testing::readFile;
using strata::testing::TempDir;

void writeText(const fs::path& file, const std::string& text) {
  std::ofstream(file, std::ios::binary) << text;
}

using strata::testing::writeCalibration;

// The message of the InputError that loading `file` throws ("" if it loads).
std::string loadError(const std::filesystem::path& file) {
  try {
    loadCalibration(file);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(CalibrationYaml, ReadsEveryValue) {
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
  EXPECT_DOUBLE_EQ(c.stereo.laser_height, 0.2);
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

TEST(CalibrationYaml, LaserHeightIsOptionalAndUnknownKeysAreListed) {
  TempDir dir("calib");
  const auto file = dir / "calibration.yaml";
  writeCalibration(file, {{12, "distortion: [0, 0]"}});
  const Calibration c = loadCalibration(file);
  EXPECT_DOUBLE_EQ(c.stereo.laser_height, 0.0);
  ASSERT_EQ(c.unknown_keys.size(), 1u);
  EXPECT_EQ(c.unknown_keys[0], file.string() + ":12: unknown key 'distortion' (ignored)");
}

TEST(CalibrationYaml, RotationWithinToleranceIsSnappedToAnExactRotation) {
  TempDir dir("calib");
  const auto file = dir / "calibration.yaml";
  writeCalibration(file, {{10, "  rotation: [0, 0, 1.0000004, -1, 0, 0, 0, -1, 0]"}});
  const Calibration c = loadCalibration(file);
  const Eigen::Matrix3d r = c.stereo.laser_to_camera.linear();
  EXPECT_LT((r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
}

TEST(CalibrationYaml, MissingKeyNamesTheKeyAndTheLineOfItsMap) {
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

TEST(CalibrationYaml, WrongTypesNameKeyAndLine) {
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

TEST(CalibrationYaml, NonPositiveFocalLengthBaselineOrSizeIsRefused) {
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

TEST(CalibrationYaml, RotationThatIsNotOrthonormalSaysHowFarOff) {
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

TEST(CalibrationYaml, MissingFileAndBrokenYaml) {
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

// The calibration of the docs' example with a camera pitched down by 7 degrees and yawed by
// 2: no entry of its rotation is a short decimal.
msg::StereoCalibration pitchedCalibration() {
  msg::StereoCalibration c;
  c.left.width = 752;
  c.left.height = 480;
  c.left.fx = 458.654321987654;
  c.left.fy = 457.2961;
  c.left.cx = 367.215;
  c.left.cy = 248.375;
  c.baseline = 0.110074;
  Eigen::Matrix3d optical;  // columns: the optical frame's x, y, z in the laser frame
  optical << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  const Eigen::Matrix3d tilt = (Eigen::AngleAxisd(2.0 * M_PI / 180.0, Eigen::Vector3d::UnitZ()) *
                                Eigen::AngleAxisd(7.0 * M_PI / 180.0, Eigen::Vector3d::UnitY()))
                                   .toRotationMatrix();
  c.laser_to_camera = Eigen::Isometry3d::Identity();
  c.laser_to_camera.linear() = tilt * optical;
  c.laser_to_camera.translation() = Eigen::Vector3d(0.05, -0.012345678901234, 0.23);
  c.laser_height = 0.2;
  return c;
}

// |a - b| within `rel` of |b| (and 1e-300 absolute, for zeros).
void expectClose(double a, double b, double rel, const char* what) {
  EXPECT_NEAR(a, b, rel * std::fabs(b) + 1e-300) << what;
}

TEST(CalibrationYaml, WrittenFileReadsBackEveryValue) {
  TempDir dir("calib");
  const fs::path file = dir / "sub" / "calibration.yaml";  // the folder is made
  const msg::StereoCalibration in = pitchedCalibration();
  saveCalibration(file, in, "written by a test\nsecond line");
  const std::string text = readFile(file);
  EXPECT_EQ(text.rfind("# written by a test\n# second line\ncamera:\n", 0), 0u) << text;
  EXPECT_EQ(std::distance(fs::directory_iterator(file.parent_path()), fs::directory_iterator()),
            1);  // no temporary left

  const Calibration c = loadCalibration(file);
  EXPECT_EQ(c.path, file);
  EXPECT_TRUE(c.unknown_keys.empty());
  const msg::StereoCalibration& out = c.stereo;
  EXPECT_EQ(out.left.width, 752u);
  EXPECT_EQ(out.left.height, 480u);
  // 12 significant digits: a relative 5e-12; short decimals come back exactly.
  expectClose(out.left.fx, in.left.fx, 5e-12, "fx");
  EXPECT_EQ(out.left.fy, 457.2961);
  EXPECT_EQ(out.left.cx, 367.215);
  EXPECT_EQ(out.left.cy, 248.375);
  EXPECT_EQ(out.baseline, 0.110074);
  EXPECT_EQ(out.laser_height, 0.2);
  const Eigen::Vector3d t = out.laser_to_camera.translation();
  EXPECT_EQ(t.x(), 0.05);
  expectClose(t.y(), -0.012345678901234, 5e-12, "translation y");
  EXPECT_EQ(t.z(), 0.23);
  const Eigen::Matrix3d r = out.laser_to_camera.linear(), r0 = in.laser_to_camera.linear();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      EXPECT_NEAR(r(i, j), r0(i, j), 1e-11) << "rotation (" << i << ", " << j << ")";
    }
  }
  EXPECT_LT((r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(CalibrationYaml, WriterLayoutIsTheDocumentedOne) {
  msg::StereoCalibration c;
  c.left.width = 640;
  c.left.height = 480;
  c.left.fx = c.left.fy = 554.256258422;
  c.left.cx = 319.5;
  c.left.cy = 239.5;
  c.baseline = 0.12;
  // The docs' optical frame, from a quaternion; -0 and 1e-17 print as 0.
  c.laser_to_camera = Eigen::Isometry3d::Identity();
  c.laser_to_camera.linear() = Eigen::Quaterniond(0.5, -0.5, 0.5, -0.5).toRotationMatrix();
  c.laser_to_camera.translation() = Eigen::Vector3d(-0.0, 1e-17, 0.23);
  c.laser_height = 0.2;
  const std::string text = formatCalibration(c);
  EXPECT_EQ(text,
            "camera:\n"
            "  width: 640\n"
            "  height: 480\n"
            "  fx: 554.256258422\n"
            "  fy: 554.256258422\n"
            "  cx: 319.5\n"
            "  cy: 239.5\n"
            "  baseline: 0.12\n"
            "laser_to_camera:\n"
            "  rotation: [0, 0, 1,\n"
            "             -1, 0, 0,\n"
            "             0, -1, 0]\n"
            "  translation: [0, 0, 0.23]\n"
            "laser_height: 0.2\n");
  // Read back and written again: the same text.
  TempDir dir("calib");
  writeText(dir / "c.yaml", text);
  EXPECT_EQ(formatCalibration(loadCalibration(dir / "c.yaml").stereo), text);
}

TEST(CalibrationYaml, WriterRefusesWhatTheReaderRefuses) {
  auto error = [](const msg::StereoCalibration& c) {
    try {
      formatCalibration(c);
    } catch (const RuntimeError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  msg::StereoCalibration c = pitchedCalibration();
  c.left.fx = 0.0;
  EXPECT_NE(error(c).find("key 'camera.fx'"), std::string::npos) << error(c);
  c = pitchedCalibration();
  c.left.width = 0;
  EXPECT_NE(error(c).find("key 'camera.width'"), std::string::npos) << error(c);
  c = pitchedCalibration();
  c.baseline = -0.1;
  EXPECT_NE(error(c).find("key 'camera.baseline'"), std::string::npos) << error(c);
  c = pitchedCalibration();
  c.left.cy = std::nan("");
  EXPECT_NE(error(c).find("key 'camera.cy'"), std::string::npos) << error(c);
  c = pitchedCalibration();
  c.laser_to_camera.linear() *= 1.01;
  EXPECT_NE(error(c).find("key 'laser_to_camera.rotation'"), std::string::npos) << error(c);
  c = pitchedCalibration();
  c.laser_height = -0.2;
  EXPECT_NE(error(c).find("key 'laser_height'"), std::string::npos) << error(c);

  // saveCalibration() names the file and writes nothing.
  TempDir dir("calib");
  c = pitchedCalibration();
  c.left.fy = -1.0;
  const fs::path file = dir / "calibration.yaml";
  try {
    saveCalibration(file, c);
    FAIL() << "a negative fy was written";
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find(file.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("key 'camera.fy'"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(file));
}

}  // namespace
}  // namespace strata::formats
