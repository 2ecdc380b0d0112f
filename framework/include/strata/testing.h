// strata/testing.h: unit tests of one stage, without a pipeline.
//
// StageRunner runs a stage as the runtime does: its params are checked against the stage's own
// JSON Schema (unknown keys, types, ranges) and its cross-param check (StageSpec::check_params),
// the schema's defaults are filled in, configure() gets a context with the spec's ports, and
// every message a test pushes goes to process() on the port it names. What the stage emits,
// the counters it reports and the lines it logs are kept for the test to assert on.
//
//   #include "strata/testing.h"
//   TEST(Inflate, GrowsAnObstacleByTheRadius) {
//     auto runner = strata::testing::StageRunner::of<acme::Inflate>({{"radius", 0.2}});
//     runner.push("map", someGrid());
//     runner.finish();
//     const auto maps = runner.outputs<strata::msg::OccupancyGrid2D>("map");
//     ASSERT_EQ(maps.size(), 1u);
//     ...
//   }
//
// Link strata::testing (CMake: strata_add_plugin_test(), cmake/StrataPlugin.cmake). Bad params
// throw strata::InputError with the messages `strata validate` would print, so a test of a
// refused value is EXPECT_THROW(StageRunner::of<S>({...}), strata::InputError).
//
// Contract
// - Every port of the spec is connected unless Options::unconnected names it (a stage may skip
//   an output nobody reads: test that path by naming the port there).
// - outputPath() puts relative paths under Options::out_dir (default: a fresh temporary
//   directory, removed with the runner unless Options::keep_out_dir); inputPath() returns the
//   path unchanged (relative to the working directory).
// - partial() is Options::partial.
// - A runner calls finish() at most once, and never after configure() or process() threw, as
//   the runtime does.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "strata/stage.h"

namespace strata::testing {

class StageRunner {
 public:
  struct Options {
    std::string id = "stage";                // the stage's id (log lines, ctx.id())
    std::set<std::string> unconnected;       // port names (inputs or outputs) left unwired
    std::filesystem::path out_dir;           // empty: a fresh temporary directory
    bool keep_out_dir = false;               // keep the temporary directory after the runner
    bool partial = false;                    // what ctx.partial() answers
  };

  struct Emitted {
    std::string port;
    MessagePtr message;
  };

  // A runner for stage class S (static spec(), default constructor): params checked and
  // default-filled, the stage made and configured.
  template <class S>
  static StageRunner of(nlohmann::json params = nlohmann::json::object(), Options options = {}) {
    return StageRunner(S::spec(), [] { return std::unique_ptr<Stage>(new S()); },
                       std::move(params), std::move(options));
  }

  StageRunner(StageSpec spec, std::function<std::unique_ptr<Stage>()> make,
              nlohmann::json params, Options options);
  ~StageRunner();
  StageRunner(StageRunner&&) noexcept;
  StageRunner& operator=(StageRunner&&) noexcept;

  // The params the stage was configured with: validated, every schema default filled.
  const nlohmann::json& params() const;
  const StageSpec& spec() const;
  Stage& stage();
  template <class S>
  S& as() {
    return dynamic_cast<S&>(stage());
  }

  // Delivers `message` to process() on input `port` (an input of the spec, of T's type).
  template <class T>
  void push(const std::string& port, std::shared_ptr<const T> message) {
    pushMessage(port, T::kTypeName, std::move(message));
  }
  template <class T>
  void push(const std::string& port, std::shared_ptr<T> message) {
    push<T>(port, std::shared_ptr<const T>(std::move(message)));
  }
  template <class T, class M>
  void push(const Port<T>& port, std::shared_ptr<M> message) {
    push<T>(std::string(port.name), std::shared_ptr<const T>(std::move(message)));
  }
  template <class T>
  std::vector<Ptr<T>> outputs(const Port<T>& port) const {
    return outputs<T>(std::string(port.name));
  }
  // The input port's index as bound (for a stage's own Input-level helpers).
  int inputIndex(const std::string& port) const;

  // A Source's produce(), once; returns what it returned.
  bool produce();
  // produce() until it returns false or `limit` calls; returns the number of calls.
  std::size_t produceAll(std::size_t limit = 100000000);
  // finish(), once.
  void finish();

  // What the stage emitted, in order.
  const std::vector<Emitted>& emitted() const;
  template <class T>
  std::vector<Ptr<T>> outputs(const std::string& port) const {
    checkOutput(port, T::kTypeName);
    std::vector<Ptr<T>> out;
    for (const auto& e : emitted()) {
      if (e.port == port) out.push_back(std::static_pointer_cast<const T>(e.message));
    }
    return out;
  }
  std::size_t count(const std::string& port) const;
  void clearOutputs();

  // A counter's value (0 if the stage never named it) and the names it used.
  std::int64_t counter(const std::string& name) const;
  std::vector<std::string> counterNames() const;
  // A metric the stage set with ctx.metric (its last value), if it set one.
  std::optional<double> metric(const std::string& name) const;
  // Every log line, "[level] message\n" each; and the warnings and errors alone.
  std::string log() const;
  std::vector<std::string> warnings() const;

  const std::filesystem::path& outDir() const;

 private:
  struct Impl;
  void pushMessage(const std::string& port, const char* type, MessagePtr message);
  void checkOutput(const std::string& port, const char* type) const;
  std::unique_ptr<Impl> impl_;
};

// The default-filled params of a stage's schema as the runtime fills them (for tests that
// compare what a stage reads with what its schema owns). Throws InputError if `params` is
// invalid.
nlohmann::json filledParams(const StageSpec& spec,
                            nlohmann::json params = nlohmann::json::object());

}  // namespace strata::testing
