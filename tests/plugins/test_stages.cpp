// Stage types for the framework's own tests (plugin "test"). Built only with
// the tests, into a directory outside the default search path.
//
// They are deliberately simple and deterministic so that tests can predict
// every output line, and each has a knob to make it fail or slow on demand:
//   test.source              Odometry source; x = i, y = ((i * 7919) % 101) / 10
//   test.scale               x, y -> x * factor + offset, y * factor + offset
//   test.swap_xy             x, y -> y * factor + offset, x * factor + offset (an
//                            alternative to test.scale with its params, for type swaps)
//   test.merge               re-emits inputs a and b, child_frame_id "a" / "b"
//   test.sink                writes what it received to a text file in finish()
//   test.pose_source         Pose2D source
//   test.throwing_configure  configure() throws InputError
//   test.throwing_constructor its constructor throws an int (not a std::exception)
//   test.window              a sink with a cross-param check (check_params: lo below hi),
//                            whose hook can be made to abort
//   test.lines               a third-party driver: plays 'TESTLOG <seconds> <x>' lines as
//                            Pose2D, with a file probe (strata info recognises its files)
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "strata/messages.h"
#include "strata/plugin.h"
#include "strata_test_plugins_schemas.h"

namespace strata_test {

using strata::Input;
using strata::InputPort;
using strata::OutputPort;
using strata::StageContext;
using strata::StageSpec;
using strata::msg::Odometry;
using strata::msg::Pose2D;

constexpr strata::Time kNanosPerMilli = 1'000'000;

class SourceStage : public strata::Source {
 public:
  static StageSpec spec() {
    StageSpec s;
    s.type = "test.source";
    s.summary = "Emits `count` Odometry messages, one per produce()";
    s.outputs = {{"odom", Odometry::kTypeName, true, "x = i, y = ((i * 7919) % 101) / 10"}};
    s.params_schema = strata_schemas::test_source;
    return s;
  }
  void configure(StageContext& ctx) override {
    const auto& p = ctx.params();
    count_ = p.get<std::int64_t>("count");
    period_ms_ = p.get<std::int64_t>("period_ms");
    start_ms_ = p.get<std::int64_t>("start_ms");
    frame_id_ = p.get<std::string>("frame_id");
    fail_at_ = p.get<std::int64_t>("fail_at");
    out_ = ctx.output<Odometry>("odom");
  }
  bool produce() override {
    if (i_ >= count_) return false;
    if (i_ == fail_at_) {
      throw strata::RuntimeError("injected failure at message " + std::to_string(i_));
    }
    auto m = std::make_shared<Odometry>();
    m->header.stamp = (start_ms_ + i_ * period_ms_) * kNanosPerMilli;
    m->header.frame_id = frame_id_;
    m->child_frame_id = "base_link";
    m->pose.x = static_cast<double>(i_);
    m->pose.y = static_cast<double>((i_ * 7919) % 101) / 10.0;
    m->pose.theta = 0.0;
    out_.emit(std::move(m));
    ++i_;
    return i_ < count_;
  }
  double progress() const override {
    return count_ > 0 ? static_cast<double>(i_) / static_cast<double>(count_) : 1.0;
  }

 private:
  std::int64_t count_ = 0, period_ms_ = 0, start_ms_ = 0, fail_at_ = -1, i_ = 0;
  std::string frame_id_;
  OutputPort<Odometry> out_;
};

// An Odometry whose own type name says otherwise: what a plugin built against other headers, or
// a cast, would hand the runtime (test.scale's impostor_at).
struct ImpostorOdometry : Odometry {
  const char* typeName() const noexcept override { return "Pose2D"; }
};

class ScaleStage : public strata::Stage {
 public:
  static StageSpec spec() {
    StageSpec s;
    s.type = "test.scale";
    s.summary = "Scales and offsets the x and y of Odometry messages";
    s.inputs = {{"odom", Odometry::kTypeName, true, "poses to transform"}};
    s.outputs = {{"odom", Odometry::kTypeName, true, "x * factor + offset, y * factor + offset"}};
    s.params_schema = strata_schemas::test_scale;
    return s;
  }
  void configure(StageContext& ctx) override {
    const auto& p = ctx.params();
    factor_ = p.get<double>("factor");
    offset_ = p.get<double>("offset");
    sleep_us_ = p.get<std::int64_t>("sleep_us");
    fail_at_ = p.get<std::int64_t>("fail_at");
    impostor_at_ = p.get<std::int64_t>("impostor_at");
    fail_in_finish_ = p.get<bool>("fail_in_finish");
    hang_in_finish_ = p.get<bool>("hang_in_finish");
    in_ = ctx.input<Odometry>("odom");
    out_ = ctx.output<Odometry>("odom");
  }
  void process(const Input& input) override {
    const auto m = input.get(in_);
    if (!m) return;
    if (processed_ == impostor_at_) {
      ++processed_;
      out_.emit(std::make_shared<ImpostorOdometry>());
      return;
    }
    if (processed_++ == fail_at_) {
      throw strata::RuntimeError("injected failure at message " + std::to_string(fail_at_));
    }
    if (sleep_us_ > 0) std::this_thread::sleep_for(std::chrono::microseconds(sleep_us_));
    auto out = std::make_shared<Odometry>(*m);
    out->pose.x = m->pose.x * factor_ + offset_;
    out->pose.y = m->pose.y * factor_ + offset_;
    out_.emit(std::move(out));
  }
  void finish() override {
    if (fail_in_finish_) throw strata::RuntimeError("injected failure in finish()");
    while (hang_in_finish_) std::this_thread::sleep_for(std::chrono::seconds(1));
  }

 private:
  double factor_ = 1.0, offset_ = 0.0;
  bool fail_in_finish_ = false;
  bool hang_in_finish_ = false;
  std::int64_t sleep_us_ = 0, fail_at_ = -1, impostor_at_ = -1, processed_ = 0;
  InputPort<Odometry> in_;
  OutputPort<Odometry> out_;
};

class MergeStage : public strata::Stage {
 public:
  static StageSpec spec() {
    StageSpec s;
    s.type = "test.merge";
    s.summary = "Re-emits inputs a and b, marking child_frame_id with the input name";
    s.inputs = {{"a", Odometry::kTypeName, true, "first stream"},
                {"b", Odometry::kTypeName, false, "second stream (optional)"}};
    s.outputs = {{"odom", Odometry::kTypeName, true, "both streams in arrival order"}};
    s.params_schema = strata_schemas::test_merge;
    return s;
  }
  void configure(StageContext& ctx) override {
    a_ = ctx.input<Odometry>("a");
    b_ = ctx.input<Odometry>("b");
    out_ = ctx.output<Odometry>("odom");
    from_b_ = &ctx.counter("from_b");
  }
  void process(const Input& input) override {
    if (const auto m = input.get(a_)) {
      emitAs(*m, "a");
    } else if (const auto m = input.get(b_)) {
      from_b_->add();
      emitAs(*m, "b");
    }
  }

 private:
  void emitAs(const Odometry& m, const char* name) {
    auto out = std::make_shared<Odometry>(m);
    out->child_frame_id = name;
    out_.emit(std::move(out));
  }
  InputPort<Odometry> a_, b_;
  OutputPort<Odometry> out_;
  strata::Counter* from_b_ = nullptr;
};

class SinkStage : public strata::Stage {
 public:
  static StageSpec spec() {
    StageSpec s;
    s.type = "test.sink";
    s.summary = "Writes each received Odometry as a line of text, in finish()";
    s.inputs = {{"odom", Odometry::kTypeName, true, "messages to record"}};
    s.params_schema = strata_schemas::test_sink;
    return s;
  }
  void configure(StageContext& ctx) override {
    ctx_ = &ctx;
    path_ = ctx.outputPath(ctx.params().get<std::string>("path"));
    in_ = ctx.input<Odometry>("odom");
  }
  void process(const Input& input) override {
    const auto m = input.get(in_);
    if (!m) return;
    char line[256];
    std::snprintf(line, sizeof line, "%lld %s %.6f %.6f %.6f\n",
                  static_cast<long long>(m->header.stamp), m->child_frame_id.c_str(), m->pose.x,
                  m->pose.y, m->pose.theta);
    lines_ += line;
  }
  void finish() override {
    namespace fs = std::filesystem;
    if (path_.has_parent_path()) fs::create_directories(path_.parent_path());
    // Written to a temporary file and renamed, so a reader (or a test) never
    // sees half a file, even when the run is interrupted while writing.
    fs::path tmp = path_;
    tmp += ".tmp";
    {
      std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
      if (ctx_->partial()) out << "# partial\n";
      out << lines_;
      out.flush();
      if (!out) throw strata::RuntimeError("cannot write " + tmp.string());
    }
    fs::rename(tmp, path_);
  }

 private:
  StageContext* ctx_ = nullptr;
  std::filesystem::path path_;
  InputPort<Odometry> in_;
  std::string lines_;
};

class PoseSourceStage : public strata::Source {
 public:
  static StageSpec spec() {
    StageSpec s;
    s.type = "test.pose_source";
    s.summary = "Emits `count` Pose2D messages, x = i";
    s.outputs = {{"pose", Pose2D::kTypeName, true, "x = i"}};
    s.params_schema = strata_schemas::test_pose_source;
    return s;
  }
  void configure(StageContext& ctx) override {
    count_ = ctx.params().get<std::int64_t>("count");
    period_ms_ = ctx.params().get<std::int64_t>("period_ms");
    out_ = ctx.output<Pose2D>("pose");
  }
  bool produce() override {
    if (i_ >= count_) return false;
    auto m = std::make_shared<Pose2D>();
    m->header.stamp = i_ * period_ms_ * kNanosPerMilli;
    m->header.frame_id = "map";
    m->pose.x = static_cast<double>(i_);
    out_.emit(std::move(m));
    ++i_;
    return i_ < count_;
  }
  double progress() const override {
    return count_ > 0 ? static_cast<double>(i_) / static_cast<double>(count_) : 1.0;
  }

 private:
  std::int64_t count_ = 0, period_ms_ = 0, i_ = 0;
  OutputPort<Pose2D> out_;
};

// A driver as a third party writes one: its spec's probe is how `strata info` recognises the
// files it reads, by content (a line starting "TESTLOG", or the bytes 89 'TLG' at the start) or,
// weaker, by the ".testlog" name.
class LinesDriver : public strata::Source {
 public:
  static StageSpec spec() {
    StageSpec s;
    s.type = "test.lines";
    s.summary = "Plays 'TESTLOG <seconds> <x>' lines as Pose2D";
    s.outputs = {{"pose", Pose2D::kTypeName, true, "x from each line"}};
    s.params_schema = strata_schemas::test_lines;
    s.probe.param = "path";
    s.probe.magic = {"\x89TLG"};  // not UTF-8: the manifest must carry bytes
    s.probe.line_prefixes = {"TESTLOG"};
    s.probe.extensions = {".testlog"};
    return s;
  }
  void configure(StageContext& ctx) override {
    const std::string path = ctx.params().get<std::string>("path");
    in_.open(path);
    if (!in_) throw strata::InputError("cannot read " + path);
    out_ = ctx.output<Pose2D>("pose");
  }
  bool produce() override {
    std::string word;
    double seconds = 0, x = 0;
    while (in_ >> word) {
      if (word != "TESTLOG" || !(in_ >> seconds >> x)) continue;
      auto m = std::make_shared<Pose2D>();
      m->header.stamp = static_cast<strata::Time>(seconds * 1e9);
      m->header.frame_id = "map";
      m->pose.x = x;
      out_.emit(std::move(m));
      return true;
    }
    return false;
  }

 private:
  std::ifstream in_;
  OutputPort<Pose2D> out_;
};

// Same ports and params as test.scale, another algorithm: the target of
// `--set stage.type=test.swap_xy` in the type-swap tests.
class SwapXyStage : public strata::Stage {
 public:
  static StageSpec spec() {
    StageSpec s;
    s.type = "test.swap_xy";
    s.summary = "Swaps x and y of Odometry messages, then scales and offsets them";
    s.inputs = {{"odom", Odometry::kTypeName, true, "poses to transform"}};
    s.outputs = {{"odom", Odometry::kTypeName, true, "y * factor + offset, x * factor + offset"}};
    s.params_schema = strata_schemas::test_scale;
    return s;
  }
  void configure(StageContext& ctx) override {
    factor_ = ctx.params().get<double>("factor");
    offset_ = ctx.params().get<double>("offset");
    in_ = ctx.input<Odometry>("odom");
    out_ = ctx.output<Odometry>("odom");
  }
  void process(const Input& input) override {
    const auto m = input.get(in_);
    if (!m) return;
    auto out = std::make_shared<Odometry>(*m);
    out->pose.x = m->pose.y * factor_ + offset_;
    out->pose.y = m->pose.x * factor_ + offset_;
    out_.emit(std::move(out));
  }

 private:
  double factor_ = 1.0, offset_ = 0.0;
  InputPort<Odometry> in_;
  OutputPort<Odometry> out_;
};

class ThrowingConfigureStage : public strata::Stage {
 public:
  static StageSpec spec() {
    StageSpec s;
    s.type = "test.throwing_configure";
    s.summary = "configure() always throws InputError";
    s.inputs = {{"odom", Odometry::kTypeName, false, "ignored"}};
    s.params_schema = strata_schemas::test_throwing_configure;
    return s;
  }
  void configure(StageContext&) override { throw strata::InputError("bad param value: injected"); }
};

// Its constructor throws something that is not a std::exception (the runtime must still name
// the stage rather than reach std::terminate).
class ThrowingConstructorStage : public strata::Stage {
 public:
  ThrowingConstructorStage() { throw 42; }
  static StageSpec spec() {
    StageSpec s;
    s.type = "test.throwing_constructor";
    s.summary = "its constructor throws an int";
    s.inputs = {{"odom", Odometry::kTypeName, false, "ignored"}};
    return s;
  }
  void configure(StageContext&) override {}
};

class WindowStage : public strata::Stage {
 public:
  static StageSpec spec() {
    StageSpec s;
    s.type = "test.window";
    s.summary = "Accepts Odometry and does nothing; its params have a cross-param check";
    s.inputs = {{"odom", Odometry::kTypeName, false, "ignored"}};
    s.params_schema = strata_schemas::test_window;
    s.check_params = [](const nlohmann::json& p) {
      StageSpec::ParamProblems out;
      if (p.at("crash_check").get<bool>()) std::abort();
      if (p.at("lo").get<double>() >= p.at("hi").get<double>()) {
        out.emplace_back("hi", "must be above lo (" + p.at("lo").dump() + ")");
      }
      return out;
    };
    return s;
  }
};

}  // namespace strata_test

STRATA_PLUGIN("test", "0.1.0", strata_test::SourceStage, strata_test::ScaleStage,
              strata_test::MergeStage, strata_test::SinkStage, strata_test::PoseSourceStage,
              strata_test::ThrowingConfigureStage, strata_test::SwapXyStage,
              strata_test::WindowStage, strata_test::LinesDriver,
              strata_test::ThrowingConstructorStage)
