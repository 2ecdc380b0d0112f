// StageRunner (strata/testing.h): a stage run as the runtime runs it, for unit tests.
#include <spdlog/logger.h>
#include <spdlog/sinks/ostream_sink.h>
#include <unistd.h>

#include <atomic>
#include <map>
#include <sstream>
#include <stdexcept>

#include "param_schema.h"
#include "strata/testing.h"

namespace strata::testing {

namespace fs = std::filesystem;

namespace {

std::string joinPath(const std::vector<std::string>& path) {
  std::string out;
  for (const auto& p : path) out += (out.empty() ? "" : ".") + p;
  return out;
}

// The schema's checks, then its defaults, then the stage's cross-param check: what
// resolvePipeline does for one stage. Throws InputError listing every problem.
nlohmann::json checkedParams(const StageSpec& spec, nlohmann::json params) {
  if (params.is_null()) params = nlohmann::json::object();  // `{}` in C++ is JSON null
  const nlohmann::json schema =
      spec.params_schema.empty()
          ? nlohmann::json{{"type", "object"}, {"additionalProperties", false}}
          : nlohmann::json::parse(spec.params_schema);
  const runtime::ParamSchema compiled(schema);
  std::string problems;
  for (const auto& v : compiled.validate(params)) {
    const std::string where = joinPath(v.path);
    problems += (problems.empty() ? "" : "; ") + spec.type + (where.empty() ? "" : "." + where) +
                ": " + v.message;
  }
  if (!problems.empty()) throw InputError(problems);
  compiled.fillDefaults(params);
  if (spec.check_params != nullptr) {
    for (const auto& [key, message] : spec.check_params(params)) {
      problems += (problems.empty() ? "" : "; ") + spec.type + "." + key + ": " + message;
    }
  }
  if (!problems.empty()) throw InputError(problems);
  return params;
}

fs::path freshDirectory() {
  static std::atomic<int> next{0};
  const fs::path dir = fs::temp_directory_path() /
                       ("strata_runner_" + std::to_string(::getpid()) + "_" +
                        std::to_string(next.fetch_add(1)));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

}  // namespace

nlohmann::json filledParams(const StageSpec& spec, nlohmann::json params) {
  return checkedParams(spec, std::move(params));
}

struct StageRunner::Impl : public StageContext {
  struct Port {
    std::string name;
    std::string type;
    bool connected;
  };
  class Box : public detail::Outbox {
   public:
    explicit Box(Impl* impl) : impl_(impl) {}
    void push(int port, MessagePtr message) override {
      if (message == nullptr) throw std::logic_error("a stage emitted a null message");
      const Port& out = impl_->outputs.at(port);
      if (out.type != message->typeName()) {  // as the runtime checks (executor.cpp)
        throw std::logic_error("emitted a " + std::string(message->typeName()) +
                               " on output port '" + out.name + "', declared " + out.type);
      }
      impl_->emitted.push_back({out.name, std::move(message)});
    }

   private:
    Impl* impl_;
  };

  Impl(StageSpec s, nlohmann::json p, Options o)
      : spec(std::move(s)),
        params_json(checkedParams(spec, std::move(p))),
        params_(params_json),
        options(std::move(o)),
        sink(std::make_shared<spdlog::sinks::ostream_sink_mt>(log_stream)),
        logger(options.id, sink),
        box(this) {
    logger.set_level(spdlog::level::trace);
    logger.set_pattern("[%l] %v");
    for (const auto& port : spec.inputs) {
      inputs.push_back({port.name, port.type, options.unconnected.count(port.name) == 0});
    }
    for (const auto& port : spec.outputs) {
      outputs.push_back({port.name, port.type, options.unconnected.count(port.name) == 0});
    }
    if (options.out_dir.empty()) {
      out_dir = freshDirectory();
      owns_out_dir = !options.keep_out_dir;
    } else {
      out_dir = options.out_dir;
    }
  }
  ~Impl() override {
    stage.reset();  // before the context it may refer to
    if (owns_out_dir) {
      std::error_code ec;
      fs::remove_all(out_dir, ec);
    }
  }

  const std::string& id() const override { return options.id; }
  const std::string& type() const override { return spec.type; }
  const Params& params() const override { return params_; }
  fs::path inputPath(const std::string& path) const override { return path; }
  fs::path outputPath(const std::string& path) const override {
    const fs::path p(path);
    return p.is_absolute() ? p : out_dir / p;
  }
  spdlog::logger& log() const override { return logger; }
  Counter& counter(const std::string& name) override { return counters[name]; }
  void metric(const std::string& name, double value) override { metrics[name] = value; }
  bool partial() const override { return options.partial; }

  Binding bindInput(const std::string& name, const char* type) override {
    return bind(inputs, name, type, "input");
  }
  Binding bindOutput(const std::string& name, const char* type) override {
    return bind(outputs, name, type, "output");
  }
  Binding bind(const std::vector<Port>& ports, const std::string& name, const char* type,
               const char* what) {
    for (std::size_t i = 0; i < ports.size(); ++i) {
      if (ports[i].name != name) continue;
      if (ports[i].type != type) {
        throw std::logic_error(spec.type + ": " + what + " '" + name + "' is declared as " +
                               ports[i].type + ", bound as " + type);
      }
      Binding b;
      b.index = static_cast<int>(i);
      b.connected = ports[i].connected;
      b.outbox = &box;
      return b;
    }
    throw std::logic_error(spec.type + ": the spec has no " + what + " '" + name + "'");
  }

  // Stops further calls after a throw, as the runtime does.
  template <class F>
  auto guarded(const char* what, F&& f) {
    if (failed) {
      throw std::logic_error(std::string("StageRunner: ") + what + " after the stage threw");
    }
    try {
      return f();
    } catch (...) {
      failed = true;
      throw;
    }
  }

  StageSpec spec;
  nlohmann::json params_json;
  Params params_;
  Options options;
  fs::path out_dir;
  bool owns_out_dir = false;
  std::ostringstream log_stream;
  std::shared_ptr<spdlog::sinks::ostream_sink_mt> sink;
  mutable spdlog::logger logger;
  std::map<std::string, Counter> counters;
  std::map<std::string, double> metrics;
  std::vector<Port> inputs;
  std::vector<Port> outputs;
  Box box;
  std::vector<Emitted> emitted;
  std::unique_ptr<Stage> stage;
  bool failed = false;
  bool finished = false;
};

StageRunner::StageRunner(StageSpec spec, std::function<std::unique_ptr<Stage>()> make,
                         nlohmann::json params, Options options)
    : impl_(std::make_unique<Impl>(std::move(spec), std::move(params), std::move(options))) {
  impl_->stage = make();
  if (impl_->stage == nullptr) throw std::logic_error("StageRunner: the factory made no stage");
  impl_->guarded("configure", [&] {
    impl_->stage->configure(*impl_);
    return 0;
  });
}

StageRunner::~StageRunner() = default;
StageRunner::StageRunner(StageRunner&&) noexcept = default;
StageRunner& StageRunner::operator=(StageRunner&&) noexcept = default;

const nlohmann::json& StageRunner::params() const { return impl_->params_json; }
const StageSpec& StageRunner::spec() const { return impl_->spec; }
Stage& StageRunner::stage() { return *impl_->stage; }

int StageRunner::inputIndex(const std::string& port) const {
  for (std::size_t i = 0; i < impl_->inputs.size(); ++i) {
    if (impl_->inputs[i].name == port) return static_cast<int>(i);
  }
  throw std::logic_error(impl_->spec.type + ": the spec has no input '" + port + "'");
}

void StageRunner::pushMessage(const std::string& port, const char* type, MessagePtr message) {
  const int index = inputIndex(port);
  if (impl_->inputs[index].type != type) {
    throw std::logic_error(impl_->spec.type + ": input '" + port + "' takes " +
                           impl_->inputs[index].type + ", not " + type);
  }
  if (message == nullptr) throw std::logic_error("StageRunner: push of a null message");
  if (impl_->finished) throw std::logic_error("StageRunner: push after finish()");
  impl_->guarded("process", [&] {
    impl_->stage->process(Input(index, std::move(message)));
    return 0;
  });
}

bool StageRunner::produce() {
  auto* source = dynamic_cast<Source*>(impl_->stage.get());
  if (source == nullptr) throw std::logic_error(impl_->spec.type + " is not a Source");
  return impl_->guarded("produce", [&] { return source->produce(); });
}

std::size_t StageRunner::produceAll(std::size_t limit) {
  std::size_t calls = 0;
  while (calls < limit) {
    ++calls;
    if (!produce()) break;
  }
  return calls;
}

void StageRunner::finish() {
  if (impl_->finished) throw std::logic_error("StageRunner: finish() twice");
  impl_->finished = true;
  impl_->guarded("finish", [&] {
    impl_->stage->finish();
    return 0;
  });
}

const std::vector<StageRunner::Emitted>& StageRunner::emitted() const { return impl_->emitted; }

void StageRunner::checkOutput(const std::string& port, const char* type) const {
  for (const auto& p : impl_->outputs) {
    if (p.name != port) continue;
    if (p.type != type) {
      throw std::logic_error(impl_->spec.type + ": output '" + port + "' carries " + p.type +
                             ", not " + type);
    }
    return;
  }
  throw std::logic_error(impl_->spec.type + ": the spec has no output '" + port + "'");
}

std::size_t StageRunner::count(const std::string& port) const {
  std::size_t n = 0;
  for (const auto& e : impl_->emitted) n += e.port == port ? 1 : 0;
  return n;
}

void StageRunner::clearOutputs() { impl_->emitted.clear(); }

std::int64_t StageRunner::counter(const std::string& name) const {
  const auto it = impl_->counters.find(name);
  return it == impl_->counters.end() ? 0 : it->second.value();
}

std::optional<double> StageRunner::metric(const std::string& name) const {
  const auto it = impl_->metrics.find(name);
  if (it == impl_->metrics.end()) return std::nullopt;
  return it->second;
}

std::vector<std::string> StageRunner::counterNames() const {
  std::vector<std::string> out;
  for (const auto& [name, c] : impl_->counters) out.push_back(name);
  return out;
}

std::string StageRunner::log() const {
  impl_->logger.flush();
  return impl_->log_stream.str();
}

std::vector<std::string> StageRunner::warnings() const {
  std::vector<std::string> out;
  std::istringstream in(log());
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("[warning] ", 0) == 0 || line.rfind("[error] ", 0) == 0 ||
        line.rfind("[critical] ", 0) == 0) {
      out.push_back(line);
    }
  }
  return out;
}

const fs::path& StageRunner::outDir() const { return impl_->out_dir; }

}  // namespace strata::testing
