#include "report_data.h"

#include <sqlite3.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "png_image.h"
#include "report_page.h"
#include "strata/error.h"
#include "strata/formats/map_server.h"
#include "strata/formats/tum.h"

namespace strata::report {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr std::uintmax_t kMiB = std::uintmax_t{1} << 20;
constexpr std::uintmax_t kMaxPictureBytes = 8 * kMiB;
constexpr std::uintmax_t kPictureBudgetBytes = 48 * kMiB;
constexpr std::size_t kMaxTrajectoryPoints = 4000;
constexpr int kMaxScanDepth = 4;  // the run folder and 3 levels of subfolders

std::string readBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot open '" + path.string() + "'");
  std::ostringstream bytes;
  bytes << in.rdbuf();
  if (in.bad()) throw InputError("cannot read '" + path.string() + "'");
  return bytes.str();
}

json readJsonFile(const fs::path& path) {
  try {
    return json::parse(readBytes(path));
  } catch (const json::parse_error& e) {
    throw InputError("'" + path.string() + "' is not JSON: " + e.what());
  }
}

bool isFinite(const json& v) { return v.is_number() && std::isfinite(v.get<double>()); }

json finiteOrNull(const json& v) { return isFinite(v) ? v : json(); }

// The entries of `object` that are finite numbers (NaN is written as null by nlohmann_json).
json numbersOf(const json& object) {
  json out = json::object();
  if (!object.is_object()) return out;
  for (const auto& [name, value] : object.items()) {
    if (isFinite(value)) out[name] = value;
  }
  return out;
}

// A value as the page shows it: strings as they are, anything else as JSON text.
std::string textOf(const json& v) {
  if (v.is_null()) return "";
  if (v.is_string()) return v.get<std::string>();
  return v.dump();
}

std::string textAt(const json& object, const char* key) {
  const auto it = object.find(key);
  return it == object.end() ? "" : textOf(*it);
}

json numberAt(const json& object, const char* key) {
  const auto it = object.find(key);
  return it == object.end() ? json() : finiteOrNull(*it);
}

json stringsOf(const json& array) {
  json out = json::array();
  if (!array.is_array()) return out;
  for (const auto& v : array) out.push_back(textOf(v));
  return out;
}

// Every key of the model's run, with nothing known yet.
json emptyRun() {
  return {{"key", ""},
          {"point", ""},
          {"variants", json::object()},
          {"dataset", ""},
          {"seed", nullptr},
          {"overrides", json::array()},
          {"strata_version", ""},
          {"exit_code", nullptr},
          {"partial", false},
          {"error", ""},
          {"wall_seconds", nullptr},
          {"peak_rss_mb", nullptr},
          {"run_dir", ""},
          {"finished", ""},
          {"metrics", json::object()},
          {"counters", json::object()},
          {"busy", json::object()},
          {"pictured", false}};
}

json emptyModel(const std::string& kind) {
  return {{"kind", kind},
          {"title", ""},
          {"file", ""},
          {"overrides", json::array()},
          {"versions", json::array()},
          {"axes", json::array()},
          {"datasets", json::array()},
          {"metrics", json::array()},
          {"counters", json::array()},
          {"busy", json::array()},
          {"runs", json::array()},
          {"pictures", json::array()},
          {"overlays", json::array()},
          {"picture_rule", ""},
          {"notes", json::array()}};
}

// The sorted names of `field` over every run, and the distinct versions.
void collectNames(json& model) {
  for (const char* field : {"metrics", "counters", "busy"}) {
    std::set<std::string> names;
    for (const auto& run : model["runs"]) {
      for (const auto& [name, value] : run[field].items()) names.insert(name);
    }
    model[field] = json(std::vector<std::string>(names.begin(), names.end()));
  }
  std::set<std::string> versions;
  for (const auto& run : model["runs"]) {
    const auto& v = run["strata_version"].get_ref<const std::string&>();
    if (!v.empty()) versions.insert(v);
  }
  model["versions"] = json(std::vector<std::string>(versions.begin(), versions.end()));
}

// --- A run folder's files -------------------------------------------------------------------

struct RunFiles {
  std::vector<fs::path> pngs, trajectories, yamls;  // relative to the run folder, sorted
};

std::string lowerExtension(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

RunFiles scanRunFolder(const fs::path& dir) {
  RunFiles files;
  std::error_code ec;
  fs::recursive_directory_iterator it(dir, fs::directory_options::skip_permission_denied, ec);
  for (; !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    const bool is_dir = it->is_directory(ec);
    const std::string name = it->path().filename().string();
    if (is_dir && (name.front() == '.' || it.depth() + 2 > kMaxScanDepth)) {
      it.disable_recursion_pending();
    }
    if (is_dir || name.front() == '.' || !it->is_regular_file(ec)) continue;
    const fs::path rel = it->path().lexically_relative(dir);
    const std::string ext = lowerExtension(rel);
    if (ext == ".png") files.pngs.push_back(rel);
    if (ext == ".tum") files.trajectories.push_back(rel);
    if (ext == ".yaml" || ext == ".yml") files.yamls.push_back(rel);
  }
  for (auto* list : {&files.pngs, &files.trajectories, &files.yamls}) {
    std::sort(list->begin(), list->end());
  }
  return files;
}

// What the page may still hold of images, and what it left out.
struct PictureBudget {
  std::uintmax_t left = kPictureBudgetBytes;
  std::size_t left_out = 0;
};

// The PNG's bytes if it fits the limits (else a note, or a count in the budget).
std::optional<std::string> takePicture(const fs::path& path, PictureBudget& budget, json& notes) {
  std::error_code ec;
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec) {
    notes.push_back("'" + path.string() + "': cannot read its size: " + ec.message());
    return std::nullopt;
  }
  if (size > kMaxPictureBytes) {
    notes.push_back("'" + path.string() + "' left out: " + std::to_string(size / kMiB) +
                    " MiB, over the 8 MiB a picture may have");
    return std::nullopt;
  }
  if (size > budget.left) {
    ++budget.left_out;
    return std::nullopt;
  }
  budget.left -= size;
  return readBytes(path);
}

// The grid's classes as map_server's grey levels, image row 0 the grid's top row.
std::string greyPngOf(const formats::MapServerMap& map) {
  const auto& grid = map.grid;
  std::vector<std::uint8_t> pixels(std::size_t{grid.width} * grid.height);
  for (std::uint32_t row = 0; row < grid.height; ++row) {
    for (std::uint32_t col = 0; col < grid.width; ++col) {
      const float p = grid.at(col, grid.height - 1 - row);
      pixels[std::size_t{row} * grid.width + col] =
          p < 0.f ? 205 : static_cast<std::uint8_t>(std::lround((1.0 - p) * 254.0));
    }
  }
  return encodeGreyPng(pixels, grid.width, grid.height);
}

// A TUM file's positions in the plane, evenly thinned to at most kMaxTrajectoryPoints with the
// first and the last kept. An empty trajectory is an InputError (nothing to draw).
json trajectoryPoints(const fs::path& path) {
  const auto poses = formats::loadTumTrajectory(path);
  if (poses.empty()) throw InputError("'" + path.string() + "' holds no pose");
  // ceil((n - 1) / (max - 1)): with the last pose added, at most max points.
  const std::size_t step = std::max<std::size_t>(
      1, (poses.size() + kMaxTrajectoryPoints - 3) / (kMaxTrajectoryPoints - 1));
  json points = json::array();
  // 0.1 mm: finer than any map cell, and a short number in the page.
  const auto add = [&](const formats::TumPose& pose) {
    points.push_back(
        {std::round(pose.position.x() * 1e4) / 1e4, std::round(pose.position.y() * 1e4) / 1e4});
  };
  for (std::size_t i = 0; i < poses.size(); i += step) add(poses[i]);
  if ((poses.size() - 1) % step != 0) add(poses.back());
  return points;
}

// Adds the pictures and trajectory overlays of model["runs"][index] (its folder `dir`).
void addRunPictures(json& model, std::size_t index, const fs::path& dir, PictureBudget& budget) {
  json& notes = model["notes"];
  const RunFiles files = scanRunFolder(dir);
  std::map<fs::path, std::size_t> picture_of;  // a PNG inlined under pictures, by name
  for (const auto& rel : files.pngs) {
    if (auto bytes = takePicture(dir / rel, budget, notes)) {
      picture_of[rel] = model["pictures"].size();
      model["pictures"].push_back(
          {{"run", index}, {"file", rel.generic_string()}, {"uri", dataUri("image/png", *bytes)}});
    }
  }
  if (files.trajectories.empty()) return;

  json trajectories = json::array();
  for (const auto& rel : files.trajectories) {
    try {
      trajectories.push_back(
          {{"file", rel.generic_string()}, {"points", trajectoryPoints(dir / rel)}});
    } catch (const std::exception& e) {
      notes.push_back(std::string("trajectory left out: ") + e.what());
    }
  }
  if (trajectories.empty()) return;

  for (const auto& rel : files.yamls) {
    formats::MapServerMap map;
    try {
      map = formats::loadMapServerMap(dir / rel);
    } catch (const std::exception& e) {
      // Not every YAML of a run is a map; one that says it has a resolution meant to be.
      if (readBytes(dir / rel).find("resolution") != std::string::npos) {
        notes.push_back(std::string("map left out: ") + e.what());
      }
      continue;
    }
    json overlay = {{"run", index},
                    {"map", rel.generic_string()},
                    {"trajectories", trajectories},
                    {"picture", nullptr},
                    {"uri", nullptr},
                    {"width", map.grid.width},
                    {"height", map.grid.height},
                    {"resolution", map.grid.resolution},
                    {"origin", {map.grid.origin.x, map.grid.origin.y, map.grid.origin.theta}}};
    // The render beside the YAML when it is the grid pixel for pixel, and inlined already.
    fs::path render = rel;
    render.replace_extension(".png");
    const auto inlined = picture_of.find(render);
    if (inlined != picture_of.end()) {
      const auto size = pngSize(readBytes(dir / render));
      if (size && size->width == map.grid.width && size->height == map.grid.height) {
        overlay["picture"] = inlined->second;
      }
    }
    if (overlay["picture"].is_null()) {
      const std::string png = greyPngOf(map);
      if (png.size() > budget.left) {
        ++budget.left_out;
        continue;
      }
      budget.left -= png.size();
      overlay["uri"] = dataUri("image/png", png);
    }
    model["overlays"].push_back(std::move(overlay));
  }
}

std::string leftOutSentence(const PictureBudget& budget) {
  if (budget.left_out == 0) return "";
  return " " + std::to_string(budget.left_out) +
         " more picture(s) left out: a page holds at most 48 MiB of images.";
}

// --- sweep.db -------------------------------------------------------------------------------

// A read-only SQLite database whose every failure is an InputError naming the file.
class Database {
 public:
  explicit Database(const fs::path& path) : path_(path.string()) {
    if (sqlite3_open_v2(path_.c_str(), &db_, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
      const std::string why = db_ ? sqlite3_errmsg(db_) : "out of memory";
      sqlite3_close(db_);
      throw InputError("cannot open '" + path_ + "': " + why);
    }
    sqlite3_busy_timeout(db_, 5000);  // a sweep still running may hold a write lock briefly
  }
  ~Database() { sqlite3_close(db_); }
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  bool hasTable(const std::string& name) {
    bool found = false;
    query("SELECT name FROM sqlite_master WHERE type = 'table'",
          [&](const json& row) { found = found || textAt(row, "name") == name; });
    return found;
  }

  // Every row of `table` as {column: value}: INTEGER, REAL, TEXT; NULL (and BLOB) as null.
  std::vector<json> rows(const std::string& table) {
    std::vector<json> out;
    query("SELECT * FROM \"" + table + "\"", [&](const json& row) { out.push_back(row); });
    return out;
  }

 private:
  template <typename F>
  void query(const std::string& sql, F&& each) {
    sqlite3_stmt* raw = nullptr;
    if (sqlite3_prepare_v2(db_, sql.c_str(), -1, &raw, nullptr) != SQLITE_OK) fail();
    std::unique_ptr<sqlite3_stmt, decltype(&sqlite3_finalize)> stmt(raw, sqlite3_finalize);
    int rc = SQLITE_ROW;
    while ((rc = sqlite3_step(raw)) == SQLITE_ROW) {
      json row = json::object();
      for (int i = 0; i < sqlite3_column_count(raw); ++i) {
        const char* name = sqlite3_column_name(raw, i);
        switch (sqlite3_column_type(raw, i)) {
          case SQLITE_INTEGER:
            row[name] = static_cast<std::int64_t>(sqlite3_column_int64(raw, i));
            break;
          case SQLITE_FLOAT:
            row[name] = sqlite3_column_double(raw, i);
            break;
          case SQLITE_TEXT:
            row[name] = std::string(reinterpret_cast<const char*>(sqlite3_column_text(raw, i)),
                                    static_cast<std::size_t>(sqlite3_column_bytes(raw, i)));
            break;
          default:
            row[name] = nullptr;
        }
      }
      each(row);
    }
    if (rc != SQLITE_DONE) fail();
  }

  [[noreturn]] void fail() { throw InputError("'" + path_ + "': " + sqlite3_errmsg(db_)); }

  std::string path_;
  sqlite3* db_ = nullptr;
};

// A column that holds JSON text; null when NULL or empty.
json jsonColumn(const json& row, const char* column, const std::string& where) {
  const auto it = row.find(column);
  if (it == row.end() || it->is_null()) return nullptr;
  if (!it->is_string()) {
    throw InputError(where + ": column '" + column + "' holds " + it->dump() + ", not JSON text");
  }
  const auto& text = it->get_ref<const std::string&>();
  if (text.empty()) return nullptr;
  try {
    return json::parse(text);
  } catch (const json::parse_error&) {
    throw InputError(where + ": column '" + column + "' is not JSON: " + text.substr(0, 80));
  }
}

// An axis list [{name, variants}] with every variant as text; malformed entries dropped.
json axesOf(const json& axes) {
  json out = json::array();
  if (!axes.is_array()) return out;
  for (const auto& axis : axes) {
    if (!axis.is_object() || !axis.contains("name")) continue;
    out.push_back({{"name", textOf(axis["name"])},
                   {"variants", stringsOf(axis.value("variants", json::array()))}});
  }
  return out;
}

// Axes and variants that runs have and the sweep table does not list (a sweep file edited
// between runs, or no sweep row) are added in the order first met.
void completeAxes(json& axes, const json& runs) {
  for (const auto& run : runs) {
    for (const auto& [name, variant] : run["variants"].items()) {
      auto axis = std::find_if(axes.begin(), axes.end(),
                               [&, &name = name](const json& a) { return a["name"] == name; });
      if (axis == axes.end()) {
        axes.push_back({{"name", name}, {"variants", json::array()}});
        axis = axes.end() - 1;
      }
      json& variants = (*axis)["variants"];
      if (std::find(variants.begin(), variants.end(), variant) == variants.end()) {
        variants.push_back(variant);
      }
    }
  }
}

std::size_t indexIn(const json& list, const json& value) {
  const auto it = std::find(list.begin(), list.end(), value);
  return it == list.end() ? std::numeric_limits<std::size_t>::max()
                          : static_cast<std::size_t>(it - list.begin());
}

// Sorts the runs by each axis's variant order, then dataset order, then seed (a recorded log,
// seed null, first); equal ones keep the table's order.
void sortRuns(json& model) {
  const json& axes = model["axes"];
  const json& datasets = model["datasets"];
  std::vector<json> runs(model["runs"].begin(), model["runs"].end());
  const auto sortKey = [&](const json& run) {
    std::vector<double> key;
    for (const auto& axis : axes) {
      const auto it = run["variants"].find(axis["name"].get<std::string>());
      key.push_back(it == run["variants"].end()
                        ? std::numeric_limits<double>::infinity()
                        : static_cast<double>(indexIn(axis["variants"], *it)));
    }
    key.push_back(static_cast<double>(indexIn(datasets, run["dataset"])));
    key.push_back(run["seed"].is_number() ? run["seed"].get<double>()
                                          : -std::numeric_limits<double>::infinity());
    return key;
  };
  std::stable_sort(runs.begin(), runs.end(),
                   [&](const json& a, const json& b) { return sortKey(a) < sortKey(b); });
  model["runs"] = json(runs);
}

json sweepRun(const json& row, const std::string& db_name) {
  json run = emptyRun();
  run["key"] = textAt(row, "key");
  const std::string where = db_name + ": run '" + run["key"].get<std::string>() + "'";
  run["point"] = textAt(row, "point");
  const json variants = jsonColumn(row, "variants", where);
  if (variants.is_object()) {
    for (const auto& [axis, variant] : variants.items()) run["variants"][axis] = textOf(variant);
  }
  run["dataset"] = textAt(row, "dataset");
  const json seed = numberAt(row, "seed");
  if (seed.is_number_integer()) run["seed"] = seed;
  run["overrides"] = stringsOf(jsonColumn(row, "overrides", where));
  run["strata_version"] = textAt(row, "strata_version");
  const json exit_code = numberAt(row, "exit_code");
  if (exit_code.is_number_integer()) run["exit_code"] = exit_code;
  run["partial"] = row.value("partial", json(0)) == json(1);
  run["error"] = textAt(row, "error");
  run["wall_seconds"] = numberAt(row, "wall_seconds");
  run["peak_rss_mb"] = numberAt(row, "peak_rss_mb");
  run["run_dir"] = textAt(row, "run_dir");
  run["finished"] = textAt(row, "finished");
  run["metrics"] = numbersOf(jsonColumn(row, "metrics", where));
  return run;
}

// The folder's own name, also for "runs/sweep1/" and ".".
std::string folderName(const fs::path& dir) {
  std::error_code ec;
  fs::path path = fs::absolute(dir, ec).lexically_normal();
  if (path.filename().empty()) path = path.parent_path();
  return path.filename().string();
}

}  // namespace

json loadRunFolder(const fs::path& dir) {
  const fs::path metrics_path = dir / "metrics.json";
  const json m = readJsonFile(metrics_path);
  if (!m.is_object()) throw InputError("'" + metrics_path.string() + "' is not a JSON object");

  json model = emptyModel("run");
  const std::string pipeline = textAt(m, "pipeline");
  model["title"] = pipeline.empty() ? folderName(dir) : pipeline;
  model["file"] = textAt(m, "file");
  model["overrides"] = stringsOf(m.value("overrides", json::array()));

  json run = emptyRun();
  run["point"] = model["title"];
  run["overrides"] = model["overrides"];
  run["strata_version"] = textAt(m, "strata_version");
  const json exit_code = numberAt(m, "exit_code");
  if (exit_code.is_number_integer()) run["exit_code"] = exit_code;
  run["partial"] = m.value("partial", json(false)) == json(true);
  run["error"] = textAt(m, "error");
  run["wall_seconds"] = numberAt(m, "wall_seconds");
  run["peak_rss_mb"] = numberAt(m, "peak_rss_mb");
  run["run_dir"] = ".";
  run["metrics"] = numbersOf(m.value("metrics", json::object()));
  run["counters"] = numbersOf(m.value("counters", json::object()));
  run["busy"] = numbersOf(m.value("busy_seconds", json::object()));
  run["pictured"] = true;
  model["runs"].push_back(run);
  collectNames(model);

  PictureBudget budget;
  addRunPictures(model, 0, dir, budget);
  model["picture_rule"] = "Every PNG of the run folder." + leftOutSentence(budget);
  return model;
}

json loadSweepFolder(const fs::path& dir) {
  const fs::path db_path = dir / "sweep.db";
  const std::string db_name = db_path.string();
  Database db(db_path);
  if (!db.hasTable("runs")) throw InputError("'" + db_name + "' has no table 'runs'");

  json model = emptyModel("sweep");
  model["title"] = folderName(dir);
  if (db.hasTable("sweep")) {
    const auto rows = db.rows("sweep");
    if (!rows.empty()) {
      const json& sweep = rows.front();
      const std::string where = db_name + ": table 'sweep'";
      if (!textAt(sweep, "name").empty()) model["title"] = textAt(sweep, "name");
      model["file"] = textAt(sweep, "file");
      model["axes"] = axesOf(jsonColumn(sweep, "axes", where));
      model["datasets"] = stringsOf(jsonColumn(sweep, "datasets", where));
    }
  }

  for (const auto& row : db.rows("runs")) model["runs"].push_back(sweepRun(row, db_name));
  completeAxes(model["axes"], model["runs"]);
  for (const auto& run : model["runs"]) {
    if (indexIn(model["datasets"], run["dataset"]) == std::numeric_limits<std::size_t>::max()) {
      model["datasets"].push_back(run["dataset"]);
    }
  }

  // Counters and busy times: the long table when there is one, else each run's metrics.json.
  std::map<std::string, json*> by_key;
  for (auto& run : model["runs"]) by_key[run["key"].get<std::string>()] = &run;
  if (db.hasTable("values_")) {
    for (const auto& row : db.rows("values_")) {
      const auto it = by_key.find(textAt(row, "key"));
      const json value = numberAt(row, "value");
      if (it == by_key.end() || value.is_null()) continue;
      const std::string kind = textAt(row, "kind");
      const std::string name = textAt(row, "name");
      json& run = *it->second;
      if (kind == "counter") run["counters"][name] = value;
      if (kind == "busy") run["busy"][name] = value;
      // The runs table's metrics come first; the long form fills in a run that lacks them.
      if (kind == "metric" && !run["metrics"].contains(name)) run["metrics"][name] = value;
    }
  } else {
    for (auto& run : model["runs"]) {
      const fs::path metrics_path = dir / run["run_dir"].get<std::string>() / "metrics.json";
      std::error_code ec;
      if (run["run_dir"] == "" || !fs::is_regular_file(metrics_path, ec)) continue;
      try {
        const json m = readJsonFile(metrics_path);
        run["counters"] = numbersOf(m.value("counters", json::object()));
        run["busy"] = numbersOf(m.value("busy_seconds", json::object()));
      } catch (const std::exception& e) {
        model["notes"].push_back(e.what());
      }
    }
  }

  sortRuns(model);
  collectNames(model);

  // One pictured run per point and dataset: the first (lowest seed) whose folder exists.
  std::set<std::pair<std::string, std::string>> pictured;
  std::size_t pictured_runs = 0;
  PictureBudget budget;
  for (std::size_t i = 0; i < model["runs"].size(); ++i) {
    json& run = model["runs"][i];
    const auto group =
        std::make_pair(run["point"].get<std::string>(), run["dataset"].get<std::string>());
    const std::string run_dir = run["run_dir"].get<std::string>();
    std::error_code ec;
    if (pictured.count(group) || run_dir.empty() || !fs::is_directory(dir / run_dir, ec)) continue;
    pictured.insert(group);
    run["pictured"] = true;
    ++pictured_runs;
    addRunPictures(model, i, dir / run_dir, budget);
  }
  const std::string counts =
      std::to_string(pictured_runs) + " of " + std::to_string(model["runs"].size()) + " runs";
  model["picture_rule"] =
      "Pictures of one run per point and dataset, the first seed whose run "
      "folder exists (" +
      counts + ")." + leftOutSentence(budget);
  return model;
}

json loadReport(const fs::path& dir) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) throw InputError("no such folder '" + dir.string() + "'");
  if (!fs::is_directory(dir, ec)) {
    throw InputError("'" + dir.string() + "' is not a folder (give a run or a sweep folder)");
  }
  if (fs::exists(dir / "sweep.db", ec)) return loadSweepFolder(dir);
  if (fs::exists(dir / "metrics.json", ec)) return loadRunFolder(dir);
  throw InputError("'" + dir.string() +
                   "' holds neither sweep.db (a sweep folder) nor metrics.json (a run folder)");
}

}  // namespace strata::report
