#include "scene.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <tuple>

#include "capture.h"
#include "param_schema.h"
#include "path.h"
#include "render.h"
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

// Where a problem is reported: a place in the file, or the --set flag that wrote the value.
struct Where {
  YamlMark mark;
  int flag = -1;  // index into the overrides, or -1: the file
};

struct Problem {
  Where where;
  std::string message;
};

// One --set KEY=VALUE, split and parsed.
struct Override {
  std::string flag;                // "--set KEY=VALUE", as messages name it
  std::vector<std::string> key;    // the dotted path
  json value;                      // the value parsed as YAML
  std::vector<std::string> owned;  // the path at and below which the document is this flag's
};

// Key segments as the scene's keys are spelled; '.' separates them, so none is empty.
bool validSegment(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-';
  });
}

// Splits and parses one flag; its problems throw at once, before the file's text is parsed.
Override parseOverride(const std::string& text) {
  Override ov;
  ov.flag = "--set " + text;
  // One line: the flag is recorded as a comment line in the dataset's scene.yaml.
  if (text.find_first_of("\r\n") != std::string::npos) {
    throw InputError(ov.flag + ": must be one line");
  }
  const auto eq = text.find('=');
  const std::string key = text.substr(0, eq);
  std::string::size_type begin = 0;
  while (eq != std::string::npos) {
    const auto end = key.find('.', begin);
    ov.key.push_back(key.substr(begin, end == std::string::npos ? std::string::npos : end - begin));
    if (end == std::string::npos) break;
    begin = end + 1;
  }
  if (eq == std::string::npos || !std::all_of(ov.key.begin(), ov.key.end(), validSegment)) {
    throw InputError(ov.flag +
                     ": expected KEY=VALUE with KEY a dotted path of scene keys, like "
                     "robot.laser.rate_hz=40");
  }
  try {
    YamlJson parsed = runtime::parseYaml(text.substr(eq + 1));
    if (!parsed.problems.empty()) {
      throw InputError(ov.flag + ": " + parsed.problems.front().message);
    }
    ov.value = std::move(parsed.value);  // an empty value is null, which the schema refuses
  } catch (const runtime::YamlSyntaxError& e) {
    throw InputError(ov.flag + ": the value is not valid YAML: " + e.message);
  }
  return ov;
}

std::string dotted(const std::vector<std::string>& path, std::size_t n) {
  std::string out;
  for (std::size_t i = 0; i < n; ++i) out += (i > 0 ? "." : "") + path[i];
  return out;
}

// Writes ov.value at ov.key in `doc`, creating the maps on the way that the file leaves out
// (`--set ceiling.height=3` on a scene without a ceiling), and records in ov.owned the
// shallowest path it created or replaced.
void applyOverride(json& doc, Override& ov) {
  json* node = &doc;
  ov.owned.clear();
  for (std::size_t i = 0; i < ov.key.size(); ++i) {
    if (node->is_array()) {
      // Boxes are a list: a box is changed in the file, or the whole list with --set boxes=[...].
      throw InputError(ov.flag + ": '" + dotted(ov.key, i) +
                       "' is a list; --set does not index into lists (set the whole list)");
    }
    if (!node->is_object()) {
      throw InputError(ov.flag + ": '" + dotted(ov.key, i) + "' is a " + node->type_name() +
                       ", not a mapping, so it has no '" + ov.key[i] + "'");
    }
    json& child = (*node)[ov.key[i]];
    const bool last = i + 1 == ov.key.size();
    if (ov.owned.empty() && (last || child.is_null())) {
      ov.owned.assign(ov.key.begin(), ov.key.begin() + static_cast<std::ptrdiff_t>(i) + 1);
    }
    if (last) {
      child = ov.value;
    } else {
      if (child.is_null()) child = json::object();
      node = &child;
    }
  }
}

bool startsWith(const std::vector<std::string>& path, const std::vector<std::string>& prefix) {
  return prefix.size() <= path.size() && std::equal(prefix.begin(), prefix.end(), path.begin());
}

// " (line 7)" for a box written in the file; nothing for one that a --set flag wrote.
std::string lineNote(const Box& box) {
  return box.line > 0 ? " (line " + std::to_string(box.line) + ")" : "";
}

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

// The `calibration:` section (a capture, capture.h), its checks located by `at`.
template <typename At>
void readCalibration(const json& cal, const At& at, Scene& s, std::vector<Problem>& problems) {
  CalibrationConfig& c = s.calibration;
  c.present = true;
  const json& b = cal["board"];
  c.board.apex_up = b["apex"].get<std::string>() == "up";
  c.board.base = b["base"].get<double>();
  c.board.height = b["height"].get<double>();
  c.board.elevation = b["elevation"].get<double>();
  c.board.texture = Texture{Texture::Kind::kPlain, 0.04, 0.8, 230.0};
  if (b.contains("texture")) c.board.texture = readTexture(b["texture"], 230.0);
  c.interval = cal["interval"].get<double>();
  c.scans_per_pose = cal["scans_per_pose"].get<int>();
  if ((c.scans_per_pose - 1) / s.laser.rate_hz >= c.interval) {
    problems.push_back({at({"calibration", "scans_per_pose"}),
                        "calibration: " + std::to_string(c.scans_per_pose) + " scans at " +
                            fmt(s.laser.rate_hz) + " Hz take longer than the interval of " +
                            fmt(c.interval) + " s between poses"});
  }
  const json& poses = cal["poses"];
  if (poses.is_object()) {
    c.random = true;
    c.count = poses["count"].get<int>();
    auto range = [&](const char* key, double scale, Range fallback) {
      if (!poses.contains(key)) return fallback;
      const Range r{poses[key][0].get<double>() * scale, poses[key][1].get<double>() * scale};
      if (!(r.lo <= r.hi)) {
        problems.push_back({at({"calibration", "poses", key, "1"}),
                            std::string("calibration.poses.") + key + ": the range [" +
                                fmt(r.lo / scale) + ", " + fmt(r.hi / scale) +
                                "] runs backwards (the first value is the lower bound)"});
      }
      return r;
    };
    c.distance = range("distance", 1.0, {});
    c.lateral = range("lateral", 1.0, {});
    c.yaw = range("yaw_deg", kDeg, {});
    c.tilt = range("tilt_deg", kDeg, {});
    c.elevation = range("elevation", 1.0, {c.board.elevation, c.board.elevation});
  } else {
    for (std::size_t i = 0; i < poses.size(); ++i) {
      const json& q = poses[i];
      BoardPose p;
      p.distance = q["distance"].get<double>();
      p.lateral = q.value("lateral", 0.0);
      p.yaw = q.value("yaw_deg", 0.0) * kDeg;
      p.tilt = q.value("tilt_deg", 0.0) * kDeg;
      p.elevation = q.value("elevation", c.board.elevation);
      p.line = at({"calibration", "poses", std::to_string(i)}).mark.line;
      c.poses.push_back(p);
    }
  }
  // The poses' geometry needs the rest of the scene right; its own problems come after.
  if (!problems.empty()) return;
  if (!c.random) {
    for (std::size_t i = 0; i < c.poses.size(); ++i) {
      const std::string why = placementProblem(s, c.poses[i]);
      if (!why.empty()) {
        problems.push_back({at({"calibration", "poses", std::to_string(i)}),
                            "calibration.poses[" + std::to_string(i) + "]: " + why});
      }
    }
  } else {
    try {
      capturePoses(s);
    } catch (const InputError& e) {
      problems.push_back({at({"calibration", "poses"}), e.what()});
    }
  }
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

Scene loadScene(const fs::path& file, const std::vector<std::string>& overrides) {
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
  return parseScene(text.str(), file.string(), overrides);
}

Scene parseScene(const std::string& text, const std::string& name,
                 const std::vector<std::string>& overrides) {
  std::vector<Override> ovs;
  for (const std::string& o : overrides) ovs.push_back(parseOverride(o));

  auto fail = [&](std::vector<Problem> problems) {
    // The flags' problems first, in flag order (as `strata run --set` does), then the file's.
    std::stable_sort(problems.begin(), problems.end(), [](const Problem& a, const Problem& b) {
      const auto rank = [](const Where& w) {
        return std::make_tuple(w.flag < 0, w.flag, w.mark.line, w.mark.column);
      };
      return rank(a.where) < rank(b.where);
    });
    const Problem& p = problems.front();
    std::string msg = (p.where.flag >= 0 ? ovs[p.where.flag].flag
                                         : name + ":" + std::to_string(p.where.mark.line) + ":" +
                                               std::to_string(p.where.mark.column)) +
                      ": " + p.message;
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
    fail({{{e.where}, "YAML syntax error: " + e.message}});
  }
  if (y.empty) fail({{{YamlMark{1, 1}}, "empty scene file"}});

  // Before the schema, so that a flag's value is checked like the file's. A document that is
  // not a mapping gets none: the schema's complaint about the file is the one that matters.
  if (y.value.is_object()) {
    for (Override& ov : ovs) applyOverride(y.value, ov);
  }
  // A value at or below what a flag wrote is the flag's (the last such flag: later flags win);
  // y's marks there are stale, they point at what the file had before.
  auto at = [&](const std::vector<std::string>& path) {
    for (int i = static_cast<int>(ovs.size()) - 1; i >= 0; --i) {
      if (!ovs[i].owned.empty() && startsWith(path, ovs[i].owned)) return Where{YamlMark{}, i};
    }
    return Where{y.locate(path)};
  };

  std::vector<Problem> problems;
  for (const auto& p : y.problems) problems.push_back({{p.where}, p.message});
  for (const auto& v : sceneSchema().validate(y.value)) {
    const bool unknown_key = v.message.rfind("unknown key", 0) == 0;
    const std::string subject = readablePath(
        y.value, unknown_key ? std::vector<std::string>(v.path.begin(), v.path.end() - 1) : v.path);
    problems.push_back({at(v.path), (subject.empty() ? "" : subject + ": ") + v.message});
  }
  if (!problems.empty()) fail(problems);

  json doc = y.value;
  sceneSchema().fillDefaults(doc);

  Scene s;
  s.file = name;
  // The dataset's copy of the scene records the flags as comments: the text stays the file's,
  // valid YAML, and the comment lines say how it was varied. After a byte order mark, which
  // YAML allows only at the very start.
  const std::size_t bom = text.rfind("\xEF\xBB\xBF", 0) == 0 ? 3 : 0;
  s.text = text.substr(0, bom);
  for (const Override& ov : ovs) s.text += "# strata sim " + ov.flag + "\n";
  if (!ovs.empty()) {
    s.text += "# (this file, rendered with the --set overrides above applied in order)\n";
  }
  s.text += text.substr(bom);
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
    box.line = at({"boxes", idx}).mark.line;  // 0 for a box that a flag wrote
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
      const int first_line = at({"boxes", std::to_string(it->second)}).mark.line;
      problems.push_back(
          {at({"boxes", idx, "name"}),
           "box name '" + box.name + "' is used twice" +
               (first_line > 0 ? " (first at line " + std::to_string(first_line) + ")" : "")});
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
  s.camera.ahead_of_laser = c["ahead_of_laser"].get<double>();
  s.camera.left_of_laser = c["left_of_laser"].get<double>();
  s.camera.yaw = c["yaw_deg"].get<double>() * kDeg;
  s.camera.roll = c["roll_deg"].get<double>() * kDeg;
  if (robot.contains("path")) {
    const json& p = robot["path"];
    for (const auto& w : p["waypoints"]) s.path.waypoints.emplace_back(w[0], w[1]);
    s.path.speed = p["speed"].get<double>();
    s.path.turn_rate = p["turn_rate_deg"].get<double>() * kDeg;
  } else if (!doc.contains("calibration")) {
    // Not the schema's to say: a capture stands still and needs no path.
    problems.push_back({at({"robot"}),
                        "robot: missing required key \"path\" (only a scene with "
                        "a calibration: section, a capture, goes without one)"});
  }
  const json& g = doc["ground_truth"];
  s.ground_truth.resolution = g["resolution"].get<double>();
  s.ground_truth.z_min = g["z_min"].get<double>();
  s.ground_truth.z_max = g["z_max"].get<double>();
  if (!(s.ground_truth.z_min < s.ground_truth.z_max)) {
    // At z_max, unless only z_min came from a flag: then the flag is the one to name.
    Where w = at({"ground_truth", "z_max"});
    if (const Where w_min = at({"ground_truth", "z_min"}); w.flag < 0 && w_min.flag >= 0) w = w_min;
    problems.push_back({w, "ground_truth: z_min " + fmt(s.ground_truth.z_min) +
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
        problems.push_back(
            {mark, "robot.path: the leg from waypoint " + std::to_string(i) + " to " +
                       std::to_string(i + 1) + " runs into box '" + box.name + "'" + lineNote(box) +
                       ": it passes " + fmt(std::round(d * 1000) / 1000) +
                       " m from it, closer than robot.radius " + fmt(s.robot_radius) + " m"});
      }
    }
  }
  if (doc.contains("calibration")) readCalibration(doc["calibration"], at, s, problems);
  if (!problems.empty()) fail(problems);
  return s;
}

std::vector<std::string> unseenBoxes(const Scene& scene, double max_distance) {
  std::vector<std::string> out;
  if (scene.calibration.present) return out;
  const Trajectory traj(scene.path);
  const std::vector<double> times = traj.sampleTimes(scene.camera.rate_hz);
  for (const Box& box : scene.boxes) {
    if (box.min.z() <= scene.laser.height) continue;  // the laser sees it (or it reaches down)
    bool seen = false;
    for (std::size_t k = 0; k < times.size() && !seen; k += 1) {
      const Eigen::Isometry3d world_to_camera =
          cameraPose(scene, traj.at(times[k]), false).inverse();
      // Corners and the centre of the box: any one in the image and near enough is a sighting.
      for (int corner = 0; corner < 9 && !seen; ++corner) {
        Eigen::Vector3d q = 0.5 * (box.min + box.max);
        if (corner < 8) {
          q = {corner & 1 ? box.max.x() : box.min.x(), corner & 2 ? box.max.y() : box.min.y(),
               corner & 4 ? box.max.z() : box.min.z()};
        }
        const Eigen::Vector3d qc = world_to_camera * q;
        Eigen::Vector2d px;
        if (qc.z() < 0.1 || qc.norm() > max_distance || !projectToImage(scene.camera, qc, px)) {
          continue;
        }
        seen = px.x() >= 0 && px.x() <= scene.camera.width - 1 && px.y() >= 0 &&
               px.y() <= scene.camera.height - 1;
      }
    }
    if (!seen) {
      out.push_back("box '" + box.name + "'" + lineNote(box) +
                    " is above the laser plane and never in the camera's view within " +
                    fmt(max_distance) + " m");
    }
  }
  return out;
}

}  // namespace strata::sim
