#include "strata/formats/calibration_yaml.h"

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "strata/error.h"
#include "strata/formats/atomic_file.h"
#include "yaml_fields.h"

namespace strata::formats {
namespace {

namespace fs = std::filesystem;
using detail::messageNumber;
using detail::YamlFields;

// max |R^T R - I| and det R: how far `rot` is from a rotation.
std::pair<double, double> rotationError(const Eigen::Matrix3d& rot) {
  return {(rot.transpose() * rot - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(),
          rot.determinant()};
}

bool isRotation(const Eigen::Matrix3d& rot) {
  const auto [ortho_error, det] = rotationError(rot);
  return ortho_error <= kRotationTolerance && std::fabs(det - 1.0) <= kRotationTolerance;
}

std::string writtenNumber(double v) {
  if (std::fabs(v) < 1e-15) v = 0.0;  // no "-0" in the file
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.12g", v);
  return buf;
}

// Why the reader would refuse `c` ("" when it would not), as "key 'camera.fx': reason".
std::string unwritable(const msg::StereoCalibration& c) {
  const msg::CameraIntrinsics& in = c.left;
  auto finite = [](double v) { return std::isfinite(v); };
  if (in.width == 0 || in.width > 2147483647u) return "key 'camera.width': must be positive";
  if (in.height == 0 || in.height > 2147483647u) return "key 'camera.height': must be positive";
  if (!(in.fx > 0.0) || !finite(in.fx)) return "key 'camera.fx': must be positive and finite";
  if (!(in.fy > 0.0) || !finite(in.fy)) return "key 'camera.fy': must be positive and finite";
  if (!finite(in.cx)) return "key 'camera.cx': must be finite";
  if (!finite(in.cy)) return "key 'camera.cy': must be finite";
  if (!(c.baseline > 0.0) || !finite(c.baseline)) {
    return "key 'camera.baseline': must be positive and finite";
  }
  const Eigen::Matrix3d rot = c.laser_to_camera.linear();
  if (!rot.allFinite() || !isRotation(rot)) {
    return "key 'laser_to_camera.rotation': not a rotation matrix within " +
           messageNumber(kRotationTolerance);
  }
  if (!c.laser_to_camera.translation().allFinite()) {
    return "key 'laser_to_camera.translation': must be finite";
  }
  if (!(c.laser_height >= 0.0) || !finite(c.laser_height)) {
    return "key 'laser_height': must be finite and not negative";
  }
  return "";
}

}  // namespace

Calibration loadCalibration(const fs::path& path) {
  const YAML::Node root = detail::loadYamlFile(path, "calibration file");
  if (!root.IsMap()) {
    throw InputError(path.string() +
                     ":1: a calibration file is a map with keys 'camera' and 'laser_to_camera'");
  }

  const YamlFields r(path);
  Calibration c;
  c.path = path;

  const YAML::Node cam = r.map(root, "", "camera");
  msg::CameraIntrinsics& in = c.stereo.left;
  in.width = r.positiveInteger(r.child(cam, "camera", "width"), "camera.width");
  in.height = r.positiveInteger(r.child(cam, "camera", "height"), "camera.height");
  in.fx = r.positive(r.child(cam, "camera", "fx"), "camera.fx", "a focal length");
  in.fy = r.positive(r.child(cam, "camera", "fy"), "camera.fy", "a focal length");
  in.cx = r.number(r.child(cam, "camera", "cx"), "camera.cx");
  in.cy = r.number(r.child(cam, "camera", "cy"), "camera.cy");
  c.stereo.baseline = r.positive(r.child(cam, "camera", "baseline"), "camera.baseline",
                                 "the baseline (metres, right camera at +baseline along x)");

  const YAML::Node ext = r.map(root, "", "laser_to_camera");
  const YAML::Node rot_node = r.child(ext, "laser_to_camera", "rotation");
  const std::vector<double> rv = r.numbers(rot_node, "laser_to_camera.rotation", 9);
  const std::vector<double> tv =
      r.numbers(r.child(ext, "laser_to_camera", "translation"), "laser_to_camera.translation", 3);

  Eigen::Matrix3d rot;
  rot << rv[0], rv[1], rv[2], rv[3], rv[4], rv[5], rv[6], rv[7], rv[8];
  if (!isRotation(rot)) {
    const auto [ortho_error, det] = rotationError(rot);
    std::string reason = "not a rotation matrix: max |R^T R - I| = " + messageNumber(ortho_error) +
                         ", det = " + messageNumber(det) + " (both must be within " +
                         messageNumber(kRotationTolerance) + " of a rotation's 0 and 1)";
    if (det < 0) reason += "; the determinant is negative, so this is a reflection";
    r.fail(rot_node, "laser_to_camera.rotation", reason);
  }
  // Within tolerance: snap to the nearest rotation so downstream maths sees an exact one.
  const Eigen::Quaterniond q = Eigen::Quaterniond(rot).normalized();
  c.stereo.laser_to_camera = Eigen::Isometry3d::Identity();
  c.stereo.laser_to_camera.linear() = q.toRotationMatrix();
  c.stereo.laser_to_camera.translation() = Eigen::Vector3d(tv[0], tv[1], tv[2]);

  const YAML::Node height = YamlFields::optional(root, "laser_height");
  if (height.IsDefined()) {
    c.stereo.laser_height = r.number(height, "laser_height");
    if (c.stereo.laser_height < 0.0) {
      r.fail(height, "laser_height",
             "must not be negative (metres above the floor), got " +
                 messageNumber(c.stereo.laser_height));
    }
  }

  r.collectUnknown(root, "", {"camera", "laser_to_camera", "laser_height"}, c.unknown_keys);
  r.collectUnknown(cam, "camera", {"width", "height", "fx", "fy", "cx", "cy", "baseline"},
                   c.unknown_keys);
  r.collectUnknown(ext, "laser_to_camera", {"rotation", "translation"}, c.unknown_keys);
  return c;
}

std::string formatCalibration(const msg::StereoCalibration& c, const std::string& comment) {
  const std::string why = unwritable(c);
  if (!why.empty()) throw RuntimeError("calibration not written: " + why);
  const msg::CameraIntrinsics& in = c.left;
  const Eigen::Matrix3d r = c.laser_to_camera.linear();
  const Eigen::Vector3d t = c.laser_to_camera.translation();
  auto n = writtenNumber;
  std::string out;
  std::istringstream lines(comment);
  for (std::string line; std::getline(lines, line);) out += "# " + line + "\n";
  out += "camera:\n";
  out += "  width: " + std::to_string(in.width) + "\n";
  out += "  height: " + std::to_string(in.height) + "\n";
  out += "  fx: " + n(in.fx) + "\n";
  out += "  fy: " + n(in.fy) + "\n";
  out += "  cx: " + n(in.cx) + "\n";
  out += "  cy: " + n(in.cy) + "\n";
  out += "  baseline: " + n(c.baseline) + "\n";
  out += "laser_to_camera:\n";
  out += "  rotation: [" + n(r(0, 0)) + ", " + n(r(0, 1)) + ", " + n(r(0, 2)) + ",\n";
  out += "             " + n(r(1, 0)) + ", " + n(r(1, 1)) + ", " + n(r(1, 2)) + ",\n";
  out += "             " + n(r(2, 0)) + ", " + n(r(2, 1)) + ", " + n(r(2, 2)) + "]\n";
  out += "  translation: [" + n(t.x()) + ", " + n(t.y()) + ", " + n(t.z()) + "]\n";
  out += "laser_height: " + n(c.laser_height) + "\n";
  return out;
}

void saveCalibration(const fs::path& path, const msg::StereoCalibration& c,
                     const std::string& comment) {
  const std::string why = unwritable(c);
  if (!why.empty()) {
    throw RuntimeError("cannot write calibration file '" + path.string() + "': " + why);
  }
  writeFileAtomically(path, formatCalibration(c, comment));
}

}  // namespace strata::formats
