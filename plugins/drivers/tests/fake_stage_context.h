// FakeStageContext: a StageContext for unit tests of stages, without the runtime.
//
// Contract
// - Ports are declared up front (declareInput/declareOutput, with a connected flag); binding a
//   port the test did not declare, or with another message type, throws std::logic_error as
//   the runtime does.
// - Everything emitted lands in `emitted`, in order, tagged with the output port's name.
// - Log lines (all levels) are captured in logText(); counters are kept by name.
// - inputPath() returns the path unchanged; outputPath() puts relative paths under out_dir.
#pragma once

#include <spdlog/logger.h>
#include <spdlog/sinks/ostream_sink.h>

#include <filesystem>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "strata/stage.h"

namespace strata::testing {

class FakeStageContext : public StageContext {
 public:
  struct Emitted {
    std::string port;
    MessagePtr message;
  };

  explicit FakeStageContext(nlohmann::json params = nlohmann::json::object())
      : params_(std::move(params)),
        sink_(std::make_shared<spdlog::sinks::ostream_sink_mt>(log_stream_)),
        logger_("test", sink_),
        outbox_(this) {
    logger_.set_level(spdlog::level::trace);
    logger_.set_pattern("[%l] %v");
  }

  void declareInput(const std::string& name, const char* type, bool connected) {
    inputs_.push_back({name, type, connected});
  }
  void declareOutput(const std::string& name, const char* type, bool connected = true) {
    outputs_.push_back({name, type, connected});
  }

  const std::string& id() const override { return id_; }
  const std::string& type() const override { return type_; }
  const Params& params() const override { return params_; }
  std::filesystem::path inputPath(const std::string& path) const override { return path; }
  std::filesystem::path outputPath(const std::string& path) const override {
    const std::filesystem::path p(path);
    return p.is_absolute() ? p : out_dir / p;
  }
  spdlog::logger& log() const override { return logger_; }
  Counter& counter(const std::string& name) override { return counters_[name]; }
  bool partial() const override { return partial_flag; }

  std::string logText() const {
    logger_.flush();
    return log_stream_.str();
  }
  std::int64_t counterValue(const std::string& name) const {
    const auto it = counters_.find(name);
    return it == counters_.end() ? 0 : it->second.value();
  }
  std::size_t count(const std::string& port) const {
    std::size_t n = 0;
    for (const auto& e : emitted) n += e.port == port ? 1 : 0;
    return n;
  }
  template <class T>
  std::vector<Ptr<T>> messages(const std::string& port) const {
    std::vector<Ptr<T>> out;
    for (const auto& e : emitted) {
      if (e.port == port) out.push_back(std::static_pointer_cast<const T>(e.message));
    }
    return out;
  }
  // The index of an input port as bound, for building Input objects.
  int inputIndex(const std::string& name) const {
    for (std::size_t i = 0; i < inputs_.size(); ++i) {
      if (inputs_[i].name == name) return static_cast<int>(i);
    }
    return -1;
  }

  std::vector<Emitted> emitted;
  std::filesystem::path out_dir = ".";
  bool partial_flag = false;

 protected:
  Binding bindInput(const std::string& name, const char* type) override {
    return bind(inputs_, name, type);
  }
  Binding bindOutput(const std::string& name, const char* type) override {
    return bind(outputs_, name, type);
  }

 private:
  struct Port {
    std::string name;
    std::string type;
    bool connected;
  };
  class Box : public detail::Outbox {
   public:
    explicit Box(FakeStageContext* ctx) : ctx_(ctx) {}
    void push(int port, MessagePtr message) override {
      ctx_->emitted.push_back({ctx_->outputs_.at(port).name, std::move(message)});
    }

   private:
    FakeStageContext* ctx_;
  };

  Binding bind(const std::vector<Port>& ports, const std::string& name, const char* type) {
    for (std::size_t i = 0; i < ports.size(); ++i) {
      if (ports[i].name != name) continue;
      if (ports[i].type != type) throw std::logic_error("port " + name + " has another type");
      Binding b;
      b.index = static_cast<int>(i);
      b.connected = ports[i].connected;
      b.outbox = &outbox_;
      return b;
    }
    throw std::logic_error("no port named " + name);
  }

  std::string id_ = "stage";
  std::string type_ = "test.stage";
  Params params_;
  mutable std::ostringstream log_stream_;
  std::shared_ptr<spdlog::sinks::ostream_sink_mt> sink_;
  mutable spdlog::logger logger_;
  std::map<std::string, Counter> counters_;
  std::vector<Port> inputs_;
  std::vector<Port> outputs_;
  Box outbox_;
};

}  // namespace strata::testing
