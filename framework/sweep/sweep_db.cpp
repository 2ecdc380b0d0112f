#include "sweep_db.h"

#include <sqlite3.h>

#include <fstream>
#include <set>
#include <stdexcept>

namespace strata::sweep {

using nlohmann::json;

json RunRow::toJson() const {
  return {{"key", key},
          {"sweep", sweep},
          {"point", point},
          {"variants", variants},
          {"dataset", dataset},
          {"seed", seed ? json(*seed) : json(nullptr)},
          {"overrides", overrides},
          {"strata_version", strata_version},
          {"plugins", plugins},
          {"exit_code", exit_code},
          {"error", error},
          {"wall_seconds", wall_seconds},
          {"peak_rss_mb", peak_rss_mb},
          {"run_dir", run_dir},
          {"finished", finished},
          {"metrics", metrics},
          {"counters", counters},
          {"busy_seconds", busy},
          {"run_seconds", run_seconds}};
}

RunRow RunRow::fromJson(const json& j) {
  RunRow r;
  r.key = j.at("key").get<std::string>();
  r.sweep = j.value("sweep", "");
  r.point = j.at("point").get<std::string>();
  r.variants = j.at("variants");
  r.dataset = j.at("dataset").get<std::string>();
  if (!j.at("seed").is_null()) r.seed = j.at("seed").get<int>();
  r.overrides = j.at("overrides").get<std::vector<std::string>>();
  r.strata_version = j.at("strata_version").get<std::string>();
  r.plugins = j.at("plugins");
  r.exit_code = j.at("exit_code").get<int>();
  r.error = j.at("error").get<std::string>();
  r.wall_seconds = j.at("wall_seconds").get<double>();
  r.peak_rss_mb = j.at("peak_rss_mb").get<double>();
  r.run_dir = j.at("run_dir").get<std::string>();
  r.finished = j.at("finished").get<std::string>();
  r.metrics = j.at("metrics");
  r.counters = j.value("counters", json::object());
  r.busy = j.value("busy_seconds", json::object());
  r.run_seconds = j.value("run_seconds", 0.0);
  return r;
}

namespace {

class Statement {
 public:
  Statement(sqlite3* db, const std::string& sql) : db_(db) {
    if (sqlite3_prepare_v2(db, sql.c_str(), -1, &s_, nullptr) != SQLITE_OK) {
      throw std::runtime_error(std::string("sqlite: ") + sqlite3_errmsg(db) + " in " + sql);
    }
  }
  ~Statement() { sqlite3_finalize(s_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  void text(int i, const std::string& v) {
    sqlite3_bind_text(s_, i, v.c_str(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
  }
  void integer(int i, std::int64_t v) { sqlite3_bind_int64(s_, i, v); }
  void real(int i, double v) { sqlite3_bind_double(s_, i, v); }
  void null(int i) { sqlite3_bind_null(s_, i); }
  bool step() {
    const int rc = sqlite3_step(s_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    throw std::runtime_error(std::string("sqlite: ") + sqlite3_errmsg(db_));
  }
  void reset() {
    sqlite3_reset(s_);
    sqlite3_clear_bindings(s_);
  }
  std::string columnText(int i) const {
    const unsigned char* t = sqlite3_column_text(s_, i);
    return t == nullptr ? std::string() : std::string(reinterpret_cast<const char*>(t));
  }
  bool columnNull(int i) const { return sqlite3_column_type(s_, i) == SQLITE_NULL; }
  std::int64_t columnInt(int i) const { return sqlite3_column_int64(s_, i); }
  double columnReal(int i) const { return sqlite3_column_double(s_, i); }

 private:
  sqlite3* db_;
  sqlite3_stmt* s_ = nullptr;
};

std::string csvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string number(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

}  // namespace

SweepDb::SweepDb(const std::filesystem::path& file) : file_(file.string()) {
  if (sqlite3_open(file_.c_str(), &db_) != SQLITE_OK) {
    const std::string why = db_ != nullptr ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    throw std::runtime_error("cannot open " + file_ + ": " + why);
  }
  sqlite3_busy_timeout(db_, 10000);
  exec("CREATE TABLE IF NOT EXISTS sweep(name TEXT, file TEXT, base TEXT, axes TEXT, "
       "datasets TEXT)");
  exec("CREATE TABLE IF NOT EXISTS runs(key TEXT PRIMARY KEY, point TEXT, variants TEXT, "
       "dataset TEXT, seed INTEGER, overrides TEXT, strata_version TEXT, plugins TEXT, "
       "exit_code INTEGER, error TEXT, wall_seconds REAL, peak_rss_mb REAL, run_dir TEXT, "
       "finished TEXT, metrics TEXT, sweep TEXT)");
  // A database from before the sweep column: add it.
  {
    Statement cols(db_, "SELECT count(*) FROM pragma_table_info('runs') WHERE name = 'sweep'");
    if (cols.step() && cols.columnInt(0) == 0) exec("ALTER TABLE runs ADD COLUMN sweep TEXT");
  }
  exec("CREATE TABLE IF NOT EXISTS values_(key TEXT, name TEXT, kind TEXT, value REAL, "
       "PRIMARY KEY(key, name, kind))");
}

SweepDb::~SweepDb() { sqlite3_close(db_); }

void SweepDb::exec(const std::string& sql) const {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    const std::string why = err != nullptr ? err : "unknown error";
    sqlite3_free(err);
    throw std::runtime_error(file_ + ": " + why);
  }
}

void SweepDb::setSweep(const json& info) {
  exec("BEGIN IMMEDIATE");
  try {
    exec("DELETE FROM sweep");
    Statement s(db_, "INSERT INTO sweep VALUES(?, ?, ?, ?, ?)");
    s.text(1, info.at("name").get<std::string>());
    s.text(2, info.at("file").get<std::string>());
    s.text(3, info.at("base").get<std::string>());
    s.text(4, info.at("axes").dump());
    s.text(5, info.at("datasets").dump());
    s.step();
    exec("COMMIT");
  } catch (...) {
    exec("ROLLBACK");
    throw;
  }
}

std::optional<json> SweepDb::sweep() const {
  Statement s(db_, "SELECT name, file, base, axes, datasets FROM sweep");
  if (!s.step()) return std::nullopt;
  return json{{"name", s.columnText(0)},
              {"file", s.columnText(1)},
              {"base", s.columnText(2)},
              {"axes", json::parse(s.columnText(3))},
              {"datasets", json::parse(s.columnText(4))}};
}

std::map<std::string, int> SweepDb::recorded() const {
  std::map<std::string, int> out;
  Statement s(db_, "SELECT key, exit_code FROM runs");
  while (s.step()) out[s.columnText(0)] = static_cast<int>(s.columnInt(1));
  return out;
}

void SweepDb::put(const RunRow& r) {
  exec("BEGIN IMMEDIATE");
  try {
    Statement d(db_, "DELETE FROM values_ WHERE key = ?");
    d.text(1, r.key);
    d.step();
    Statement s(db_,
                "INSERT OR REPLACE INTO runs(key, point, variants, dataset, seed, overrides, "
                "strata_version, plugins, exit_code, error, wall_seconds, peak_rss_mb, run_dir, "
                "finished, metrics, sweep) VALUES(?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
    s.text(1, r.key);
    s.text(2, r.point);
    s.text(3, r.variants.dump());
    s.text(4, r.dataset);
    if (r.seed) {
      s.integer(5, *r.seed);
    } else {
      s.null(5);
    }
    s.text(6, json(r.overrides).dump());
    s.text(7, r.strata_version);
    s.text(8, r.plugins.dump());
    s.integer(9, r.exit_code);
    s.text(10, r.error);
    s.real(11, r.wall_seconds);
    s.real(12, r.peak_rss_mb);
    s.text(13, r.run_dir);
    s.text(14, r.finished);
    s.text(15, r.metrics.dump());
    s.text(16, r.sweep);
    s.step();
    Statement v(db_, "INSERT OR REPLACE INTO values_ VALUES(?, ?, ?, ?)");
    auto add = [&](const std::string& name, const char* kind, double value) {
      v.reset();
      v.text(1, r.key);
      v.text(2, name);
      v.text(3, kind);
      v.real(4, value);
      v.step();
    };
    for (const auto& [k, x] : r.metrics.items()) add(k, "metric", x.get<double>());
    for (const auto& [k, x] : r.counters.items()) add(k, "counter", x.get<double>());
    for (const auto& [k, x] : r.busy.items()) add(k, "busy", x.get<double>());
    add("wall_seconds", "run", r.wall_seconds);
    add("run_seconds", "run", r.run_seconds);
    add("peak_rss_mb", "run", r.peak_rss_mb);
    exec("COMMIT");
  } catch (...) {
    exec("ROLLBACK");
    throw;
  }
}

std::vector<RunRow> SweepDb::rows() const {
  std::vector<RunRow> out;
  Statement s(db_,
              "SELECT key, point, variants, dataset, seed, overrides, strata_version, plugins, "
              "exit_code, error, wall_seconds, peak_rss_mb, run_dir, finished, metrics, sweep "
              "FROM runs ORDER BY run_dir");
  while (s.step()) {
    RunRow r;
    r.key = s.columnText(0);
    r.point = s.columnText(1);
    r.variants = json::parse(s.columnText(2));
    r.dataset = s.columnText(3);
    if (!s.columnNull(4)) r.seed = static_cast<int>(s.columnInt(4));
    r.overrides = json::parse(s.columnText(5)).get<std::vector<std::string>>();
    r.strata_version = s.columnText(6);
    r.plugins = json::parse(s.columnText(7));
    r.exit_code = static_cast<int>(s.columnInt(8));
    r.error = s.columnText(9);
    r.wall_seconds = s.columnReal(10);
    r.peak_rss_mb = s.columnReal(11);
    r.run_dir = s.columnText(12);
    r.finished = s.columnText(13);
    r.metrics = json::parse(s.columnText(14));
    r.sweep = s.columnText(15);
    out.push_back(std::move(r));
  }
  Statement v(db_, "SELECT key, name, kind, value FROM values_");
  std::map<std::string, RunRow*> by_key;
  for (auto& r : out) by_key[r.key] = &r;
  while (v.step()) {
    auto it = by_key.find(v.columnText(0));
    if (it == by_key.end()) continue;
    const std::string kind = v.columnText(2);
    if (kind == "counter") it->second->counters[v.columnText(1)] = v.columnReal(3);
    if (kind == "busy") it->second->busy[v.columnText(1)] = v.columnReal(3);
    if (kind == "run" && v.columnText(1) == "run_seconds") it->second->run_seconds = v.columnReal(3);
  }
  return out;
}

void SweepDb::writeCsv(const std::filesystem::path& file) const {
  const std::vector<RunRow> rs = rows();
  std::vector<std::string> axes;
  if (const auto info = sweep()) {
    for (const auto& a : (*info)["axes"]) axes.push_back(a["name"].get<std::string>());
  }
  std::set<std::string> metric_names;
  for (const auto& r : rs) {
    for (const auto& [k, v] : r.metrics.items()) metric_names.insert(k);
  }
  std::string out = "sweep,point";
  for (const auto& a : axes) out += "," + csvField(a);
  out += ",dataset,seed,exit_code,error,wall_seconds,peak_rss_mb";
  for (const auto& m : metric_names) out += "," + csvField(m);
  out += "\n";
  for (const auto& r : rs) {
    out += csvField(r.sweep) + "," + csvField(r.point);
    for (const auto& a : axes) out += "," + csvField(r.variants.value(a, ""));
    out += "," + csvField(r.dataset) + "," + (r.seed ? std::to_string(*r.seed) : "") + "," +
           std::to_string(r.exit_code) + "," + csvField(r.error) + "," + number(r.wall_seconds) +
           "," + number(r.peak_rss_mb);
    for (const auto& m : metric_names) {
      out += ",";
      if (r.metrics.contains(m)) out += number(r.metrics[m].get<double>());
    }
    out += "\n";
  }
  const std::filesystem::path tmp = file.string() + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary);
    f << out;
    if (!f) throw std::runtime_error("cannot write " + tmp.string());
  }
  std::filesystem::rename(tmp, file);
}

}  // namespace strata::sweep
