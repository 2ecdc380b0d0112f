// strata sweep end to end (issue 14): a small sweep of the laser SLAM pipeline over the
// simulated paper room (its camera almost off, so that a render takes a second) at two
// seeds, two matchers and two node spacings of the pose graph: 8 runs of about 3 s.
#include <fcntl.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "test_support.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using strata::testing::readFile;

struct Result {
  int exit_code = -1;
  std::string err;
};

// A row of sweep.db's runs with its metrics, for comparisons.
struct Row {
  std::string point, dataset, error, overrides, sweep, version, plugins;
  int exit_code = 0;
  int seed = -1;  // -1: none
  json metrics;
};

std::map<std::string, Row> readRows(const fs::path& db_file) {
  std::map<std::string, Row> out;
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open_v2(db_file.c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK)
      << db_file;
  sqlite3_stmt* s = nullptr;
  sqlite3_prepare_v2(db,
                     "SELECT key, point, dataset, exit_code, error, metrics, overrides, seed, sweep, "
                     "strata_version, plugins FROM runs",
                     -1, &s, nullptr);
  auto text = [&](int i) {
    const unsigned char* t = sqlite3_column_text(s, i);
    return t == nullptr ? std::string() : std::string(reinterpret_cast<const char*>(t));
  };
  while (s != nullptr && sqlite3_step(s) == SQLITE_ROW) {
    Row r;
    r.point = text(1);
    r.dataset = text(2);
    r.exit_code = sqlite3_column_int(s, 3);
    r.error = text(4);
    r.metrics = json::parse(text(5));
    r.overrides = text(6);
    if (sqlite3_column_type(s, 7) != SQLITE_NULL) r.seed = sqlite3_column_int(s, 7);
    r.sweep = text(8);
    r.version = text(9);
    r.plugins = text(10);
    out[text(0)] = r;
  }
  sqlite3_finalize(s);
  sqlite3_close(db);
  return out;
}

constexpr const char* kSweep = R"(sweep: smoke
pipeline: @SRC@/pipelines/laser_slam.yaml
datasets:
  - name: room
    scene: @SRC@/scenes/paper_room.yaml
    seeds: [1, 2]
    sim_set: [robot.camera.rate_hz=0.05]
    set:
      - log.path={data}
      - eval_slam.ground_truth={data}/trajectory.txt
      - eval_frontend.ground_truth={data}/trajectory.txt
axes:
  - name: matcher
    variants:
      - name: correlative
      - name: icp
        set: [slam.type=slam.icp]
  - name: nodes
    variants:
      - name: d02
      - name: d04
        set: [graph.node_distance=0.4]
)";

class SweepTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!STRATA_HAVE_PLUGINS) GTEST_SKIP() << "built without plugins";
  }

  std::string sweepText(const std::string& extra_axes = "") const {
    std::string t = std::regex_replace(kSweep, std::regex("@SRC@"), STRATA_SOURCE_DIR);
    return t + extra_axes;
  }

  fs::path write(const std::string& name, const std::string& text) { return tmp_.write(name, text); }

  // Starts `strata args...` in the test's folder; returns the pid.
  pid_t start(const std::vector<std::string>& args, const fs::path& err, fs::path cwd = {}) {
    if (cwd.empty()) cwd = tmp_.path();
    const pid_t pid = ::fork();
    if (pid == 0) {
      const int e = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(e, 2);
      ::dup2(e, 1);
      ::chdir(cwd.c_str());
      std::vector<std::string> copy = args;
      std::string bin = STRATA_BINARY;
      std::vector<char*> argv{bin.data()};
      for (auto& a : copy) argv.push_back(a.data());
      argv.push_back(nullptr);
      ::execv(bin.c_str(), argv.data());
      ::_exit(127);
    }
    return pid;
  }

  static int wait(pid_t pid) {
    int status = 0;
    ::waitpid(pid, &status, 0);
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }

  Result strata(const std::vector<std::string>& args, const fs::path& cwd = {}) {
    const fs::path err = tmp_ / ("stderr" + std::to_string(++calls_) + ".txt");
    Result r;
    r.exit_code = wait(start(args, err, cwd));
    r.err = readFile(err);
    return r;
  }

  // Runs a command line through the shell in the test's folder.
  int shell(const std::string& command) {
    return std::system(("cd '" + tmp_.path().string() + "' && " + command).c_str());
  }

  strata::testing::TempDir tmp_{"strata_sweep"};
  int calls_ = 0;
};

// Every point runs and is scored: 2 matchers x 2 spacings x 2 seeds, each row ok with the
// trajectory's ATE; the same sweep run again (into another folder) gives the same metrics,
// bit for bit; started again in the same folder it runs nothing.
TEST_F(SweepTest, RunsEveryPointAndTheSameSweepTwiceGivesTheSameMetrics) {
  const fs::path file = write("smoke.yaml", sweepText());
  const Result a = strata({"sweep", file.string(), "--out", "a", "-j", "2", "--no-report"});
  ASSERT_EQ(a.exit_code, 0) << a.err;
  const auto rows_a = readRows(tmp_ / "a/sweep.db");
  ASSERT_EQ(rows_a.size(), 8u);
  std::set<std::string> points;
  for (const auto& [key, r] : rows_a) {
    EXPECT_EQ(r.exit_code, 0) << r.point << ": " << r.error;
    ASSERT_TRUE(r.metrics.contains("eval_slam.ate_rmse")) << r.metrics.dump();
    EXPECT_LT(r.metrics["eval_slam.ate_rmse"].get<double>(), 0.02) << r.point << " " << r.dataset;
    EXPECT_EQ(r.metrics["eval_slam.pairs"].get<double>(), 944.0);
    points.insert(r.point + " " + r.dataset + " " + std::to_string(r.seed));
    // The row says what ran: the sweep, every override (the dataset's first), the versions.
    EXPECT_EQ(r.sweep, "smoke");
    EXPECT_FALSE(r.version.empty());
    EXPECT_EQ(json::parse(r.plugins).value("slam", ""), "0.1.0") << r.plugins;
    const auto overrides = json::parse(r.overrides);
    ASSERT_GE(overrides.size(), 3u);
    EXPECT_EQ(overrides[0].get<std::string>().rfind("log.path=", 0), 0u) << r.overrides;
    const bool icp = r.point.find("matcher=icp") != std::string::npos;
    EXPECT_EQ(r.overrides.find("slam.type=slam.icp") != std::string::npos, icp) << r.overrides;
    EXPECT_EQ(r.seed == 1 || r.seed == 2, true);
  }
  EXPECT_EQ(points.size(), 8u);
  EXPECT_TRUE(fs::exists(tmp_ / "a/sweep.csv"));
  // The CSV: a header and one line per run.
  EXPECT_EQ(strata::testing::splitLines(readFile(tmp_ / "a/sweep.csv")).size(), 9u);

  const Result b = strata({"sweep", file.string(), "--out", "b", "-j", "2", "--no-report"});
  ASSERT_EQ(b.exit_code, 0) << b.err;
  const auto rows_b = readRows(tmp_ / "b/sweep.db");
  ASSERT_EQ(rows_b.size(), 8u);
  for (const auto& [key, r] : rows_a) {
    // Keys do not depend on the sweep's folder: the same point has the same key.
    ASSERT_EQ(rows_b.count(key), 1u) << r.point << " " << r.dataset;
    EXPECT_EQ(rows_b.at(key).metrics, r.metrics) << r.point << " " << r.dataset;
  }

  const Result again = strata({"sweep", file.string(), "--out", "a", "--no-report"});
  EXPECT_EQ(again.exit_code, 0) << again.err;
  EXPECT_NE(again.err.find("8 recorded already, 0 to run"), std::string::npos) << again.err;
}

// Ctrl-C midway: the database holds the points that finished, whole; started again, the sweep
// runs exactly the others.
TEST_F(SweepTest, KilledMidwayAndStartedAgainRunsOnlyTheMissingPoints) {
  const fs::path file = write("smoke.yaml", sweepText());
  const fs::path err = tmp_ / "first.txt";
  const pid_t pid = start({"sweep", file.string(), "--out", "s", "-j", "1", "--no-report"}, err);
  // Wait for two rows, then interrupt (as Ctrl-C does, to the sweep alone: it passes it on).
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(3);
  std::size_t rows = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    if (!fs::exists(tmp_ / "s/sweep.db")) continue;
    rows = readRows(tmp_ / "s/sweep.db").size();
    if (rows >= 2) break;
  }
  ASSERT_GE(rows, 2u) << readFile(err);
  ::kill(pid, SIGINT);
  EXPECT_EQ(wait(pid), 130) << readFile(err);
  const std::size_t recorded = readRows(tmp_ / "s/sweep.db").size();
  ASSERT_GE(recorded, 2u);
  ASSERT_LT(recorded, 8u) << "the sweep finished before it was interrupted";

  const Result second = strata({"sweep", file.string(), "--out", "s", "-j", "2", "--no-report"});
  ASSERT_EQ(second.exit_code, 0) << second.err;
  const std::string expect = std::to_string(recorded) + " recorded already, " +
                             std::to_string(8 - recorded) + " to run";
  EXPECT_NE(second.err.find(expect), std::string::npos) << second.err;
  // It ran those and no others: one "ok" progress line per missing point.
  std::size_t ran = 0;
  for (const auto& line : strata::testing::splitLines(second.err)) {
    ran += line.find("; ok ") != std::string::npos;
  }
  EXPECT_EQ(ran, 8 - recorded) << second.err;
  EXPECT_EQ(readRows(tmp_ / "s/sweep.db").size(), 8u);
}

// A point whose override the pipeline accepts but the run refuses (a ground truth that does
// not exist) is a failed row with the error naming the stage and the file; the others finish.
TEST_F(SweepTest, AFailingPointIsAFailedRowAndTheOthersFinish) {
  const std::string text = std::regex_replace(
      sweepText(), std::regex("      - name: d04\n        set: \\[graph.node_distance=0.4\\]\n"),
      "      - name: d04\n        set: [graph.node_distance=0.4]\n"
      "  - name: truth\n    variants:\n      - name: given\n      - name: missing\n"
      "        set: [eval_slam.ground_truth=/nonexistent/trajectory.txt]\n");
  const fs::path file = write("failing.yaml", text);
  // One seed only: 8 points, 4 of them failing.
  const fs::path one_seed =
      write("one_seed.yaml", std::regex_replace(readFile(file), std::regex("seeds: \\[1, 2\\]"),
                                                "seeds: [1]"));
  const Result r = strata({"sweep", one_seed.string(), "--out", "f", "-j", "2", "--no-report"});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  const auto rows = readRows(tmp_ / "f/sweep.db");
  ASSERT_EQ(rows.size(), 8u) << r.err;
  int failed = 0;
  for (const auto& [key, row] : rows) {
    const bool missing = row.point.find("truth=missing") != std::string::npos;
    if (missing) {
      ++failed;
      EXPECT_EQ(row.exit_code, 2) << row.point;
      EXPECT_NE(row.error.find("eval_slam"), std::string::npos) << row.error;
      EXPECT_NE(row.error.find("/nonexistent/trajectory.txt"), std::string::npos) << row.error;
      EXPECT_TRUE(row.metrics.empty());
    } else {
      EXPECT_EQ(row.exit_code, 0) << row.point << ": " << row.error;
      EXPECT_TRUE(row.metrics.contains("eval_slam.ate_rmse"));
    }
  }
  EXPECT_EQ(failed, 4);
  EXPECT_NE(r.err.find("4 ok, 4 failed"), std::string::npos) << r.err;
}

// The GNU parallel route: --plan writes one command per point, parallel runs them, --collect
// merges them; the database has the same rows as the local route's (times aside).
TEST_F(SweepTest, GnuParallelRouteGivesTheSameRowsAsTheLocalRoute) {
  if (std::system("command -v parallel > /dev/null 2>&1") != 0) {
    if (std::getenv("CI") != nullptr) FAIL() << "GNU parallel is not installed (scripts/setup)";
    GTEST_SKIP() << "GNU parallel is not installed";
  }
  const fs::path file = write("smoke.yaml", sweepText());
  const Result local = strata({"sweep", file.string(), "--out", "local", "-j", "2", "--no-report"});
  ASSERT_EQ(local.exit_code, 0) << local.err;
  const Result plan = strata({"sweep", file.string(), "--out", "planned", "--plan"});
  ASSERT_EQ(plan.exit_code, 0) << plan.err;
  EXPECT_FALSE(fs::exists(tmp_ / "planned/sweep.db") && !readRows(tmp_ / "planned/sweep.db").empty())
      << "--plan ran points";
  EXPECT_EQ(strata::testing::splitLines(readFile(tmp_ / "planned/plan.txt")).size(), 8u);
  EXPECT_TRUE(fs::exists(tmp_ / "planned/plan.slurm"));
  ASSERT_EQ(shell("parallel --will-cite --joblog planned/joblog --resume-failed -j 2 "
                  "< planned/plan.txt > parallel.log 2>&1"),
            0)
      << readFile(tmp_ / "parallel.log");
  const Result collect = strata({"sweep", "--collect", "planned", "--no-report"});
  ASSERT_EQ(collect.exit_code, 0) << collect.err;
  const auto a = readRows(tmp_ / "local/sweep.db");
  const auto b = readRows(tmp_ / "planned/sweep.db");
  ASSERT_EQ(a.size(), 8u);
  ASSERT_EQ(b.size(), a.size());
  for (const auto& [key, r] : a) {
    ASSERT_EQ(b.count(key), 1u) << r.point;
    const Row& o = b.at(key);
    EXPECT_EQ(o.point, r.point);
    EXPECT_EQ(o.dataset, r.dataset);
    EXPECT_EQ(o.seed, r.seed);
    EXPECT_EQ(o.exit_code, r.exit_code);
    EXPECT_EQ(o.metrics, r.metrics) << r.point;
    // The overrides differ only in the sweep's folder.
    EXPECT_EQ(std::regex_replace(o.overrides, std::regex("planned/"), "local/"), r.overrides);
  }
  // --resume-failed: run again, parallel runs nothing new and the rows stay.
  ASSERT_EQ(shell("parallel --will-cite --joblog planned/joblog --resume-failed -j 2 "
                  "< planned/plan.txt > parallel2.log 2>&1"),
            0);
  EXPECT_EQ(strata::testing::splitLines(readFile(tmp_ / "planned/joblog")).size(), 9u)
      << "a header and one line per point";
}

// The shipped sweeps (sweeps/) check out: every point resolves against the built plugins.
TEST_F(SweepTest, EveryShippedSweepValidates) {
  std::size_t n = 0;
  for (const auto& e : fs::directory_iterator(STRATA_SOURCE_DIR "/sweeps")) {
    if (e.path().extension() != ".yaml") continue;
    ++n;
    // From the source tree: the sweeps' paths are relative to it, as the README runs them.
    const Result r = strata({"sweep", e.path().string(), "--validate"}, STRATA_SOURCE_DIR);
    EXPECT_EQ(r.exit_code, 0) << e.path() << ": " << r.err;
    EXPECT_NE(r.err.find(": ok ("), std::string::npos) << r.err;
  }
  EXPECT_GE(n, 2u);
  const Result ablation =
      strata({"sweep", "sweeps/paper_ablation.yaml", "--validate"}, STRATA_SOURCE_DIR);
  EXPECT_NE(ablation.err.find("ok (36 points x datasets = 108 runs)"), std::string::npos)
      << ablation.err;
  EXPECT_FALSE(fs::exists(fs::path(STRATA_SOURCE_DIR) / "out/sweep")) << "--validate wrote";
}

// Bad sweep files are refused before anything runs, each error at its file:line:col.
TEST_F(SweepTest, BadSweepFilesAreRefusedBeforeAnythingRuns) {
  struct Case {
    std::string name, text, expect;
  };
  const std::string base = sweepText();
  const std::vector<Case> cases = {
      {"unknown_key", std::regex_replace(base, std::regex("    seeds: \\[1, 2\\]"),
                                         "    seeds: [1, 2]\n    seed: 3"),
       "unknown_key.yaml:7:5: error: datasets.0: unknown key \"seed\"; did you mean \"seeds\"?"},
      {"no_stage",
       std::regex_replace(base, std::regex("graph.node_distance=0.4"), "grahp.node_distance=0.4"),
       "no_stage.yaml:22:15: error: --set grahp.node_distance=0.4: no stage 'grahp'"},
      {"wrong_type",
       std::regex_replace(base, std::regex("graph.node_distance=0.4"), "graph.node_distance=far"),
       "wrong_type.yaml:22:15: error: "},
      {"unknown_variant", base + "points:\n  - {matcher: icp, nodes: d08}\n",
       "unknown_variant.yaml:24:20: error: point 1: axis 'nodes' has no variant 'd08'"},
  };
  for (const auto& c : cases) {
    const fs::path file = write(c.name + ".yaml", c.text);
    const Result r = strata({"sweep", file.string(), "--out", c.name});
    EXPECT_EQ(r.exit_code, 2) << c.name << ": " << r.err;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << c.name << ":\n" << r.err;
    EXPECT_FALSE(fs::exists(tmp_ / c.name)) << c.name << ": something ran";
  }
  // The wrong type names the param and what it expected.
  const Result r = strata({"sweep", (tmp_ / "wrong_type.yaml").string(), "--out", "x"});
  EXPECT_NE(r.err.find("node_distance"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("number"), std::string::npos) << r.err;
}

}  // namespace
