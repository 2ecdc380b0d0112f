#include "scene.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "param_schema.h"
#include "path.h"
#include "scene_schema.h"
#include "strata/error.h"
#include "yaml_json.h"

namespace strata::sim {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using runtime::YamlJson;
using runtime::YamlMark;

constexpr double kDeg = M_PI / 180.0;

const runtime::ParamSchema& sceneSchema() {
  static const runtime::ParamSchema schema(json::parse(strata_schemas::scene_schema));
  return schema;
}

struct Problem {
  YamlMark where;
  std::string message;
};

// FNV-1a: a stable hash of a name, so a box keeps its shade when others are added.
std::uint64_t nameHash(const std::string& s) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
  return h;
}

bool isIndex(const std::string& t) {
  return !t.empty() && std::all_of(t.begin(), t.end(), [](char c) { return c >= '0' && c <= '9'; });
}

// "robot.laser.rate_hz", with a box named: "box 'wall_s' max".
std::string readablePath(const json& doc, const std::vector<std::string>& path) {
  std::string out;
  std::size_t i = 0;
  if (path.size() >= 2 && path[0] == "boxes" && isIndex(path[1])) {
    const std::size_t k = std::stoul(path[1]);
    const json& boxes = doc["boxes"];
    if (boxes.is_array() && k < boxes.size() && boxes[k].is_object() && boxes[k].contains("name") &&
        boxes[k]["name"].is_string()) {
      out = "box '" + boxes[k]["name"].get<std::string>() + "'";
    } else {
      out = "boxes[" + path[1] + "]";
    }
    i = 2;
    if (i < path.size()) out += " ";
    for (bool first = true; i < path.size(); ++i, first = false) {
      out += isIndex(path[i]) ? "[" + path[i] + "]" : (first ? "" : ".") + path[i];
    }
    return out;
  }
  for (; i < path.size(); ++i) {
    out += isIndex(path[i]) ? "[" + path[i] + "]" : (out.empty() ? "" : ".") + path[i];
  }
  return out;
}

Texture readTexture(const json& t, double default_shade) {
  Texture tex;
  tex.kind = t.value("kind", "plain") == "noise" ? Texture::Kind::kNoise : Texture::Kind::kPlain;
  tex.scale = t.value("scale", 0.04);
  tex.contrast = t.value("contrast", 0.8);
  tex.shade = t.value("shade", default_shade);
  return tex;
}

Eigen::Vector3d vec3(const json& a) {
  return {a[0].get<double>(), a[1].get<double>(), a[2].get<double>()};
}

// Distance from point p to the axis-aligned rectangle [lo, hi] (0 inside).
double pointRectDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& lo,
                         const Eigen::Vector2d& hi) {
  const double dx = std::max({lo.x() - p.x(), 0.0, p.x() - hi.x()});
  const double dy = std::max({lo.y() - p.y(), 0.0, p.y() - hi.y()});
  return std::hypot(dx, dy);
}

double pointSegmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                            const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

// Whether segment a-b meets the rectangle [lo, hi]: slab clipping (Liang-Barsky).
bool segmentHitsRect(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& lo,
                     const Eigen::Vector2d& hi) {
  double t0 = 0.0, t1 = 1.0;
  const Eigen::Vector2d d = b - a;
  for (int k = 0; k < 2; ++k) {
    if (std::abs(d[k]) < 1e-15) {
      if (a[k] < lo[k] || a[k] > hi[k]) return false;
      continue;
    }
    double ta = (lo[k] - a[k]) / d[k], tb = (hi[k] - a[k]) / d[k];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

// Distance between segment a-b and rectangle [lo, hi]: 0 if they meet, else the least of the
// endpoint-to-rectangle and corner-to-segment distances (the closest pair of two disjoint
// convex polygons always involves a vertex of one of them).
double segmentRectDistance(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                           const Eigen::Vector2d& lo, const Eigen::Vector2d& hi) {
  if (segmentHitsRect(a, b, lo, hi)) return 0.0;
  double d = std::min(pointRectDistance(a, lo, hi), pointRectDistance(b, lo, hi));
  for (const Eigen::Vector2d& c :
       {lo, hi, Eigen::Vector2d(lo.x(), hi.y()), Eigen::Vector2d(hi.x(), lo.y())}) {
    d = std::min(d, pointSegmentDistance(c, a, b));
  }
  return d;
}

std::string fmt(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

}  // namespace

int LaserConfig::beams() const { return static_cast<int>(std::floor(fov / step + 1e-9)) + 1; }

double CameraConfig::fx() const { return 0.5 * width / std::tan(0.5 * hfov); }

std::array<double, 4> Scene::bounds() const {
  std::array<double, 4> b{1e300, 1e300, -1e300, -1e300};
  for (const Box& box : boxes) {
    b[0] = std::min(b[0], box.min.x());
    b[1] = std::min(b[1], box.min.y());
    b[2] = std::max(b[2], box.max.x());
    b[3] = std::max(b[3], box.max.y());
  }
  return b;
}

Scene loadScene(const fs::path& file) {
  std::error_code ec;
  if (fs::is_directory(file, ec)) {
    throw InputError("cannot read scene " + file.string() + ": " + std::strerror(EISDIR));
  }
  errno = 0;
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    throw InputError("cannot read scene " + file.string() + ": " +
                     std::strerror(errno != 0 ? errno : ENOENT));
  }
  std::ostringstream text;
  text << in.rdbuf();
  return parseScene(text.str(), file.string());
}

Scene parseScene(const std::string& text, const std::string& name) {
  auto fail = [&](std::vector<Problem> problems) {
    std::stable_sort(problems.begin(), problems.end(), [](const Problem& a, const Problem& b) {
      return std::make_pair(a.where.line, a.where.column) <
             std::make_pair(b.where.line, b.where.column);
    });
    const Problem& p = problems.front();
    std::string msg = name + ":" + std::to_string(p.where.line) + ":" +
                      std::to_string(p.where.column) + ": " + p.message;
    if (problems.size() > 1) {
      const std::size_t more = problems.size() - 1;
      msg += " (and " + std::to_string(more) + " more problem" + (more > 1 ? "s" : "") + ")";
    }
    throw InputError(msg);
  };

  YamlJson y;
  try {
    y = runtime::parseYaml(text);
  } catch (const runtime::YamlSyntaxError& e) {
    fail({{e.where, "YAML syntax error: " + e.message}});
  }
  if (y.empty) fail({{YamlMark{1, 1}, "empty scene file"}});

  std::vector<Problem> problems;
  for (const auto& p : y.problems) problems.push_back({p.where, p.message});
  for (const auto& v : sceneSchema().validate(y.value)) {
    const bool unknown_key = v.message.rfind("unknown key", 0) == 0;
    const std::string subject = readablePath(
        y.value, unknown_key ? std::vector<std::string>(v.path.begin(), v.path.end() - 1) : v.path);
    problems.push_back({y.locate(v.path), (subject.empty() ? "" : subject + ": ") + v.message});
  }
  if (!problems.empty()) fail(problems);

  json doc = y.value;
  sceneSchema().fillDefaults(doc);
  auto at = [&](std::vector<std::string> path) { return y.locate(path); };

  Scene s;
  s.file = name;
  s.text = text;
  s.name = doc["scene"].get<std::string>();
  s.seed = doc["seed"].get<std::uint64_t>();

  const json& boxes = doc["boxes"];
  std::map<std::string, std::size_t> first_of;
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    const json& b = boxes[i];
    const std::string idx = std::to_string(i);
    Box box;
    box.name = b["name"].get<std::string>();
    box.min = vec3(b["min"]);
    box.max = vec3(b["max"]);
    box.line = at({"boxes", idx}).line;
    const double shade = 70.0 + static_cast<double>(nameHash(box.name) % 121);
    box.texture = b.contains("texture") ? readTexture(b["texture"], shade) : Texture{};
    if (!b.contains("texture")) box.texture.shade = shade;
    static const char* kAxis[] = {"x", "y", "z"};
    for (int k = 0; k < 3; ++k) {
      if (!(box.min[k] < box.max[k])) {
        problems.push_back({at({"boxes", idx, "max", std::to_string(k)}),
                            "box '" + box.name + "' is inverted: min." + kAxis[k] + " " +
                                fmt(box.min[k]) + " is not below max." + kAxis[k] + " " +
                                fmt(box.max[k])});
      }
    }
    if (auto [it, fresh] = first_of.emplace(box.name, i); !fresh) {
      problems.push_back({at({"boxes", idx, "name"}),
                          "box name '" + box.name + "' is used twice (first at line " +
                              std::to_string(at({"boxes", std::to_string(it->second)}).line) +
                              ")"});
    }
    s.boxes.push_back(std::move(box));
  }

  s.floor.present = true;
  s.floor.texture = Texture{Texture::Kind::kNoise, 0.05, 0.6, 110.0};
  if (doc.contains("floor") && doc["floor"].contains("texture")) {
    s.floor.texture = readTexture(doc["floor"]["texture"], 110.0);
  }
  if (doc.contains("ceiling")) {
    s.ceiling.present = true;
    s.ceiling.height = doc["ceiling"]["height"].get<double>();
    s.ceiling.texture = doc["ceiling"].contains("texture")
                            ? readTexture(doc["ceiling"]["texture"], 170.0)
                            : Texture{Texture::Kind::kNoise, 0.08, 0.5, 170.0};
  }

  const json& robot = doc["robot"];
  s.robot_radius = robot["radius"].get<double>();
  s.robot_height = robot["height"].get<double>();
  const json& l = robot["laser"];
  s.laser.height = l["height"].get<double>();
  s.laser.fov = l["fov_deg"].get<double>() * kDeg;
  s.laser.step = l["step_deg"].get<double>() * kDeg;
  s.laser.max_range = l["max_range"].get<double>();
  s.laser.range_sigma = l["range_sigma"].get<double>();
  s.laser.rate_hz = l["rate_hz"].get<double>();
  const json& c = robot["camera"];
  s.camera.above_laser = c["above_laser"].get<double>();
  s.camera.baseline = c["baseline"].get<double>();
  s.camera.hfov = c["hfov_deg"].get<double>() * kDeg;
  s.camera.width = c["width"].get<int>();
  s.camera.height = c["height"].get<int>();
  s.camera.rate_hz = c["rate_hz"].get<double>();
  s.camera.pitch = c["pitch_deg"].get<double>() * kDeg;
  s.camera.noise_sigma = c["noise_sigma"].get<double>();
  const json& o = robot["odometry"];
  s.odometry.trans_sigma = o["trans_sigma"].get<double>();
  s.odometry.rot_sigma = o["rot_sigma_deg"].get<double>() * kDeg;
  s.odometry.drift = o["drift_deg"].get<double>() * kDeg;
  const json& p = robot["path"];
  for (const auto& w : p["waypoints"]) s.path.waypoints.emplace_back(w[0], w[1]);
  s.path.speed = p["speed"].get<double>();
  s.path.turn_rate = p["turn_rate_deg"].get<double>() * kDeg;
  const json& g = doc["ground_truth"];
  s.ground_truth.resolution = g["resolution"].get<double>();
  s.ground_truth.z_min = g["z_min"].get<double>();
  s.ground_truth.z_max = g["z_max"].get<double>();
  if (!(s.ground_truth.z_min < s.ground_truth.z_max)) {
    problems.push_back(
        {at({"ground_truth", "z_max"}), "ground_truth: z_min " + fmt(s.ground_truth.z_min) +
                                            " is not below z_max " + fmt(s.ground_truth.z_max)});
  }

  // The path: consecutive waypoints must differ (a heading needs a direction), and the
  // robot's disc must stay clear of every box it could run into.
  const auto& wp = s.path.waypoints;
  for (std::size_t i = 0; i + 1 < wp.size(); ++i) {
    const auto mark = at({"robot", "path", "waypoints", std::to_string(i + 1)});
    if ((wp[i + 1] - wp[i]).norm() < 1e-6) {
      problems.push_back({mark, "robot.path: waypoint " + std::to_string(i + 1) +
                                    " repeats waypoint " + std::to_string(i)});
      continue;
    }
    for (const Box& box : s.boxes) {
      if (box.min.z() >= s.robot_height || box.max.z() <= 0.0) continue;
      if (!(box.min.x() < box.max.x() && box.min.y() < box.max.y())) continue;
      const double d = segmentRectDistance(wp[i], wp[i + 1], box.min.head<2>(), box.max.head<2>());
      if (d < s.robot_radius) {
        problems.push_back({mark, "robot.path: the leg from waypoint " + std::to_string(i) +
                                      " to " + std::to_string(i + 1) + " runs into box '" +
                                      box.name + "' (line " + std::to_string(box.line) +
                                      "): it passes " + fmt(std::round(d * 1000) / 1000) +
                                      " m from it, closer than robot.radius " +
                                      fmt(s.robot_radius) + " m"});
      }
    }
  }
  if (!problems.empty()) fail(problems);
  return s;
}

std::vector<std::string> unseenBoxes(const Scene& scene, double max_distance) {
  std::vector<std::string> out;
  const Trajectory traj(scene.path);
  const std::vector<double> times = traj.sampleTimes(scene.camera.rate_hz);
  const double fx = scene.camera.fx();
  const double cam_z = scene.laser.height + scene.camera.above_laser;
  for (const Box& box : scene.boxes) {
    if (box.min.z() <= scene.laser.height) continue;  // the laser sees it (or it reaches down)
    bool seen = false;
    for (std::size_t k = 0; k < times.size() && !seen; k += 1) {
      const Pose2d pose = traj.at(times[k]);
      const double c = std::cos(pose.theta), sn = std::sin(pose.theta);
      const double cp = std::cos(scene.camera.pitch), sp = std::sin(scene.camera.pitch);
      // Corners and the centre of the box: any one in the image and near enough is a sighting.
      for (int corner = 0; corner < 9 && !seen; ++corner) {
        Eigen::Vector3d q = 0.5 * (box.min + box.max);
        if (corner < 8) {
          q = {corner & 1 ? box.max.x() : box.min.x(), corner & 2 ? box.max.y() : box.min.y(),
               corner & 4 ? box.max.z() : box.min.z()};
        }
        const double dx = q.x() - pose.x, dy = q.y() - pose.y, dz = q.z() - cam_z;
        const double fwd = c * dx + sn * dy, left = -sn * dx + c * dy;
        // Optical frame: z forward (pitched down by `pitch`), x right, y down.
        const double zc = cp * fwd - sp * dz;
        const double xc = -left;
        const double yc = -(sp * fwd + cp * dz);
        if (zc < 0.1 || std::sqrt(fwd * fwd + left * left + dz * dz) > max_distance) continue;
        const double u = scene.camera.cx() + fx * xc / zc, v = scene.camera.cy() + fx * yc / zc;
        seen = u >= 0 && u <= scene.camera.width - 1 && v >= 0 && v <= scene.camera.height - 1;
      }
    }
    if (!seen) {
      out.push_back("box '" + box.name + "' (line " + std::to_string(box.line) +
                    ") is above the laser plane and never in the camera's view within " +
                    fmt(max_distance) + " m");
    }
  }
  return out;
}

}  // namespace strata::sim
