// strata::testing::StageRunner: the stage's own schema applied (refusals, defaults, the
// cross-param check), ports as declared, outputs, counters and warnings kept, sources driven,
// finish() once and never after a throw.
#include "strata/testing.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <fstream>

#include "strata/messages.h"

namespace {

using strata::Input;
using strata::InputError;
using strata::StageContext;
using strata::StageSpec;
using strata::msg::Odometry;
using strata::msg::Pose2D;
using strata::testing::StageRunner;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

constexpr const char* kGainSchema = R"({
  "type": "object", "additionalProperties": false,
  "properties": {
    "gain": {"type": "number", "minimum": 0, "default": 2},
    "max": {"type": "number", "default": 10},
    "min": {"type": "number", "default": 0},
    "path": {"type": "string", "default": "seen.txt"}
  }
})";

// Scales x by gain; counts clipped poses and warns about them; writes how many it saw.
class Gain : public strata::Stage {
 public:
  static StageSpec spec() {
    StageSpec s;
    s.type = "test.gain";
    s.inputs = {{"odom", Odometry::kTypeName, true, ""}, {"extra", Pose2D::kTypeName, false, ""}};
    s.outputs = {{"odom", Odometry::kTypeName, true, ""}, {"debug", Pose2D::kTypeName, true, ""}};
    s.params_schema = kGainSchema;
    s.check_params = [](const nlohmann::json& p) {
      StageSpec::ParamProblems out;
      if (p.at("min").get<double>() >= p.at("max").get<double>()) {
        out.emplace_back("max", "must be above min");
      }
      return out;
    };
    return s;
  }
  void configure(StageContext& ctx) override {
    ctx_ = &ctx;
    gain_ = ctx.params().get<double>("gain");
    max_ = ctx.params().get<double>("max");
    path_ = ctx.outputPath(ctx.params().get<std::string>("path"));
    in_ = ctx.input<Odometry>("odom");
    extra_connected_ = ctx.input<Pose2D>("extra").connected();
    out_ = ctx.output<Odometry>("odom");
    debug_ = ctx.output<Pose2D>("debug");
  }
  void process(const Input& input) override {
    const auto m = input.get(in_);
    if (!m) return;
    if (m->pose.x < 0) throw strata::RuntimeError("negative x");
    auto scaled = std::make_shared<Odometry>(*m);
    scaled->pose.x *= gain_;
    if (scaled->pose.x > max_) {
      scaled->pose.x = max_;
      ctx_->counter("clipped").add();
      ctx_->log().warn("clipped a pose at {}", max_);
    }
    ++seen_;
    out_.emit(scaled);
    if (debug_.connected()) debug_.emit(std::make_shared<Pose2D>());
  }
  void finish() override {
    std::ofstream(path_) << seen_ << (ctx_->partial() ? " partial" : "") << "\n";
  }
  bool extraConnected() const { return extra_connected_; }

 private:
  StageContext* ctx_ = nullptr;
  double gain_ = 0, max_ = 0;
  std::filesystem::path path_;
  int seen_ = 0;
  bool extra_connected_ = false;
  strata::InputPort<Odometry> in_;
  strata::OutputPort<Odometry> out_;
  strata::OutputPort<Pose2D> debug_;
};

std::shared_ptr<Odometry> odom(double x) {
  auto m = std::make_shared<Odometry>();
  m->pose.x = x;
  return m;
}

TEST(StageRunner, AppliesTheSchemaDefaultsAndKeepsOutputsCountersAndWarnings) {
  auto runner = StageRunner::of<Gain>({{"max", 7}});
  EXPECT_EQ(runner.params()["gain"], 2);  // the schema's default
  EXPECT_EQ(runner.params()["max"], 7);
  runner.push("odom", odom(1.0));
  runner.push("odom", odom(5.0));
  const auto out = runner.outputs<Odometry>("odom");
  ASSERT_EQ(out.size(), 2u);
  EXPECT_DOUBLE_EQ(out[0]->pose.x, 2.0);
  EXPECT_DOUBLE_EQ(out[1]->pose.x, 7.0);
  EXPECT_EQ(runner.count("debug"), 2u);
  EXPECT_EQ(runner.counter("clipped"), 1);
  EXPECT_EQ(runner.counter("never_named"), 0);
  EXPECT_THAT(runner.counterNames(), ElementsAre("clipped"));
  EXPECT_THAT(runner.warnings(), ElementsAre("[warning] clipped a pose at 7"));
  EXPECT_TRUE(runner.as<Gain>().extraConnected());
  runner.finish();
  std::ifstream seen(runner.outDir() / "seen.txt");
  std::string text;
  std::getline(seen, text);
  EXPECT_EQ(text, "2");
  EXPECT_THROW(runner.finish(), std::logic_error);  // once
}

TEST(StageRunner, RefusesWhatValidateRefuses) {
  try {
    StageRunner::of<Gain>({{"gain", -1}});
    FAIL() << "a value below the schema's minimum was accepted";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("test.gain.gain"));
  }
  EXPECT_THROW(StageRunner::of<Gain>({{"gian", 1}}), InputError);  // unknown key
  try {
    StageRunner::of<Gain>({{"min", 5}, {"max", 1}});
    FAIL() << "the cross-param check did not run";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("test.gain.max: must be above min"));
  }
}

TEST(StageRunner, PortsAreCheckedAndUnconnectedOnesAreSkippable) {
  StageRunner::Options options;
  options.unconnected = {"debug", "extra"};
  options.partial = true;
  auto runner = StageRunner::of<Gain>({}, options);
  EXPECT_FALSE(runner.as<Gain>().extraConnected());
  runner.push("odom", odom(1.0));
  EXPECT_EQ(runner.count("debug"), 0u);  // the stage saw that nobody reads it
  EXPECT_THROW(runner.push("nope", odom(1.0)), std::logic_error);
  EXPECT_THROW(runner.push("extra", odom(1.0)), std::logic_error);  // Pose2D, not Odometry
  EXPECT_THROW(runner.outputs<Pose2D>("odom"), std::logic_error);
  runner.finish();
  std::ifstream seen(runner.outDir() / "seen.txt");
  std::string text;
  std::getline(seen, text);
  EXPECT_EQ(text, "1 partial");
}

// An Odometry whose type name says Pose2D, emitted on an Odometry port: refused at the emit,
// as the runtime refuses it (executor.cpp), so that a plugin's own tests see it first.
struct Impostor : Odometry {
  const char* typeName() const noexcept override { return "Pose2D"; }
};
class EmitsImpostor : public strata::Stage {
 public:
  static StageSpec spec() {
    StageSpec s;
    s.type = "t.impostor";
    s.inputs = {{"odom", Odometry::kTypeName, true, ""}};
    s.outputs = {{"odom", Odometry::kTypeName, true, ""}};
    return s;
  }
  void configure(StageContext& ctx) override {
    in_ = ctx.input<Odometry>("odom");
    out_ = ctx.output<Odometry>("odom");
  }
  void process(const Input& input) override {
    if (input.get(in_)) out_.emit(std::make_shared<Impostor>());
  }

 private:
  strata::InputPort<Odometry> in_;
  strata::OutputPort<Odometry> out_;
};

TEST(StageRunner, AMessageOfTheWrongTypeOnAPortIsRefusedAtTheEmit) {
  auto runner = StageRunner::of<EmitsImpostor>();
  try {
    runner.push("odom", odom(1.0));
    FAIL() << "accepted";
  } catch (const std::logic_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("emitted a Pose2D on output port 'odom', declared Odometry"));
  }
  EXPECT_EQ(runner.count("odom"), 0u);
}

TEST(StageRunner, AStageThatThrewIsNotCalledAgainAndItsDirectoryIsRemoved) {
  std::filesystem::path dir;
  {
    auto runner = StageRunner::of<Gain>();
    dir = runner.outDir();
    EXPECT_TRUE(std::filesystem::is_directory(dir));
    EXPECT_THROW(runner.push("odom", odom(-1.0)), strata::RuntimeError);
    EXPECT_THROW(runner.push("odom", odom(1.0)), std::logic_error);
    EXPECT_THROW(runner.finish(), std::logic_error);
  }
  EXPECT_FALSE(std::filesystem::exists(dir));
}

class Counting : public strata::Source {
 public:
  static StageSpec spec() {
    StageSpec s;
    s.type = "test.counting";
    s.outputs = {{"pose", Pose2D::kTypeName, true, ""}};
    s.params_schema = R"({"type": "object", "additionalProperties": false,
      "properties": {"count": {"type": "integer", "minimum": 0, "default": 3}}})";
    return s;
  }
  void configure(StageContext& ctx) override {
    left_ = ctx.params().get<int>("count");
    out_ = ctx.output<Pose2D>("pose");
  }
  bool produce() override {
    if (left_ == 0) return false;
    --left_;
    out_.emit(std::make_shared<Pose2D>());
    return true;
  }

 private:
  int left_ = 0;
  strata::OutputPort<Pose2D> out_;
};

TEST(StageRunner, DrivesASource) {
  auto runner = StageRunner::of<Counting>();
  EXPECT_EQ(runner.produceAll(), 4u);  // three messages, then false
  EXPECT_EQ(runner.count("pose"), 3u);
  EXPECT_THROW(StageRunner::of<Gain>().produce(), std::logic_error);  // not a Source
}

}  // namespace
