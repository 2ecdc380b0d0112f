// The strata command line, run as a user runs it: exit codes, the first line
// of stderr on bad input, plugins listing and describe, --set, --threads,
// graph output, and SIGINT that still lets every stage finish.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "test_support.h"

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {

namespace fs = std::filesystem;

struct CliResult {
  int exit_code = -1;
  std::string out;
  std::string err;
  std::string firstErrLine() const { return err.substr(0, err.find('\n')); }
  int errLines() const {
    int n = 0;
    for (char c : err) n += c == '\n';
    return n;
  }
};

using strata::testing::readFile;

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = tmp_.path(); }

  fs::path write(const std::string& name, const std::string& text) { return tmp_.write(name, text); }

  // Runs `strata args...` with the test plugins on STRATA_PLUGIN_PATH. With
  // sigint_after_ms >= 0, sends SIGINT that long after the start.
  CliResult strata(const std::vector<std::string>& args, int sigint_after_ms = -1) {
    const fs::path out = dir_ / "stdout.txt", err = dir_ / "stderr.txt";
    const pid_t pid = ::fork();
    if (pid == 0) {
      ::setenv("STRATA_PLUGIN_PATH", STRATA_TEST_PLUGIN_DIR, 1);
      const int o = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int e = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(o, 1);
      ::dup2(e, 2);
      ::chdir(dir_.c_str());
      std::vector<char*> argv;
      std::string bin = STRATA_BINARY;
      argv.push_back(bin.data());
      std::vector<std::string> copy = args;
      for (auto& a : copy) argv.push_back(a.data());
      argv.push_back(nullptr);
      ::execv(bin.c_str(), argv.data());
      ::_exit(127);
    }
    if (sigint_after_ms >= 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(sigint_after_ms));
      ::kill(pid, SIGINT);
    }
    int status = 0;
    ::waitpid(pid, &status, 0);
    CliResult r;
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    r.out = readFile(out);
    r.err = readFile(err);
    return r;
  }

  strata::testing::TempDir tmp_{"strata_cli"};
  fs::path dir_;
};

constexpr const char* kChain = R"(pipeline: chain
stages:
  - id: src
    type: test.source
    params: {count: 20, period_ms: 10}
  - id: scale
    type: test.scale
    in: {odom: src.odom}
    params: {factor: 2}
  - id: sink
    type: test.sink
    in: {odom: scale.odom}
    params: {path: chain.txt}
)";

TEST_F(CliTest, MissingFileIsExitTwoWithOneLine) {
  const auto r = strata({"run", (dir_ / "nope.yaml").string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.errLines(), 1) << r.err;
  EXPECT_NE(r.firstErrLine().find("nope.yaml"), std::string::npos) << r.err;
}

TEST_F(CliTest, EmptyFileIsExitTwoWithOneLine) {
  const auto p = write("empty.yaml", "");
  const auto r = strata({"validate", p.string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.errLines(), 1) << r.err;
  EXPECT_NE(r.firstErrLine().find("empty.yaml"), std::string::npos) << r.err;
  EXPECT_NE(r.firstErrLine().find("empty"), std::string::npos) << r.err;
}

TEST_F(CliTest, YamlSyntaxErrorIsExitTwoWithLineNumber) {
  const auto p = write("broken.yaml", "pipeline: x\nstages:\n  - id: a\n    type: [unclosed\n");
  const auto r = strata({"run", p.string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.errLines(), 1) << r.err;
  EXPECT_NE(r.firstErrLine().find("broken.yaml:"), std::string::npos) << r.err;
  EXPECT_EQ(r.firstErrLine().find("Segmentation"), std::string::npos);
}

TEST_F(CliTest, UnknownFlagIsExitTwo) {
  const auto p = write("chain.yaml", kChain);
  const auto r = strata({"run", p.string(), "--frobnicate"});
  EXPECT_EQ(r.exit_code, 2);
}

TEST_F(CliTest, ValidateAcceptsGoodPipeline) {
  const auto p = write("chain.yaml", kChain);
  const auto r = strata({"validate", p.string()});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("ok (3 stages, 2 wires)"), std::string::npos) << r.out;
}

TEST_F(CliTest, EveryShippedPipelineValidates) {
  if (!STRATA_HAVE_PLUGINS) GTEST_SKIP() << "built without plugins";
  std::size_t n = 0;
  for (const auto& e : fs::directory_iterator(STRATA_SOURCE_DIR "/pipelines")) {
    if (e.path().extension() != ".yaml") continue;
    ++n;
    const auto r = strata({"validate", e.path().string()});
    EXPECT_EQ(r.exit_code, 0) << e.path() << ": " << r.err;
    EXPECT_NE(r.out.find(": ok ("), std::string::npos) << r.out;
  }
  EXPECT_GE(n, 6u) << "pipelines/ holds the paper's pipelines";
}

TEST_F(CliTest, TheThreeDBackendsBadParamsAreRefusedAtValidateWithTheirLine) {
  if (!STRATA_HAVE_PLUGINS) GTEST_SKIP() << "built without plugins";
  const auto p = write("bad3d.yaml", R"(pipeline: bad-3d
stages:
  - id: log
    type: driver.dataset
    params: {path: room}
  - id: map3d
    type: map.octomap3d
    in: {scan: log.scan, pose: log.truth}
    params:
      resolution: 0
  - id: projected
    type: map.octomap_project
    in: {octree: map3d.octree}
    params:
      z_min: 1.0
      z_max: 0.5
)");
  const auto r = strata({"validate", p.string()});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("2 errors"), std::string::npos) << r.err;
  // A resolution <= 0 (the schema) and a band with min >= max (the stage's check_params), each at
  // its own line.
  EXPECT_NE(r.err.find("bad3d.yaml:10:7: error: map3d.resolution: must be > 0"), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("bad3d.yaml:16:7: error: projected.z_max: must be above z_min"),
            std::string::npos)
      << r.err;
  // The band's check runs on the schema-valid params only, with the defaults filled: a z_max
  // below the default z_min is refused too.
  const auto q = strata({"validate", p.string(), "--set", "map3d.resolution=0.05", "--set",
                         "projected.z_min=0.05", "--set", "projected.z_max=0.01"});
  EXPECT_EQ(q.exit_code, 2) << q.err;
  EXPECT_NE(q.err.find("projected.z_max: must be above z_min"), std::string::npos) << q.err;
}

TEST_F(CliTest, RunWritesOutputsUnderOut) {
  const auto p = write("chain.yaml", kChain);
  const auto r = strata({"run", p.string(), "--out", "results"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string text = readFile(dir_ / "results" / "chain.txt");
  EXPECT_NE(text.find("10000000 base_link 2.000000"), std::string::npos) << text;
  // The run summary names every stage.
  EXPECT_NE(r.err.find("scale"), std::string::npos);
  EXPECT_NE(r.err.find("20 events"), std::string::npos) << r.err;
}

TEST_F(CliTest, SetOverridesAParam) {
  const auto p = write("chain.yaml", kChain);
  const auto r = strata({"run", p.string(), "--set", "scale.factor=10", "--out", "o"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(readFile(dir_ / "o" / "chain.txt").find("10000000 base_link 10.000000"),
            std::string::npos);
}

TEST_F(CliTest, SetWithWrongTypeIsRejectedBySchema) {
  const auto p = write("chain.yaml", kChain);
  const auto r = strata({"run", p.string(), "--set", "scale.factor=abc"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.firstErrLine().find("factor"), std::string::npos) << r.err;
  EXPECT_NE(r.firstErrLine().find("--set"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "chain.txt"));
}

TEST_F(CliTest, SetTypeSwapsTheStageAlgorithm) {
  const auto p = write("chain.yaml", kChain);
  const auto r = strata({"run", p.string(), "--set", "scale.type=test.swap_xy", "--out", "o"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // Message 1: x = 1, y = 7919 % 101 / 10 = 4.1; swapped and doubled.
  EXPECT_NE(readFile(dir_ / "o" / "chain.txt").find("10000000 base_link 8.200000 2.000000"),
            std::string::npos)
      << readFile(dir_ / "o" / "chain.txt");
  EXPECT_NE(r.err.find("test.swap_xy"), std::string::npos) << r.err;  // in the run summary
}

TEST_F(CliTest, ThreadsTwoGivesTheSameOutputAsDefault) {
  const auto p = write("chain.yaml", kChain);
  ASSERT_EQ(strata({"run", p.string(), "--out", "one"}).exit_code, 0);
  ASSERT_EQ(strata({"run", p.string(), "--out", "two", "--threads", "2"}).exit_code, 0);
  const std::string one = readFile(dir_ / "one" / "chain.txt");
  EXPECT_FALSE(one.empty());
  EXPECT_EQ(one, readFile(dir_ / "two" / "chain.txt"));
}

TEST_F(CliTest, FailingStageIsExitOneNamingTheStage) {
  const auto p = write("chain.yaml", kChain);
  const auto r = strata({"run", p.string(), "--set", "scale.fail_at=5", "-q"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.firstErrLine().find("stage 'scale'"), std::string::npos) << r.err;
  EXPECT_EQ(readFile(dir_ / "chain.txt").rfind("# partial\n", 0), 0u);
}

TEST_F(CliTest, PluginsListsTypesWithPorts) {
  const auto r = strata({"plugins"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("test.source"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("test.merge"), std::string::npos) << r.out;
  // Ports with their message types; optional inputs marked.
  EXPECT_NE(r.out.find("out    odom           Odometry"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("(optional)"), std::string::npos) << r.out;
}

TEST_F(CliTest, PluginsDescribePrintsParamsWithTypesAndDefaults) {
  const auto r = strata({"plugins", "describe", "test.source"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::istringstream in(r.out);
  bool found_count = false, found_frame = false;
  for (std::string line; std::getline(in, line);) {
    std::istringstream words(line);
    std::string name, type, def;
    words >> name >> type >> def;
    if (name == "count") {
      found_count = true;
      EXPECT_EQ(type, "integer");
      EXPECT_EQ(def, "10");
    }
    if (name == "frame_id") {
      found_frame = true;
      EXPECT_EQ(type, "string");
      EXPECT_EQ(def, "\"odom\"");
    }
  }
  EXPECT_TRUE(found_count) << r.out;
  EXPECT_TRUE(found_frame) << r.out;
}

TEST_F(CliTest, DescribeUnknownTypeSuggests) {
  const auto r = strata({"plugins", "describe", "test.sorce"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.firstErrLine().find("test.source"), std::string::npos) << r.err;
}

TEST_F(CliTest, GraphPrintsDot) {
  const auto p = write("chain.yaml", kChain);
  const auto r = strata({"graph", p.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.rfind("digraph", 0), 0u) << r.out;
  EXPECT_NE(r.out.find("\"src\" -> \"scale\""), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"scale\" -> \"sink\""), std::string::npos) << r.out;
}

TEST_F(CliTest, SigintStopsCleanlyAndEveryStageFinishes) {
  // 100000 messages at 200 us each would take 20 s; interrupt after 1 s.
  const auto p = write("long.yaml", R"(pipeline: long
stages:
  - id: src
    type: test.source
    params: {count: 100000, period_ms: 1}
  - id: slow
    type: test.scale
    in: {odom: src.odom}
    params: {sleep_us: 200}
  - id: sink
    type: test.sink
    in: {odom: slow.odom}
    params: {path: long.txt}
)");
  const auto r = strata({"run", p.string(), "--threads", "2"}, 1000);
  EXPECT_EQ(r.exit_code, 130) << r.err;
  const std::string text = readFile(dir_ / "long.txt");
  ASSERT_EQ(text.rfind("# partial\n", 0), 0u) << text.substr(0, 100);
  std::size_t n = 0;
  for (char c : text) n += c == '\n';
  EXPECT_GT(n, 10u);
  EXPECT_LT(n, 100000u);
}

// strata info plays a log through its driver: the counts are what the
// driver tests assert (plugins/drivers/tests).
TEST_F(CliTest, InfoSummarisesACarmenLog) {
  if (!STRATA_HAVE_PLUGINS) GTEST_SKIP() << "built without plugins";
  if (!std::filesystem::exists(STRATA_DATA_DIR "/mit-csail/mit-csail.clf")) {
    GTEST_SKIP() << "data not found: " << STRATA_DATA_DIR "/mit-csail/mit-csail.clf";
  }
  const auto r = strata({"info", STRATA_DATA_DIR "/mit-csail/mit-csail.clf", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["driver"], "driver.carmen");
  EXPECT_EQ(j["played"]["scan"]["messages"], 1988);
  EXPECT_EQ(j["played"]["scan"]["beams_max"], 361);
  EXPECT_EQ(j["played"]["odom"]["messages"], 0);  // MIT CSAIL has no ODOM lines
  EXPECT_NEAR(j["played"]["scan"]["duration"].get<double>(), 424.0, 0.5);
  const auto with_odom = strata({"info", STRATA_DATA_DIR "/mit-csail/mit-csail.clf", "--json",
                                 "--set", "odom_from_laser=true"});
  ASSERT_EQ(with_odom.exit_code, 0) << with_odom.err;
  EXPECT_EQ(nlohmann::json::parse(with_odom.out)["played"]["odom"]["messages"], 1988);
}

TEST_F(CliTest, InfoSummarisesTheIntelBag) {
  if (!STRATA_HAVE_PLUGINS) GTEST_SKIP() << "built without plugins";
  if (!std::filesystem::exists(STRATA_DATA_DIR "/intel/intel.bag")) {
    GTEST_SKIP() << "data not found: " << STRATA_DATA_DIR "/intel/intel.bag";
  }
  const auto r = strata({"info", STRATA_DATA_DIR "/intel/intel.bag", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["driver"], "driver.rosbag");
  EXPECT_EQ(j["summary"]["format"], "ROS bag 2.0");
  // The same counts as the rosbag driver tests, and as the data README.
  EXPECT_EQ(j["played"]["scan"]["messages"], 13631);
  EXPECT_EQ(j["played"]["odom"]["messages"], 26915);
  EXPECT_EQ(j["played"]["scan"]["beams_max"], 180);
  EXPECT_EQ(j["played"]["scan"]["stamps_backwards"], 631);
  int scan_topic_messages = -1;
  for (const auto& t : j["summary"]["topics"]) {
    if (t["name"] == "/scan") scan_topic_messages = t["messages"];
  }
  EXPECT_EQ(scan_topic_messages, 13631);
}

TEST_F(CliTest, InfoOnAMissingFileIsExitTwo) {
  const auto r = strata({"info", (dir_ / "nope.bag").string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.errLines(), 1) << r.err;
  EXPECT_NE(r.firstErrLine().find("nope.bag"), std::string::npos) << r.err;
}

// Issue #5 on the simulated paper room, end to end as a user runs it: render
// the default scene, map it with each matcher (a one-word --set swap), score
// both and the raw odometry against the simulator's true trajectory.
TEST_F(CliTest, PaperRoomLaserSlamBothMatchersWithinThreeCentimetres) {
  if (!STRATA_HAVE_PLUGINS) GTEST_SKIP() << "built without plugins";
  const std::string room = (dir_ / "room").string();
  const auto sim = strata({"sim", STRATA_SOURCE_DIR "/scenes/paper_room.yaml", room});
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  auto ate = [&](const std::string& estimate) {
    const auto r = strata({"eval", "traj", estimate, room + "/trajectory.txt", "--json"});
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return nlohmann::json::parse(r.out)["rmse_m"].get<double>();
  };
  double odometry = 0.0;
  for (const std::string matcher : {"slam.correlative", "slam.icp"}) {
    const std::string out = (dir_ / matcher).string();
    const auto run = strata({"run", STRATA_SOURCE_DIR "/pipelines/laser_slam.yaml", "--set",
                             "log.path=" + room, "--set", "slam.type=" + matcher, "--out", out,
                             "-q"});
    ASSERT_EQ(run.exit_code, 0) << matcher << ": " << run.err;
    const double slam = ate(out + "/slam.tum");
    odometry = ate(out + "/odometry.tum");
    EXPECT_LE(slam, 0.03) << matcher;
    EXPECT_GE(odometry, 3.0 * slam) << matcher << ": raw odometry must be at least 3x worse";
  }
  EXPECT_GT(odometry, 0.0);
}

}  // namespace
