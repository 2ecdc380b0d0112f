// The results of a sweep: DIR/sweep.db (SQLite), one row per run, and DIR/sweep.csv.
//
//   sweep(name, file, base, axes, datasets)   one row: axes [{"name", "variants": [...]}] and
//                                             datasets [names] as JSON, in file order
//   runs(key PRIMARY KEY, point, variants, dataset, seed, overrides, strata_version, plugins,
//        exit_code, error, wall_seconds, peak_rss_mb, run_dir, finished, metrics, sweep)
//   values_(key, name, kind, value)           every figure of every run in long form; kind is
//                                             metric (StageContext::metric), counter, busy
//                                             (a stage's busy seconds) or run (wall, memory)
//
// Each row is written in one transaction, so that a sweep stopped at any moment leaves a
// database whose rows are whole.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

struct sqlite3;

namespace strata::sweep {

struct RunRow {
  std::string key;
  std::string sweep;                           // the sweep's name
  std::string point;                           // "axis=variant,..."
  nlohmann::json variants = nlohmann::json::object();
  std::string dataset;
  std::optional<int> seed;                     // none for a recorded log
  std::vector<std::string> overrides;          // every --set of the run, dataset's first
  std::string strata_version;
  nlohmann::json plugins = nlohmann::json::object();
  int exit_code = 0;
  std::string error;
  double wall_seconds = 0.0;                   // the point's process, start to end
  double peak_rss_mb = 0.0;
  std::string run_dir;                         // relative to the sweep folder
  std::string finished;                        // ISO 8601, UTC
  nlohmann::json metrics = nlohmann::json::object();   // "STAGE.NAME": value
  nlohmann::json counters = nlohmann::json::object();  // "STAGE.NAME": n
  nlohmann::json busy = nlohmann::json::object();      // "STAGE": seconds
  double run_seconds = 0.0;                    // the pipeline's own wall time

  nlohmann::json toJson() const;
  static RunRow fromJson(const nlohmann::json& j);  // throws on a malformed row
};

class SweepDb {
 public:
  // Opens (creating if needed) the database; throws std::runtime_error naming the file.
  explicit SweepDb(const std::filesystem::path& file);
  ~SweepDb();
  SweepDb(const SweepDb&) = delete;
  SweepDb& operator=(const SweepDb&) = delete;

  void setSweep(const nlohmann::json& info);  // name, file, base, axes, datasets
  std::optional<nlohmann::json> sweep() const;
  // The exit code recorded for each key.
  std::map<std::string, int> recorded() const;
  // Inserts or replaces the row with its key, and its values, in one transaction.
  void put(const RunRow& row);
  std::vector<RunRow> rows() const;  // by point, dataset, seed
  // One line per run: point, each axis, dataset, seed, exit code, error, wall time, memory,
  // then every metric (sorted by name; empty where a run has none).
  void writeCsv(const std::filesystem::path& file) const;

 private:
  void exec(const std::string& sql) const;
  sqlite3* db_ = nullptr;
  std::string file_;
};

}  // namespace strata::sweep
