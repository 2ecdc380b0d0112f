// The strata command line, run as a user runs it: exit codes, the first line
// of stderr on bad input, plugins listing and describe, --set, --threads,
// graph output, and SIGINT that still lets every stage finish.
#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <bzlib.h>
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <nlohmann/json.hpp>

#include "test_support.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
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
  long peak_rss_kb = 0;  // the process's peak resident memory (wait4's ru_maxrss)
  double cpu_seconds = 0;  // the CPU time it used, user and system (wait4)
  double wall_seconds = 0;  // from the start to its exit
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
    return strataInterrupted(args, sigint_after_ms >= 0 ? std::vector<int>{sigint_after_ms}
                                                        : std::vector<int>{});
  }

  // The same, sending SIGINT at each of these times (ms after the start, increasing).
  CliResult strataInterrupted(const std::vector<std::string>& args,
                              const std::vector<int>& sigints_ms) {
    const auto start = std::chrono::steady_clock::now();
    const fs::path out = dir_ / "stdout.txt", err = dir_ / "stderr.txt";
    const pid_t pid = ::fork();
    if (pid == 0) {
      ::setenv("STRATA_PLUGIN_PATH", plugin_path_.c_str(), 1);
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
    for (const int ms : sigints_ms) {
      std::this_thread::sleep_until(start + std::chrono::milliseconds(ms));
      ::kill(pid, SIGINT);
    }
    int status = 0;
    struct rusage usage {};
    ::wait4(pid, &status, 0, &usage);
    CliResult r;
    r.wall_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    r.peak_rss_kb = usage.ru_maxrss;
    r.cpu_seconds = usage.ru_utime.tv_sec + usage.ru_stime.tv_sec +
                    1e-6 * (usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    r.out = readFile(out);
    r.err = readFile(err);
    return r;
  }

  strata::testing::TempDir tmp_{"strata_cli"};
  fs::path dir_;
  std::string plugin_path_ = STRATA_TEST_PLUGIN_DIR;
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

// Issue 16: "billion laughs", nine levels of nine nested YAML aliases (under 1 KB, 387 million
// values once expanded), as a pipeline, a scene and a sweep file: each refused at once with the
// limit named (yaml_json.h: kYamlMaxValues), exit 2; and lists nested too deep.
TEST_F(CliTest, NestedAliasFilesAreRefusedWithinASecond) {
  std::string bomb = "x-a0: &a0 [x, x, x, x, x, x, x, x, x]\n";
  for (int i = 1; i < 10; ++i) {
    bomb += "x-a" + std::to_string(i) + ": &a" + std::to_string(i) + " [";
    for (int j = 0; j < 9; ++j) bomb += (j ? ", *a" : "*a") + std::to_string(i - 1);
    bomb += "]\n";
  }
  ASSERT_LT(bomb.size(), 1024u);
  struct Case {
    const char* name;
    std::string text;
    std::vector<std::string> args;
    const char* line;  // where the refusal points: the first anchor's line
  };
  const fs::path pipeline = dir_ / "bomb_pipeline.yaml", scene = dir_ / "bomb_scene.yaml",
                 sweep = dir_ / "bomb_sweep.yaml";
  const Case cases[] = {
      {"pipeline", "pipeline: bomb\nversion: 1\n" + bomb + "stages: []\n",
       {"validate", pipeline.string()},
       ":3:"},
      {"scene", "scene: bomb\n" + bomb, {"sim", scene.string(), (dir_ / "room").string()}, ":2:"},
      {"sweep", "sweep: bomb\nversion: 1\n" + bomb, {"sweep", sweep.string(), "--validate"},
       ":3:"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    std::ofstream(c.args[1]) << c.text;
    const auto r = strata(c.args);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find(c.args[1] + c.line), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("expands to more than 100000 values (the limit"), std::string::npos)
        << r.err;
    // The CPU time of the whole process, start to refusal (0.1-0.3 s here): wall time would
    // count the other tests that CI runs beside it. Sanitizer builds run several times slower.
#if !defined(__SANITIZE_ADDRESS__)
    EXPECT_LT(r.cpu_seconds, 1.0);
#endif
  }
  // Nesting: 100 levels pass yaml-cpp's parser but not the converter's limit; 5000 levels are
  // refused by the parser itself (its depth guard), never a stack overflow.
  for (const int levels : {100, 5000}) {
    SCOPED_TRACE(std::to_string(levels) + " levels");
    std::ofstream(pipeline) << "pipeline: deep\nversion: 1\nx-deep: " << std::string(levels, '[')
                            << std::string(levels, ']') << "\nstages: []\n";
    const auto r = strata({"validate", pipeline.string()});
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find(pipeline.string() + ":3:"), std::string::npos) << r.err;
  }
}

// Issue 16: files whose headers claim sizes they do not hold are refused without allocating
// what they claim: a bag record whose header claims a 2 GB field and one whose data claims
// 2 GB, a CARMEN line claiming 2 billion beams, a PGM claiming 100000 x 100000 pixels. Each
// exits 2 (or, for the lenient bag reader, skips the record with a warning) with a peak
// resident memory under 100 MB.
// `n` zero bytes as one bzip2 stream, compressed in pieces (the zeros are never all in memory).
std::string bzip2Zeros(std::uint32_t n) {
  bz_stream s{};
  EXPECT_EQ(BZ2_bzCompressInit(&s, 9, 0, 0), BZ_OK);
  std::vector<char> zeros(1 << 20, '\0');
  std::string out;
  std::vector<char> buf(1 << 16);
  std::uint32_t left = n;
  int rc = BZ_RUN_OK;
  do {
    if (s.avail_in == 0 && left > 0) {
      const auto take = std::min<std::uint32_t>(left, static_cast<std::uint32_t>(zeros.size()));
      s.next_in = zeros.data();
      s.avail_in = take;
      left -= take;
    }
    s.next_out = buf.data();
    s.avail_out = static_cast<unsigned>(buf.size());
    rc = BZ2_bzCompress(&s, left == 0 && s.avail_in == 0 ? BZ_FINISH : BZ_RUN);
    out.append(buf.data(), buf.size() - s.avail_out);
  } while (rc != BZ_STREAM_END && rc >= 0);
  EXPECT_EQ(rc, BZ_STREAM_END);
  BZ2_bzCompressEnd(&s);
  return out;
}

TEST_F(CliTest, ClaimedSizesAreRefusedWithoutAllocatingThem) {
  if (!STRATA_HAVE_PLUGINS) GTEST_SKIP() << "built without plugins";
  auto write = [&](const std::string& name, const std::string& bytes) {
    std::ofstream(dir_ / name, std::ios::binary) << bytes;
    return (dir_ / name).string();
  };
  auto le32 = [](std::uint32_t v) {
    return std::string{static_cast<char>(v & 0xFF), static_cast<char>((v >> 8) & 0xFF),
                       static_cast<char>((v >> 16) & 0xFF), static_cast<char>((v >> 24) & 0xFF)};
  };
  auto field = [&](const std::string& name, const std::string& value) {
    return le32(static_cast<std::uint32_t>(name.size() + 1 + value.size())) + name + "=" + value;
  };
  // A bag header record (op 0x03) padded to 4096 bytes as rosbag writes it, then a record.
  const std::string bag_header_fields = field("op", "\x03") + field("index_pos", std::string(8, '\0')) +
                                        field("conn_count", le32(0)) + field("chunk_count", le32(0));
  const std::string bag_header = le32(static_cast<std::uint32_t>(bag_header_fields.size())) +
                                 bag_header_fields + le32(4096 - 4 - bag_header_fields.size() - 4 - 13) +
                                 std::string(4096 - 4 - bag_header_fields.size() - 4 - 13, ' ');
  const std::string magic = "#ROSBAG V2.0\n";
  // A record whose header holds one field claiming 2 GB.
  const std::string huge_field = le32(64) + le32(0x7FFFFFFFu) + "op=" + std::string(56, 'x') + le32(0);
  // A connection record (op 0x07) whose data claims 2 GB.
  const std::string conn_fields = field("op", "\x07") + field("conn", le32(0)) + field("topic", "/scan");
  const std::string huge_data =
      le32(static_cast<std::uint32_t>(conn_fields.size())) + conn_fields + le32(0x7FFFFFFFu) + "abc";
  const std::string pgm_yaml = "image: huge.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n"
                               "occupied_thresh: 0.65\nfree_thresh: 0.196\nnegate: 0\n";
  // A chunk whose bzip2 data (a few KB) really inflates to the 512 MiB it declares.
  const std::uint32_t bomb_size = 512u << 20;
  const std::string bomb = bzip2Zeros(bomb_size);
  const std::string chunk_fields =
      field("op", "\x05") + field("compression", "bz2") + field("size", le32(bomb_size));
  const std::string bomb_chunk = le32(static_cast<std::uint32_t>(chunk_fields.size())) +
                                 chunk_fields + le32(static_cast<std::uint32_t>(bomb.size())) +
                                 bomb;
  write("huge.pgm", "P5\n100000 100000\n255\n" + std::string(64, '\0'));
  std::string carmen = "ROBOTLASER1 0 -1.5708 3.14159 0.00873 50.0 0.01 0 2000000000";
  for (int i = 0; i < 40; ++i) carmen += " 1.0";
  carmen += "\n";
  struct Case {
    const char* name;
    std::vector<std::string> args;
    const char* refusal;
  };
  const Case cases[] = {
      {"bag field",
       {"info", write("field.bag", magic + bag_header + huge_field)},
       "offset 4096: damaged record (its header fields are damaged)"},
      {"bag data",
       {"info", write("data.bag", magic + bag_header + huge_data)},
       "inside the record at offset 4096 (the file ends inside its data)"},
      {"bag bz2 bomb",
       {"info", write("bomb.bag", magic + bag_header + bomb_chunk)},
       "data inflate past 16777216 bytes, the limit (1024 times its compressed size"},
      {"carmen", {"info", write("beams.clf", carmen)}, "'2000000000' is not a valid count (an integer, at most 1048576, the limit)"},
      {"pgm",
       {"eval", write("huge.yaml", pgm_yaml), (dir_ / "huge.yaml").string()},
       "10000000000 pixels expected, 64 present"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const auto r = strata(c.args);
    EXPECT_TRUE(r.exit_code == 2 || (r.exit_code == 0 && r.err.find("warning") != std::string::npos))
        << r.exit_code << " " << r.err;
    EXPECT_LT(r.peak_rss_kb, 100 * 1024) << r.err;
    EXPECT_NE(r.err.find(c.refusal), std::string::npos) << r.err;
  }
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

TEST_F(CliTest, SetInRewiresAnInput) {
  const auto p = write("chain.yaml", kChain);
  // The sink reads the source directly: message 1 is x = 1 unscaled (2 through the scale).
  const auto r = strata({"run", p.string(), "--set", "sink.in.odom=src.odom", "--out", "o"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(readFile(dir_ / "o" / "chain.txt").find("10000000 base_link 1.000000 4.100000"),
            std::string::npos)
      << readFile(dir_ / "o" / "chain.txt");
}

TEST_F(CliTest, SetInWithAWrongPortTypeIsExitTwoWithTheFilesWiringMessage) {
  const std::string two_sources = R"(pipeline: two
stages:
  - id: src
    type: test.source
    params: {count: 3}
  - id: poses
    type: test.pose_source
  - id: scale
    type: test.scale
    in: {odom: WIRE}
  - id: sink
    type: test.sink
    in: {odom: scale.odom}
    params: {path: out.txt}
)";
  auto with = [&](const std::string& wire) {
    std::string text = two_sources;
    text.replace(text.find("WIRE"), 4, wire);
    return text;
  };
  // The file wired wrongly...
  const auto bad_file = write("bad.yaml", with("poses.pose"));
  const auto from_file = strata({"validate", bad_file.string()});
  ASSERT_EQ(from_file.exit_code, 2) << from_file.err;
  const std::string file_line = from_file.firstErrLine();
  const std::string message = file_line.substr(file_line.find("error: ") + 7);
  EXPECT_EQ(file_line.rfind(bad_file.string() + ":10:", 0), 0u) << file_line;
  EXPECT_EQ(message, "stage 'scale': port odom expects Odometry but poses.pose carries Pose2D");
  // ... and a good file rewired wrongly from the command line: the same message, at the flag.
  const auto good_file = write("good.yaml", with("src.odom"));
  ASSERT_EQ(strata({"validate", good_file.string()}).exit_code, 0);
  const auto from_set =
      strata({"validate", good_file.string(), "--set", "scale.in.odom=poses.pose"});
  EXPECT_EQ(from_set.exit_code, 2) << from_set.err;
  EXPECT_EQ(from_set.errLines(), 1) << from_set.err;
  EXPECT_EQ(from_set.firstErrLine(),
            "--set: error: --set scale.in.odom=poses.pose: " + message);
  // A malformed wire and an unknown upstream port are refused the same way.
  EXPECT_EQ(strata({"validate", good_file.string(), "--set", "scale.in.odom=poses"}).exit_code, 2);
  const auto no_port =
      strata({"validate", good_file.string(), "--set", "scale.in.odom=poses.odom"});
  EXPECT_EQ(no_port.exit_code, 2);
  EXPECT_NE(no_port.firstErrLine().find("has no output port 'odom'"), std::string::npos)
      << no_port.err;
}

TEST_F(CliTest, ARequiredInputThatReceivedNothingIsAWarningNamingStageAndPort) {
  const auto p = write("chain.yaml", kChain);
  const auto silent = strata({"run", p.string(), "--set", "src.count=0", "-q"});
  ASSERT_EQ(silent.exit_code, 0) << silent.err;
  EXPECT_NE(silent.err.find("stage 'scale' (test.scale): required input 'odom' received no message"),
            std::string::npos)
      << silent.err;
  const auto busy = strata({"run", p.string(), "-q"});
  ASSERT_EQ(busy.exit_code, 0) << busy.err;
  EXPECT_EQ(busy.err.find("received no message"), std::string::npos) << busy.err;
}

TEST_F(CliTest, ValidateReportsAStagesCrossParamCheckAtTheParamsLine) {
  const auto p = write("window.yaml", R"(pipeline: window
stages:
  - id: src
    type: test.source
  - id: w
    type: test.window
    in: {odom: src.odom}
    params:
      lo: 2
      hi: 1
)");
  const auto r = strata({"validate", p.string()});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(r.firstErrLine(), p.string() + ":10:7: error: w.hi: must be above lo (2)") << r.err;
  // The same check from the command line, and a passing one.
  const auto set = strata({"validate", p.string(), "--set", "w.hi=3", "--set", "w.lo=5"});
  EXPECT_EQ(set.exit_code, 2) << set.err;
  EXPECT_NE(set.firstErrLine().find("w.hi: must be above lo (5)"), std::string::npos) << set.err;
  EXPECT_EQ(strata({"validate", p.string(), "--set", "w.hi=3"}).exit_code, 0);
  // A hook that crashes is an error naming the library; strata itself survives.
  const auto crash = strata({"validate", p.string(), "--set", "w.crash_check=true"});
  EXPECT_EQ(crash.exit_code, 2) << crash.err;
  EXPECT_NE(crash.err.find("strata_test_plugins.so"), std::string::npos) << crash.err;
  EXPECT_NE(crash.err.find("SIGABRT"), std::string::npos) << crash.err;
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

// The four broken libraries of tests/sdk_fixtures, built against the SDK as a third party
// builds a plugin, on the plugin path beside the test plugins (and the real ones). Nothing may
// crash: each is refused where it can be told from its file, named with the reason, and the
// other commands go on; a run that needs one exits 2 naming it.
class CliFixtureTest : public CliTest {
 protected:
  void SetUp() override {
    CliTest::SetUp();
    plugin_path_ = std::string(STRATA_TEST_PLUGIN_DIR) + ":" + STRATA_FIXTURE_DIR;
  }
  static std::string lib(const char* name) {
    return (fs::path(STRATA_FIXTURE_DIR) / (std::string(name) + ".so")).string();
  }
  fs::path usePipeline(const char* type) {
    return write(std::string(type) + ".yaml", std::string("pipeline: uses\nstages:\n  - id: f\n    type: ") +
                                                  type + "\n");
  }
};

TEST_F(CliFixtureTest, ListingDescribingValidatingAndRunningOthersSucceedNamingTheRefused) {
  const auto plugins = strata({"plugins"});
  ASSERT_EQ(plugins.exit_code, 0) << plugins.err;
  EXPECT_NE(plugins.out.find("refused " + lib("fixture_string_abi") +
                             ": built with C++ string ABI 0"),
            std::string::npos)
      << plugins.out;
  EXPECT_NE(plugins.out.find("refused " + lib("fixture_other_abi") + ": built for plugin ABI 2"),
            std::string::npos)
      << plugins.out;
  EXPECT_NE(plugins.out.find("refused " + lib("fixture_bad_schema") +
                             ": stage type \"fixture.bad_schema\" has an unusable params schema"),
            std::string::npos)
      << plugins.out;
  // Listed from its manifest: none of its code ran, so nothing aborted.
  EXPECT_NE(plugins.out.find("fixture.abort_on_load"), std::string::npos) << plugins.out;
  EXPECT_NE(plugins.out.find("test.source"), std::string::npos) << plugins.out;

  const auto describe = strata({"plugins", "describe", "fixture.abort_on_load"});
  EXPECT_EQ(describe.exit_code, 0) << describe.err;
  EXPECT_EQ(strata({"plugins", "describe", "test.scale"}).exit_code, 0);

  const auto chain = write("chain.yaml", kChain);
  const auto validate = strata({"validate", chain.string()});
  EXPECT_EQ(validate.exit_code, 0) << validate.err;
  EXPECT_NE(validate.err.find(lib("fixture_string_abi")), std::string::npos) << validate.err;
  EXPECT_EQ(strata({"graph", chain.string()}).exit_code, 0);
  const auto run = strata({"run", chain.string(), "-q"});
  EXPECT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(readFile(dir_ / "chain.txt").empty(), false);
  // Validating a pipeline that uses the aborting library runs none of its code either.
  EXPECT_EQ(strata({"validate", usePipeline("fixture.abort_on_load").string()}).exit_code, 0);
}

TEST_F(CliFixtureTest, ARunThatUsesABrokenLibraryIsExitTwoNamingIt) {
  const std::pair<const char*, const char*> cases[] = {
      {"fixture.string_abi", "fixture_string_abi"},
      {"fixture.other_abi", "fixture_other_abi"},
      {"fixture.bad_schema", "fixture_bad_schema"},
      {"fixture.abort_on_load", "fixture_abort_on_load"},
  };
  for (const auto& [type, name] : cases) {
    SCOPED_TRACE(type);
    const auto r = strata({"run", usePipeline(type).string(), "-q"});
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find(lib(name)), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(".yaml:4:"), std::string::npos) << r.err;  // at the stage's type
  }
  const auto abort_run = strata({"run", usePipeline("fixture.abort_on_load").string(), "-q"});
  EXPECT_NE(abort_run.err.find("crashed (signal 6, SIGABRT)"), std::string::npos) << abort_run.err;
}

TEST_F(CliTest, NewPluginWritesAProjectAndRefusesCoreFamiliesAndBadNames) {
  const auto r = strata({"new-plugin", "acme.inflate", (dir_ / "acme").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* f : {"CMakeLists.txt", "schemas/acme.inflate.json", "src/inflate.h",
                        "src/plugin.cpp", "tests/inflate_test.cpp", "pipeline.yaml",
                        "README.md"}) {
    EXPECT_TRUE(fs::is_regular_file(dir_ / "acme" / f)) << f;
  }
  const std::string header = readFile(dir_ / "acme" / "src" / "inflate.h");
  EXPECT_NE(header.find("s.type = \"acme.inflate\""), std::string::npos) << header;
  EXPECT_NE(header.find("class Inflate"), std::string::npos) << header;
  EXPECT_NE(header.find("strata_schemas::acme_inflate"), std::string::npos) << header;
  EXPECT_NE(readFile(dir_ / "acme" / "CMakeLists.txt").find("strata_add_plugin_test("),
            std::string::npos);
  // Its schema passes the build's own check.
  const std::string check = std::string(STRATA_MANIFEST_TOOL) + " --check-schemas " +
                            (dir_ / "acme" / "schemas" / "acme.inflate.json").string();
  EXPECT_EQ(std::system(check.c_str()), 0);

  const auto core = strata({"new-plugin", "map.inflate", (dir_ / "m").string()});
  EXPECT_EQ(core.exit_code, 2);
  EXPECT_NE(core.firstErrLine().find("one of Strata's own families"), std::string::npos) << core.err;
  EXPECT_FALSE(fs::exists(dir_ / "m"));
  EXPECT_EQ(strata({"new-plugin", "Acme.Inflate", (dir_ / "n").string()}).exit_code, 2);
  EXPECT_EQ(strata({"new-plugin", "acme", (dir_ / "n").string()}).exit_code, 2);
  // An existing project is never overwritten.
  const auto again = strata({"new-plugin", "acme.inflate", (dir_ / "acme").string()});
  EXPECT_EQ(again.exit_code, 2);
  EXPECT_NE(again.firstErrLine().find("not an empty directory"), std::string::npos) << again.err;
}

TEST_F(CliTest, TheBuildsSchemaCheckNamesTheFileAndLine) {
  const fs::path bad = fs::path(STRATA_SOURCE_DIR) / "tests/sdk_fixtures/schemas/fixture.bad_schema.json";
  const fs::path err = dir_ / "check.txt";
  auto check = [&](const fs::path& file) {
    const std::string cmd = std::string(STRATA_MANIFEST_TOOL) + " --check-schemas " +
                            file.string() + " 2> " + err.string();
    const int status = std::system(cmd.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  };
  EXPECT_EQ(check(bad), 1);
  // The trailing comma after the default on line 6.
  EXPECT_EQ(readFile(err).rfind(bad.string() + ":6:", 0), 0u) << readFile(err);
  EXPECT_NE(readFile(err).find("is not JSON"), std::string::npos) << readFile(err);
  // A default that breaks its own schema is caught too.
  const auto wrong_default = write("wrong_default.json", R"({"type": "object", "properties": {
    "n": {"type": "integer", "minimum": 1, "default": 0}}})");
  EXPECT_EQ(check(wrong_default), 1);
  EXPECT_NE(readFile(err).find("the default of 'n' violates the schema"), std::string::npos)
      << readFile(err);
  EXPECT_EQ(check(fs::path(STRATA_SOURCE_DIR) / "tests/plugins/schemas/test.window.json"), 0)
      << readFile(err);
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

// A finish() that never returns: past --finish-timeout the stage is abandoned (named, exit 1),
// the stage downstream of it still finishes with everything it received, marked partial, and
// the metrics say which stage did not finish. With 1 and 2 threads.
TEST_F(CliTest, AFinishThatNeverReturnsIsAbandonedAtTheTimeoutAndTheRestFinish) {
  const auto p = write("hang.yaml", R"(pipeline: hang
stages:
  - id: src
    type: test.source
    params: {count: 20, period_ms: 10}
  - id: scale
    type: test.scale
    in: {odom: src.odom}
    params: {factor: 2, hang_in_finish: true}
  - id: sink
    type: test.sink
    in: {odom: scale.odom}
    params: {path: chain.txt}
)");
  for (const char* threads : {"1", "2"}) {
    fs::remove(dir_ / "chain.txt");
    const auto r = strata({"run", p.string(), "--threads", threads, "--finish-timeout", "1",
                           "--metrics", "m.json", "-q"});
    EXPECT_EQ(r.exit_code, 1) << r.err;
    EXPECT_LT(r.wall_seconds, 6.0) << "the timeout is 1 s";
    EXPECT_NE(r.err.find("strata: error: stage 'scale' (test.scale) failed in finish: did not "
                         "return within 1.0 s"),
              std::string::npos)
        << r.err;
    EXPECT_NE(r.err.find("strata: left running: stage 'scale' (test.scale) in finish() for"),
              std::string::npos)
        << r.err;
    const auto got = readFile(dir_ / "chain.txt");
    ASSERT_EQ(got.rfind("# partial\n", 0), 0u) << got.substr(0, 100);
    EXPECT_EQ(std::count(got.begin(), got.end(), '\n'), 21) << "the marker and all 20";
    const auto m = nlohmann::json::parse(readFile(dir_ / "m.json"));
    EXPECT_EQ(m["exit_code"], 1);
    EXPECT_EQ(m["partial"], true);
    EXPECT_EQ(m["unfinished"], nlohmann::json::array({"scale"}));
    ASSERT_EQ(m["abandoned_calls"].size(), 1u);
  }
}

// The first Ctrl-C stops the sources and lets every stage finish; one stage hangs in finish(),
// and a second Ctrl-C abandons it: exit 130 at once, the stage named, the sink that finished
// before it wrote its file marked partial, the one after it (downstream) wrote nothing.
TEST_F(CliTest, ASecondCtrlCAbandonsTheStageStillFinishingAndExits130) {
  const auto p = write("twice.yaml", R"(pipeline: twice
stages:
  - id: src
    type: test.source
    params: {count: 100000, period_ms: 1}
  - id: slow
    type: test.scale
    in: {odom: src.odom}
    params: {sleep_us: 200}
  - id: before
    type: test.sink
    in: {odom: slow.odom}
    params: {path: before.txt}
  - id: hang
    type: test.scale
    in: {odom: slow.odom}
    params: {hang_in_finish: true}
  - id: after
    type: test.sink
    in: {odom: hang.odom}
    params: {path: after.txt}
)");
  const auto r = strataInterrupted({"run", p.string(), "--metrics", "m.json", "-q"}, {1000, 2500});
  EXPECT_EQ(r.exit_code, 130) << r.err;
  EXPECT_LT(r.wall_seconds, 3.5) << "a second Ctrl-C at 2.5 s ends the run at once";
  EXPECT_NE(r.err.find("strata: interrupted twice: the run was abandoned; not finished: hang, "
                       "after"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("strata: left running: stage 'hang' (test.scale) in finish() for"),
            std::string::npos)
      << r.err;
  const auto before = readFile(dir_ / "before.txt");
  ASSERT_EQ(before.rfind("# partial\n", 0), 0u) << before.substr(0, 100);
  EXPECT_GT(std::count(before.begin(), before.end(), '\n'), 10);
  EXPECT_FALSE(fs::exists(dir_ / "after.txt"));
  const auto m = nlohmann::json::parse(readFile(dir_ / "m.json"));
  EXPECT_EQ(m["exit_code"], 130);
  EXPECT_EQ(m["partial"], true);
  EXPECT_EQ(m["unfinished"], nlohmann::json::array({"hang", "after"}));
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
  // MIT CSAIL has no ODOM lines: odom_from_laser's default, auto, takes the odometry of its
  // FLASER lines (one per scan); false plays none.
  EXPECT_EQ(j["played"]["odom"]["messages"], 1988);
  EXPECT_NEAR(j["played"]["scan"]["duration"].get<double>(), 424.0, 0.5);
  const auto without_odom = strata({"info", STRATA_DATA_DIR "/mit-csail/mit-csail.clf", "--json",
                                    "--set", "odom_from_laser=false"});
  ASSERT_EQ(without_odom.exit_code, 0) << without_odom.err;
  EXPECT_EQ(nlohmann::json::parse(without_odom.out)["played"]["odom"]["messages"], 0);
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

// A third party's driver works with `strata info` as the built-in ones do: its spec's file
// probe, read from the plugin's manifest, recognises its files by content (a line prefix, or
// magic bytes that are not UTF-8) before any name, and the file reaches the param it names.
TEST_F(CliTest, InfoPlaysAThirdPartyDriversFilesChosenByItsProbe) {
  const std::string lines = "# a test log\nTESTLOG 0.5 1\nTESTLOG 1.0 2\nTESTLOG 1.5 4\n";
  for (const auto& [name, text] : std::vector<std::pair<std::string, std::string>>{
           {"run.testlog", "not a line the driver plays\n"},  // by name alone: 0 messages
           {"no_extension", lines},
           {"looks_like_carmen.clf", lines},  // content beats driver.carmen's ".clf"
           {"binary_magic", "\x89TLG\n" + lines}}) {
    const auto r = strata({"info", write(name, text).string(), "--json"});
    ASSERT_EQ(r.exit_code, 0) << name << ": " << r.err;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["driver"], "test.lines") << name;
    const int expected = name == "run.testlog" ? 0 : 3;
    EXPECT_EQ(j["played"]["pose"]["messages"], expected) << name;
    if (expected == 3) {
      EXPECT_NEAR(j["played"]["pose"]["distance_m"].get<double>(), 3.0, 1e-9) << name;
      EXPECT_NEAR(j["played"]["pose"]["duration"].get<double>(), 1.0, 1e-9) << name;
    }
  }
}

TEST_F(CliTest, InfoOnAFileNoDriverRecognisesListsWhatEachReads) {
  const auto r = strata({"info", write("notes.txt", "hello\n").string()});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("notes.txt: no loaded driver recognises this file"), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("test.lines: files starting \".TLG\"; text lines starting TESTLOG; "
                       "files named *.testlog"),
            std::string::npos)
      << r.err;
  if (STRATA_HAVE_PLUGINS) {
    EXPECT_NE(r.err.find("driver.rosbag: files starting \"#ROSBAG V\""), std::string::npos)
        << r.err;
  }
  // --driver still names one outright.
  const auto forced = strata({"info", (dir_ / "notes.txt").string(), "--driver", "test.lines",
                              "--json"});
  ASSERT_EQ(forced.exit_code, 0) << forced.err;
  EXPECT_EQ(nlohmann::json::parse(forced.out)["played"]["pose"]["messages"], 0);
}

TEST_F(CliTest, InfoOnAFolderTwoDriversReadAsksForDriver) {
  if (!STRATA_HAVE_PLUGINS) GTEST_SKIP() << "built without plugins";
  write("both/scan.clf", "ODOM 0 0 0 0 0 0 1.0 host 1.0\n");
  write("both/times.txt", "0.0\n");
  const auto r = strata({"info", (dir_ / "both").string()});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("more than one driver recognises it (driver.dataset, "
                       "driver.stereo_sequence); name one with --driver"),
            std::string::npos)
      << r.err;
}

// Issues #5 and #13 on the simulated paper room, end to end as a user runs it:
// render the default scene, map it with each front end (a one-word --set swap)
// and loop closure behind it, score the final trajectory, the front end alone
// and the raw odometry against the simulator's true trajectory. Issue #13: ATE
// RMSE at most 1 cm with loop closure.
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
                             "log.path=" + room, "--set", "slam.type=" + matcher, "--set",
                             "eval_slam.ground_truth=" + room + "/trajectory.txt", "--set",
                             "eval_frontend.ground_truth=" + room + "/trajectory.txt", "--out",
                             out, "-q", "--metrics", out + "/metrics.json"});
    ASSERT_EQ(run.exit_code, 0) << matcher << ": " << run.err;
    const double slam = ate(out + "/slam.tum");
    // The pipeline scores itself too (eval.trajectory, issue 14): the same figure, in the
    // run's metrics JSON.
    const auto metrics = nlohmann::json::parse(readFile(out + "/metrics.json"));
    EXPECT_NEAR(metrics["metrics"]["eval_slam.ate_rmse"].get<double>(), slam, 1e-5) << matcher;
    EXPECT_EQ(metrics["exit_code"].get<int>(), 0);
    EXPECT_GT(metrics["busy_seconds"]["slam"].get<double>(), 0.0);
    EXPECT_GT(metrics["counters"]["graph.scans"].get<double>(), 900.0);
    const double frontend = ate(out + "/frontend.tum");
    odometry = ate(out + "/odometry.tum");
    EXPECT_LE(slam, 0.01) << matcher << " with loop closure";
    EXPECT_LE(frontend, 0.03) << matcher << " alone";
    EXPECT_GE(odometry, 3.0 * slam) << matcher << ": raw odometry must be at least 3x worse";
  }
  EXPECT_GT(odometry, 0.0);
}

// Issue 15: `strata calibrate` on simulated captures of the triangle board
// (scenes/calib_board.yaml: the paper room's 0.5 deg laser and stereo camera), from a guess 10 cm
// and 10 deg off. The issue's bounds: 10 poses within 1 cm and 0.3 deg, 20 poses within 5 mm and
// 0.2 deg (position: the distance between the estimated and true camera positions; rotation: the
// angle of R_est R_true^T). tools/calib_accuracy.py gives the same over 20 seeds.

// laser_to_camera of a calibration.yaml.
Eigen::Isometry3d extrinsicsOf(const std::string& file) {
  const std::string text = readFile(file);
  const auto at = text.find("laser_to_camera:");
  EXPECT_NE(at, std::string::npos) << file;
  Eigen::Matrix3d r;
  double t[3] = {0, 0, 0};
  const int got = std::sscanf(
      text.c_str() + text.find("rotation: [", at),
      "rotation: [%lf, %lf, %lf, %lf, %lf, %lf, %lf, %lf, %lf] translation: [%lf, %lf, %lf]",
      &r(0, 0), &r(0, 1), &r(0, 2), &r(1, 0), &r(1, 1), &r(1, 2), &r(2, 0), &r(2, 1), &r(2, 2),
      &t[0], &t[1], &t[2]);
  EXPECT_EQ(got, 12) << text;
  Eigen::Isometry3d e = Eigen::Isometry3d::Identity();
  e.linear() = r;
  e.translation() = Eigen::Vector3d(t[0], t[1], t[2]);
  return e;
}

struct CalibrationError {
  double position = 0;                                  // m
  double angle = 0;                                     // deg
  Eigen::Vector3d dpos = Eigen::Vector3d::Zero();       // m, laser frame
  Eigen::Vector3d drot = Eigen::Vector3d::Zero();       // deg, R_est = Exp(drot) R_true
};

CalibrationError calibrationError(const std::string& estimate, const std::string& truth) {
  const Eigen::Isometry3d e = extrinsicsOf(estimate), t = extrinsicsOf(truth);
  CalibrationError c;
  c.dpos = e.translation() - t.translation();
  c.position = c.dpos.norm();
  const Eigen::AngleAxisd aa(e.linear() * t.linear().transpose());
  c.drot = aa.axis() * aa.angle() * 180.0 / M_PI;
  c.angle = std::abs(aa.angle()) * 180.0 / M_PI;
  return c;
}

TEST_F(CliTest, CalibrateRecoversTheSimulatedMountFromTenAndTwentyBoardPoses) {
  if (!STRATA_HAVE_PLUGINS) GTEST_SKIP() << "built without plugins";
  struct Case {
    int poses;
    double metres, degrees;
  };
  for (const Case c : {Case{20, 0.005, 0.2}, Case{10, 0.01, 0.3}}) {
    SCOPED_TRACE(std::to_string(c.poses) + " poses");
    const std::string capture = (dir_ / ("capture" + std::to_string(c.poses))).string();
    const auto sim = strata({"sim", STRATA_SOURCE_DIR "/scenes/calib_board.yaml", capture, "--set",
                             "calibration.poses.count=" + std::to_string(c.poses)});
    ASSERT_EQ(sim.exit_code, 0) << sim.err;
    const fs::path result = dir_ / ("result" + std::to_string(c.poses));
    const std::string out = (result / "calibration.yaml").string();
    const auto r =
        strata({"calibrate", capture, "--init", "0.1,0.1,0.33,10,-10,10", "--out", out});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const CalibrationError err = calibrationError(out, capture + "/calibration.yaml");
    EXPECT_LE(err.position, c.metres) << err.dpos.transpose();
    EXPECT_LE(err.angle, c.degrees) << err.drot.transpose();
    const auto report = nlohmann::json::parse(readFile(result / "calibration_report.json"));
    EXPECT_EQ(report["status"], "ok");
    EXPECT_EQ(report["used_poses"].get<int>(), c.poses);
    EXPECT_EQ(report["stereo_poses"].get<int>(), c.poses);
    std::size_t pictures = 0;
    for (const auto& e : fs::directory_iterator(result / "calibration_poses")) {
      pictures += e.path().extension() == ".png";
    }
    EXPECT_EQ(pictures, static_cast<std::size_t>(c.poses));
  }
  // The paper's eq. (7) alone (the left image only): also a usable answer, but a worse one.
  const std::string capture = (dir_ / "capture20").string();
  const fs::path result = dir_ / "left_only";
  const auto r = strata({"calibrate", capture, "--init", "0.1,0.1,0.33,10,-10,10", "--out",
                         (result / "calibration.yaml").string(), "--set",
                         "calibrate.use_right_image=false"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto report = nlohmann::json::parse(readFile(result / "calibration_report.json"));
  EXPECT_EQ(report["stereo_poses"].get<int>(), 0);
  const CalibrationError left =
      calibrationError((result / "calibration.yaml").string(), capture + "/calibration.yaml");
  const CalibrationError both = calibrationError((dir_ / "result20" / "calibration.yaml").string(),
                                                 capture + "/calibration.yaml");
  EXPECT_GT(left.position, both.position);
  EXPECT_LT(left.position, 0.02);
}

// The reported standard deviations against the error actually measured: over 20 seeds of the
// 20-pose capture, per component (x, y, z, roll, pitch, yaw), the RMS error lies within a factor
// of 2 of the mean reported standard deviation.
TEST_F(CliTest, CalibrateStandardDeviationsMatchTheErrorOverTwentySeeds) {
  if (!STRATA_HAVE_PLUGINS) GTEST_SKIP() << "built without plugins";
  constexpr int kSeeds = 20;
  Eigen::Matrix<double, 6, 1> err2 = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 1> sigma = Eigen::Matrix<double, 6, 1>::Zero();
  for (int seed = 1; seed <= kSeeds; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const std::string capture = (dir_ / ("seed" + std::to_string(seed))).string();
    ASSERT_EQ(strata({"sim", STRATA_SOURCE_DIR "/scenes/calib_board.yaml", capture, "--set",
                      "seed=" + std::to_string(seed)})
                  .exit_code,
              0);
    const fs::path result = dir_ / ("seed" + std::to_string(seed) + "_result");
    const auto r = strata({"calibrate", capture, "--init", "0.1,0.1,0.33,10,-10,10", "--out",
                           (result / "calibration.yaml").string(), "--set",
                           "calibrate.pictures=''"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const CalibrationError e =
        calibrationError((result / "calibration.yaml").string(), capture + "/calibration.yaml");
    const auto report = nlohmann::json::parse(readFile(result / "calibration_report.json"));
    for (int i = 0; i < 3; ++i) {
      err2(i) += e.dpos(i) * e.dpos(i);
      err2(3 + i) += e.drot(i) * e.drot(i);
      sigma(i) += report["position_sigma_m"][i].get<double>();
      sigma(3 + i) += report["rotation_sigma_deg"][i].get<double>();
    }
  }
  const char* names[6] = {"x", "y", "z", "roll", "pitch", "yaw"};
  for (int i = 0; i < 6; ++i) {
    const double ratio = std::sqrt(err2(i) / kSeeds) / (sigma(i) / kSeeds);
    EXPECT_GE(ratio, 0.5) << names[i];
    EXPECT_LE(ratio, 2.0) << names[i];
  }
}

// Bad captures are located errors, exit 2: a missing image, a scan line of the wrong size, an
// unreadable calibration.yaml, an --init that is not six numbers, too few board poses.
TEST_F(CliTest, CalibrateRefusesBadCapturesWithTheirPlace) {
  if (!STRATA_HAVE_PLUGINS) GTEST_SKIP() << "built without plugins";
  const fs::path capture = dir_ / "capture";
  ASSERT_EQ(strata({"sim", STRATA_SOURCE_DIR "/scenes/calib_board.yaml", capture.string(), "--set",
                    "calibration.poses.count=4"})
                .exit_code,
            0);
  auto broken = [&](const std::string& name, const std::function<void(const fs::path&)>& edit) {
    const fs::path copy = dir_ / name;
    fs::copy(capture, copy, fs::copy_options::recursive);
    edit(copy);
    return strata({"calibrate", copy.string(), "--out", (dir_ / (name + ".yaml")).string()});
  };
  const auto no_image = broken("no_image", [](const fs::path& c) {
    fs::remove(c / "stereo" / "000002_left.png");
  });
  EXPECT_EQ(no_image.exit_code, 2) << no_image.err;
  EXPECT_NE(no_image.err.find("000002_left.png"), std::string::npos) << no_image.err;
  EXPECT_NE(no_image.err.find("times.txt:3"), std::string::npos) << no_image.err;

  const auto short_scan = broken("short_scan", [](const fs::path& c) {
    std::string text = readFile(c / "scan.clf");
    const auto at = text.find("\nROBOTLASER1") + 1;  // the first scan line, not the header's
    const auto end = text.find('\n', at);
    std::string line = text.substr(at, end - at);
    line.resize(line.size() / 2);  // half its readings gone
    text.replace(at, end - at, line);
    std::ofstream(c / "scan.clf", std::ios::binary) << text;
  });
  EXPECT_EQ(short_scan.exit_code, 2) << short_scan.err;
  EXPECT_NE(short_scan.err.find("scan.clf:"), std::string::npos) << short_scan.err;
  EXPECT_NE(short_scan.err.find("ROBOTLASER1"), std::string::npos) << short_scan.err;

  const auto bad_calibration = broken("bad_calibration", [](const fs::path& c) {
    std::string text = readFile(c / "calibration.yaml");
    const auto at = text.find("fx:");
    text.replace(at, text.find('\n', at) - at, "fx: abc");
    std::ofstream(c / "calibration.yaml", std::ios::binary) << text;
  });
  EXPECT_EQ(bad_calibration.exit_code, 2) << bad_calibration.err;
  EXPECT_NE(bad_calibration.err.find("calibration.yaml:"), std::string::npos) << bad_calibration.err;
  EXPECT_NE(bad_calibration.err.find("camera.fx"), std::string::npos) << bad_calibration.err;

  const auto bad_init = strata({"calibrate", capture.string(), "--init", "0,0,0.2,0,0"});
  EXPECT_EQ(bad_init.exit_code, 2) << bad_init.err;
  EXPECT_NE(bad_init.err.find("--init '0,0,0.2,0,0'"), std::string::npos) << bad_init.err;

  // Two poses: refused, saying why; no calibration written.
  const fs::path two = dir_ / "two";
  ASSERT_EQ(strata({"sim", STRATA_SOURCE_DIR "/scenes/calib_board.yaml", two.string(), "--set",
                    "calibration.poses.count=2"})
                .exit_code,
            0);
  const auto few = strata({"calibrate", two.string(), "--out", (dir_ / "few.yaml").string()});
  EXPECT_EQ(few.exit_code, 2) << few.err;
  EXPECT_NE(few.err.find("calibration refused"), std::string::npos) << few.err;
  EXPECT_NE(few.err.find("3 usable board poses"), std::string::npos) << few.err;
  EXPECT_FALSE(fs::exists(dir_ / "few.yaml"));

  // Ten poses at one distance and angle: not observable (with the stereo term too), refused.
  const fs::path same = dir_ / "same";
  std::string poses = "calibration.poses=[";
  for (int i = 0; i < 10; ++i) poses += std::string(i ? ", " : "") + "{distance: 2.0}";
  ASSERT_EQ(strata({"sim", STRATA_SOURCE_DIR "/scenes/calib_board.yaml", same.string(), "--set",
                    poses + "]"})
                .exit_code,
            0);
  const auto alike = strata({"calibrate", same.string(), "--out", (dir_ / "same.yaml").string()});
  EXPECT_EQ(alike.exit_code, 2) << alike.err;
  EXPECT_NE(alike.err.find("10 poses at one distance and angle"), std::string::npos) << alike.err;
  EXPECT_FALSE(fs::exists(dir_ / "same.yaml"));
}

}  // namespace
