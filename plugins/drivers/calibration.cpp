#include "calibration.h"

#include <yaml-cpp/yaml.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>

#include "strata/error.h"

namespace strata::drivers {
namespace {

namespace fs = std::filesystem;

std::string formatNumber(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

// Walks the document, turning every problem into "FILE:LINE: key 'a.b': reason".
class Reader {
 public:
  explicit Reader(fs::path path) : path_(std::move(path)) {}

  [[noreturn]] void fail(const YAML::Node& at, const std::string& key,
                         const std::string& reason) const {
    throw InputError(where(at) + "key '" + key + "': " + reason);
  }
  std::string where(const YAML::Node& at) const {
    // yaml-cpp counts lines from 0; editors and compilers count from 1.
    const int line = at.IsDefined() ? at.Mark().line : -1;
    return path_.string() + ":" + (line >= 0 ? std::to_string(line + 1) : std::string("?")) + ": ";
  }

  // The child `name` of map `parent` (whose own key is `parent_key`), which must exist.
  YAML::Node child(const YAML::Node& parent, const std::string& parent_key,
                   const std::string& name) const {
    const std::string key = parent_key.empty() ? name : parent_key + "." + name;
    const YAML::Node n = parent[name];
    if (!n.IsDefined() || n.IsNull()) {
      fail(parent, key,
           "missing" + (parent_key.empty() ? std::string() : " from '" + parent_key + "'"));
    }
    return n;
  }

  YAML::Node map(const YAML::Node& parent, const std::string& parent_key,
                 const std::string& name) const {
    const YAML::Node n = child(parent, parent_key, name);
    if (!n.IsMap()) fail(n, join(parent_key, name), "expected a map of keys");
    return n;
  }

  double number(const YAML::Node& n, const std::string& key) const {
    if (!n.IsScalar()) fail(n, key, "expected a number, got a " + kindName(n));
    double v = 0.0;
    try {
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      fail(n, key, "expected a number, got '" + n.Scalar() + "'");
    }
    if (!std::isfinite(v)) fail(n, key, "expected a finite number, got '" + n.Scalar() + "'");
    return v;
  }

  double positive(const YAML::Node& n, const std::string& key, const std::string& what) const {
    const double v = number(n, key);
    if (!(v > 0.0)) fail(n, key, what + " must be positive, got " + formatNumber(v));
    return v;
  }

  std::uint32_t positiveInteger(const YAML::Node& n, const std::string& key) const {
    if (!n.IsScalar()) fail(n, key, "expected a positive integer, got a " + kindName(n));
    long long v = 0;
    try {
      v = n.as<long long>();
    } catch (const YAML::Exception&) {
      fail(n, key, "expected a positive integer (pixels), got '" + n.Scalar() + "'");
    }
    if (v <= 0 || v > std::numeric_limits<std::int32_t>::max()) {
      fail(n, key, "expected a positive integer (pixels), got " + std::to_string(v));
    }
    return static_cast<std::uint32_t>(v);
  }

  std::vector<double> numbers(const YAML::Node& n, const std::string& key,
                              std::size_t count) const {
    if (!n.IsSequence() || n.size() != count) {
      fail(n, key,
           "expected a list of " + std::to_string(count) + " numbers, got " +
               (n.IsSequence() ? "a list of " + std::to_string(n.size()) : "a " + kindName(n)));
    }
    std::vector<double> out;
    for (std::size_t i = 0; i < count; ++i) {
      out.push_back(number(n[i], key + "[" + std::to_string(i) + "]"));
    }
    return out;
  }

  // Records keys of `n` outside `known` (a misspelt optional key would otherwise vanish).
  void collectUnknown(const YAML::Node& n, const std::string& parent_key,
                      const std::set<std::string>& known, std::vector<std::string>& out) const {
    for (auto it = n.begin(); it != n.end(); ++it) {
      const std::string name = it->first.IsScalar() ? it->first.Scalar() : "?";
      if (known.count(name) == 0) {
        out.push_back(where(it->first) + "unknown key '" + join(parent_key, name) + "' (ignored)");
      }
    }
  }

  static std::string join(const std::string& a, const std::string& b) {
    return a.empty() ? b : a + "." + b;
  }
  static std::string kindName(const YAML::Node& n) {
    if (n.IsMap()) return "map";
    if (n.IsSequence()) return "list";
    if (n.IsNull()) return "null value";
    return "scalar";
  }

 private:
  fs::path path_;
};

}  // namespace

Calibration loadCalibration(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    throw InputError("calibration file '" + path.string() + "' " +
                     (fs::exists(path, ec) ? "is not a regular file" : "does not exist"));
  }
  YAML::Node root;
  try {
    root = YAML::LoadFile(path.string());
  } catch (const YAML::ParserException& e) {
    throw InputError(path.string() + ":" + std::to_string(e.mark.line + 1) +
                     ": not valid YAML: " + e.msg);
  } catch (const YAML::Exception& e) {
    throw InputError("cannot read calibration file '" + path.string() + "': " + e.what());
  }
  if (!root.IsMap()) {
    throw InputError(path.string() +
                     ":1: a calibration file is a map with keys 'camera' and 'laser_to_camera'");
  }

  Reader r(path);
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
  const double ortho_error =
      (rot.transpose() * rot - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  const double det = rot.determinant();
  if (ortho_error > kRotationTolerance || std::fabs(det - 1.0) > kRotationTolerance) {
    std::string reason = "not a rotation matrix: max |R^T R - I| = " + formatNumber(ortho_error) +
                         ", det = " + formatNumber(det) + " (both must be within " +
                         formatNumber(kRotationTolerance) + " of a rotation's 0 and 1)";
    if (det < 0) reason += "; the determinant is negative, so this is a reflection";
    r.fail(rot_node, "laser_to_camera.rotation", reason);
  }
  // Within tolerance: snap to the nearest rotation so downstream maths sees an exact one.
  const Eigen::Quaterniond q = Eigen::Quaterniond(rot).normalized();
  c.stereo.laser_to_camera = Eigen::Isometry3d::Identity();
  c.stereo.laser_to_camera.linear() = q.toRotationMatrix();
  c.stereo.laser_to_camera.translation() = Eigen::Vector3d(tv[0], tv[1], tv[2]);

  const YAML::Node height = root["laser_height"];
  if (height.IsDefined() && !height.IsNull()) {
    c.laser_height = r.number(height, "laser_height");
    c.stereo.laser_height = c.laser_height;
    if (c.laser_height < 0.0) {
      r.fail(height, "laser_height",
             "must not be negative (metres above the floor), got " + formatNumber(c.laser_height));
    }
  }

  r.collectUnknown(root, "", {"camera", "laser_to_camera", "laser_height"}, c.unknown_keys);
  r.collectUnknown(cam, "camera", {"width", "height", "fx", "fy", "cx", "cy", "baseline"},
                   c.unknown_keys);
  r.collectUnknown(ext, "laser_to_camera", {"rotation", "translation"}, c.unknown_keys);
  return c;
}

}  // namespace strata::drivers
