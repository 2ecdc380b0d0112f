// strata info FILE: what a log, bag or dataset holds, the way `rosbag info`
// summarises a bag. The drivers' file probes (StageSpec::probe, read from the plugins'
// manifests) choose the driver, a third party's as well as the built-in ones.
// The file is played through the driver that reads it (so
// the counts are exactly what a pipeline would see), and the driver's own
// summary (topics, format) is printed beside the played streams.
#include "info.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "executor.h"
#include "file_probe.h"
#include "pipeline.h"
#include "strata/messages.h"

namespace strata::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Statistics of one played output port.
struct PortStats {
  std::string type;
  std::int64_t messages = 0;
  Time first = 0, last = 0, previous = 0;
  std::int64_t backwards = 0;  // stamps earlier than the message before on the same port
  // LaserScan
  std::size_t beams_min = std::numeric_limits<std::size_t>::max(), beams_max = 0;
  double angle_min = 0, angle_max = 0, range_max = 0;
  double valid_fraction_sum = 0;
  // Odometry / Pose2D
  double distance = 0;
  bool have_pose = false;
  Pose2d last_pose;
  // images
  std::uint32_t width = 0, height = 0;
  std::string encoding;
};

void observe(PortStats& st, const Message& m) {
  const Time t = m.header.stamp;
  if (st.messages == 0) {
    st.first = st.last = t;
  } else {
    if (t < st.previous) ++st.backwards;
    st.first = std::min(st.first, t);
    st.last = std::max(st.last, t);
  }
  st.previous = t;
  ++st.messages;
  st.type = m.typeName();
  auto addPose = [&](const Pose2d& p) {
    if (st.have_pose) st.distance += std::hypot(p.x - st.last_pose.x, p.y - st.last_pose.y);
    st.last_pose = p;
    st.have_pose = true;
  };
  if (const auto* s = dynamic_cast<const msg::LaserScan*>(&m)) {
    st.beams_min = std::min(st.beams_min, s->ranges.size());
    st.beams_max = std::max(st.beams_max, s->ranges.size());
    st.angle_min = s->angle_min;
    st.angle_max = s->angleMax();
    st.range_max = s->range_max;
    std::size_t valid = 0;
    for (std::size_t i = 0; i < s->ranges.size(); ++i) valid += s->valid(i);
    if (!s->ranges.empty()) st.valid_fraction_sum += double(valid) / double(s->ranges.size());
  } else if (const auto* o = dynamic_cast<const msg::Odometry*>(&m)) {
    addPose(o->pose);
  } else if (const auto* p = dynamic_cast<const msg::Pose2D*>(&m)) {
    addPose(p->pose);
  } else if (const auto* f = dynamic_cast<const msg::StereoFrame*>(&m)) {
    st.width = f->left.width;
    st.height = f->left.height;
    st.encoding = f->left.encoding;
  } else if (const auto* c = dynamic_cast<const msg::CameraImage*>(&m)) {
    st.width = c->image.width;
    st.height = c->image.height;
    st.encoding = c->image.encoding;
  } else if (const auto* d = dynamic_cast<const msg::DepthImage*>(&m)) {
    st.width = d->width;
    st.height = d->height;
  }
}

json toJson(const PortStats& st) {
  json j = {{"type", st.type}, {"messages", st.messages}};
  if (st.messages == 0) return j;
  j["start"] = toSeconds(st.first);
  j["end"] = toSeconds(st.last);
  j["duration"] = toSeconds(st.last - st.first);
  j["rate_hz"] = st.messages > 1 && st.last > st.first
                     ? double(st.messages - 1) / toSeconds(st.last - st.first)
                     : 0.0;
  j["stamps_backwards"] = st.backwards;
  if (st.type == msg::LaserScan::kTypeName) {
    j["beams_min"] = st.beams_min;
    j["beams_max"] = st.beams_max;
    j["angle_min_deg"] = st.angle_min * 180.0 / M_PI;
    j["angle_max_deg"] = st.angle_max * 180.0 / M_PI;
    j["range_max"] = st.range_max;
    j["valid_fraction"] = st.valid_fraction_sum / double(st.messages);
  }
  if (st.have_pose) j["distance_m"] = st.distance;
  if (st.width > 0) {
    j["width"] = st.width;
    j["height"] = st.height;
    j["encoding"] = st.encoding;
  }
  return j;
}

std::string scalarText(const json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_number_float()) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.6f", v.get<double>());
    return buf;
  }
  return v.dump();
}

// Prints a JSON summary: scalars as "key: value", arrays of objects as tables.
void printSummary(const json& summary) {
  if (!summary.is_object()) return;
  for (const auto& [k, v] : summary.items()) {
    if (!v.is_array() && !v.is_object()) std::printf("%-12s %s\n", (k + ":").c_str(),
                                                     scalarText(v).c_str());
  }
  for (const auto& [k, v] : summary.items()) {
    if (v.is_object()) {
      std::printf("%s:\n", k.c_str());
      for (const auto& [k2, v2] : v.items()) {
        std::printf("  %-20s %s\n", (k2 + ":").c_str(), v2.is_primitive() ? scalarText(v2).c_str()
                                                                          : v2.dump().c_str());
      }
    } else if (v.is_array() && !v.empty() && v.front().is_object()) {
      // Identifying columns first; the rest as the driver named them.
      std::vector<std::string> cols;
      for (const char* first : {"name", "topic", "type", "messages"}) {
        for (const auto& row : v) {
          if (row.contains(first)) {
            cols.push_back(first);
            break;
          }
        }
      }
      for (const auto& row : v) {
        for (const auto& [c, _] : row.items()) {
          if (std::find(cols.begin(), cols.end(), c) == cols.end()) cols.push_back(c);
        }
      }
      std::vector<std::size_t> width(cols.size());
      for (std::size_t i = 0; i < cols.size(); ++i) {
        width[i] = cols[i].size();
        for (const auto& row : v) {
          if (row.contains(cols[i])) width[i] = std::max(width[i], scalarText(row[cols[i]]).size());
        }
      }
      std::printf("%s:\n", k.c_str());
      std::string line = " ";
      for (std::size_t i = 0; i < cols.size(); ++i) {
        line += " " + cols[i] + std::string(width[i] - cols[i].size(), ' ');
      }
      std::printf("%s\n", line.c_str());
      for (const auto& row : v) {
        line = " ";
        for (std::size_t i = 0; i < cols.size(); ++i) {
          const std::string cell = row.contains(cols[i]) ? scalarText(row[cols[i]]) : "";
          line += " " + cell + std::string(width[i] - cell.size(), ' ');
        }
        std::printf("%s\n", line.c_str());
      }
    } else if (v.is_array()) {
      std::printf("%-12s %s\n", (k + ":").c_str(), v.dump().c_str());
    }
  }
}

std::string fmtTime(double s) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6f", s);
  return buf;
}

}  // namespace

int runInfo(const InfoArgs& args, const runtime::PluginRegistry& registry) {
  const fs::path path(args.file);
  const std::string driver =
      args.driver.empty() ? runtime::detectDriver(path, registry) : args.driver;
  const runtime::StageType* type = registry.find(driver);
  if (type == nullptr) {
    throw InputError("strata info needs stage type '" + driver +
                     "', which no loaded plugin provides (see strata plugins)");
  }
  // The driver's probe names the param that takes the file ("path" unless it says otherwise).
  const std::string param = type->spec.probe.param.empty() ? "path" : type->spec.probe.param;
  const std::string yaml = "pipeline: info\nstages:\n  - id: input\n    type: " + driver +
                           "\n    params: {" + json(param).dump() + ": " +
                           json(path.string()).dump() + "}\n";
  std::vector<runtime::Override> overrides;
  for (const auto& s : args.sets) overrides.push_back(runtime::parseOverride("input." + s));
  auto resolved =
      runtime::resolvePipeline(runtime::loadPipelineText(yaml, "strata info", overrides), registry);

  const auto& spec = resolved.types[0]->spec;
  std::vector<PortStats> ports(spec.outputs.size());
  runtime::RunOptions options;
  options.progress = args.progress;
  options.stop = args.stop;
  options.observe = [&](int, int port, const MessagePtr& m) { observe(ports[port], *m); };
  runtime::loadStageLibraries(resolved);
  const auto result = runtime::runPipeline(resolved, options);
  if (result.exit_code != 0) {
    std::fprintf(stderr, "strata: error: %s\n", result.error.c_str());
    return result.exit_code;
  }
  const auto& stats = result.stages.at(0);

  json out = {{"file", path.string()}, {"driver", driver}, {"summary", stats.summary}};
  json played = json::object();
  for (std::size_t i = 0; i < ports.size(); ++i) {
    played[spec.outputs[i].name] = toJson(ports[i]);
    if (ports[i].type.empty()) played[spec.outputs[i].name]["type"] = spec.outputs[i].type;
  }
  out["played"] = played;
  out["counters"] = stats.counters;
  out["read_seconds"] = result.wall_seconds;
  if (args.json) {
    std::printf("%s\n", out.dump(2).c_str());
    return 0;
  }

  std::printf("%-12s %s\n", "file:", path.c_str());
  std::printf("%-12s %s\n", "driver:", driver.c_str());
  printSummary(stats.summary);
  std::printf("played (%.2f s):\n", result.wall_seconds);
  for (std::size_t i = 0; i < ports.size(); ++i) {
    const PortStats& st = ports[i];
    const std::string& name = spec.outputs[i].name;
    if (st.messages == 0) {
      std::printf("  %-8s %-16s %9d\n", name.c_str(), spec.outputs[i].type.c_str(), 0);
      continue;
    }
    std::string detail;
    char buf[256];
    if (st.type == msg::LaserScan::kTypeName) {
      std::snprintf(buf, sizeof buf, "%zu%s beams, %.1f..%.1f deg, range_max %.2f m",
                    st.beams_max, st.beams_min != st.beams_max ? " (varies)" : "",
                    st.angle_min * 180.0 / M_PI, st.angle_max * 180.0 / M_PI, st.range_max);
      detail = buf;
    } else if (st.have_pose) {
      std::snprintf(buf, sizeof buf, "%.1f m travelled", st.distance);
      detail = buf;
    } else if (st.width > 0) {
      std::snprintf(buf, sizeof buf, "%ux%u %s", st.width, st.height, st.encoding.c_str());
      detail = buf;
    }
    if (st.backwards > 0) {
      detail += (detail.empty() ? "" : ", ") + std::to_string(st.backwards) + " stamps backwards";
    }
    const double dur = toSeconds(st.last - st.first);
    std::printf("  %-8s %-16s %9lld  %s .. %s (%.1f s, %.2f Hz)  %s\n", name.c_str(),
                st.type.c_str(), static_cast<long long>(st.messages),
                fmtTime(toSeconds(st.first)).c_str(), fmtTime(toSeconds(st.last)).c_str(), dur,
                st.messages > 1 && dur > 0 ? double(st.messages - 1) / dur : 0.0, detail.c_str());
  }
  std::string counters;
  for (const auto& [k, v] : stats.counters) {
    if (v != 0) counters += (counters.empty() ? "" : ", ") + k + "=" + std::to_string(v);
  }
  if (!counters.empty()) std::printf("%-12s %s\n", "counters:", counters.c_str());
  return 0;
}

}  // namespace strata::cli
