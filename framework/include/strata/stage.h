// The stage contract: what a plugin implements and what the runtime promises.
//
// A stage is one step of a pipeline: it declares typed input and output ports
// and a JSON Schema for its parameters (StageSpec), and the runtime wires it to
// other stages from a pipeline file.
//
// Lifecycle, in this order:
//   1. Construction by the plugin's factory. Do no work here that can fail.
//   2. configure(ctx), once. Bind ports (ctx.input<T>(), ctx.output<T>()), read
//      params (already validated against the schema, defaults filled), open
//      files. Throw InputError for a param value or file that is unusable; the
//      run then stops before any message flows and exits with code 2. Do not
//      emit here.
//   3. process(input), once per message that reaches an input port, in the
//      runtime's order: sources are merged by time stamp, and everything a
//      source message causes downstream is processed before the next source
//      message's effects, in the same order on every run and with any number of
//      threads. A stage is never called concurrently with itself; different
//      stages may run at the same time on different threads, so a stage must not
//      share mutable state with other instances.
//      Sources (stages without inputs) implement produce() instead.
//   4. finish(), once, when the inputs are exhausted or the run was stopped
//      (SIGINT or a failure elsewhere): flush state, emit final outputs, write
//      files. ctx.partial() tells whether the run ended early. finish() is not
//      called on a stage whose configure() or process() threw.
//   5. Destruction. The runtime keeps the stage's plugin loaded until then.
//
// Any exception thrown from these calls is caught by the runtime, which reports
// it with the stage's id and type and ends the run with exit code 1 (2 for
// InputError), letting every other stage finish.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "strata/error.h"
#include "strata/message.h"
#include "strata/params.h"

namespace spdlog {
class logger;
}

namespace strata {

// One input or output of a stage.
struct PortSpec {
  std::string name;         // "scan"
  std::string type;         // message type name, "LaserScan"
  bool required = true;     // inputs only: a pipeline must wire it
  std::string description;  // one line, shown by `strata plugins describe`
};

// A port's name with its message type, declared once beside the stage class and used by its
// spec, its configure() and its tests, so that a name or type cannot drift between them:
//   static constexpr Port<msg::LaserScan> kScan{"scan"};
//   s.inputs = {portSpec(kScan, true, "scans to insert")};   // in spec()
//   scan_ = ctx.input(kScan);                               // in configure()
//   runner.push(Grid2DMapper::kScan, scan);                 // in a test (strata/testing.h)
template <class T>
struct Port {
  const char* name;
  using Message = T;
};

template <class T>
PortSpec portSpec(const Port<T>& port, bool required, std::string description) {
  return PortSpec{port.name, T::kTypeName, required, std::move(description)};
}
// Outputs: `required` means nothing for an output; this overload leaves it out.
template <class T>
PortSpec portSpec(const Port<T>& port, std::string description) {
  return PortSpec{port.name, T::kTypeName, true, std::move(description)};
}

// Everything the runtime needs to know about a stage type before creating it.
// How `strata info FILE` recognises a file or folder that a driver (a source stage) reads, so
// that a third-party driver's files work with `strata info` as the built-in ones do. A plain
// declaration, stored in the plugin's manifest: the runtime matches files against it without
// running plugin code. Each rule is optional; the strongest match wins:
//   magic            the file's first bytes are one of these (bytes, not only text);
//   line_prefixes    a text file: one of its first lines that is not blank and does not start
//                    with '#' starts with one of these words ("FLASER");
//   folder_entries   a folder that holds a file or folder of one of these names ("times.txt");
//   extensions       the file name ends with one of these (".clf", ".log.gz"; any case).
// A magic or line prefix is stronger than a folder entry, which is stronger than an extension.
// Two drivers matching equally strongly make `strata info` ask for --driver.
struct FileProbe {
  std::string param;  // the param that takes the path ("path"); empty: the stage reads no files
  std::vector<std::string> magic;
  std::vector<std::string> line_prefixes;
  std::vector<std::string> folder_entries;
  std::vector<std::string> extensions;
};

struct StageSpec {
  std::string type;     // "family.name", e.g. "map.grid2d"
  std::string summary;  // one line
  std::vector<PortSpec> inputs;
  std::vector<PortSpec> outputs;
  // JSON Schema (draft 7) of the params object, as JSON text. The runtime
  // rejects keys it does not list and fills in its defaults. Empty: no params.
  std::string params_schema;
  // What a schema cannot say, how params relate ("z_min below z_max"): called with the
  // schema-valid params, defaults filled, by every load-time check (`strata validate` too),
  // before any stage is configured. Returns (dotted param key, message) per problem; the
  // runtime reports each at the key's place in the pipeline file. Null: no such checks.
  using ParamProblems = std::vector<std::pair<std::string, std::string>>;
  ParamProblems (*check_params)(const nlohmann::json& params) = nullptr;
  // Sources that read a file: what `strata info` recognises it by.
  FileProbe probe;
};

namespace detail {
// Implemented by the runtime: collects what a stage emits.
class Outbox {
 public:
  virtual ~Outbox() = default;
  virtual void push(int port, MessagePtr message) = 0;
};
}  // namespace detail

class StageContext;

// A typed handle to an input port, bound in configure().
template <class T>
class InputPort {
 public:
  InputPort() = default;
  int index() const { return index_; }
  bool connected() const { return connected_; }

 private:
  friend class StageContext;
  int index_ = -1;
  bool connected_ = false;
};

// A typed handle to an output port, bound in configure().
template <class T>
class OutputPort {
 public:
  OutputPort() = default;
  // Publishes a message. After this call the message must not be modified.
  void emit(std::shared_ptr<const T> message) const {
    if (box_ == nullptr) throw std::logic_error("emit on an output port that was never bound");
    box_->push(index_, std::move(message));
  }
  // Whether any stage consumes this port (a stage may skip work if not).
  bool connected() const { return connected_; }

 private:
  friend class StageContext;
  detail::Outbox* box_ = nullptr;
  int index_ = -1;
  bool connected_ = false;
};

// One message delivered to a stage's process().
class Input {
 public:
  Input(int port, MessagePtr message) : port_(port), message_(std::move(message)) {}
  int port() const { return port_; }
  const MessagePtr& message() const { return message_; }
  Time stamp() const { return message_->header.stamp; }
  // The message as T if it arrived on `port`, else null.
  template <class T>
  Ptr<T> get(const InputPort<T>& port) const {
    return port_ == port.index() ? std::static_pointer_cast<const T>(message_) : nullptr;
  }

 private:
  int port_;
  MessagePtr message_;
};

// A named count a stage reports in the run summary and the metrics JSON
// (e.g. "scans_without_match"). Thread-safe.
class Counter {
 public:
  void add(std::int64_t n = 1) { value_.fetch_add(n, std::memory_order_relaxed); }
  std::int64_t value() const { return value_.load(std::memory_order_relaxed); }

 private:
  std::atomic<std::int64_t> value_{0};
};

// What the runtime gives a stage. It outlives the stage; keep the reference.
class StageContext {
 public:
  virtual ~StageContext() = default;

  virtual const std::string& id() const = 0;    // the stage's id in the pipeline
  virtual const std::string& type() const = 0;  // its stage type
  virtual const Params& params() const = 0;

  // A path given as an input param: relative paths are taken from the working
  // directory. An output param: relative paths land under `strata run --out DIR`.
  virtual std::filesystem::path inputPath(const std::string& path) const = 0;
  virtual std::filesystem::path outputPath(const std::string& path) const = 0;

  // A logger named after the stage id.
  virtual spdlog::logger& log() const = 0;
  // A counter reported in the run summary; the same name gives the same counter.
  virtual Counter& counter(const std::string& name) = 0;
  // A floating-point figure the stage measured (a detection rate, an error in metres), reported
  // in the run's metrics JSON (`strata run --metrics`) as "STAGE_ID.NAME"; set again, the last
  // value wins. Not for per-message values: a run's result, set once, typically in finish().
  virtual void metric(const std::string& name, double value) = 0;
  // True once the run is ending early (SIGINT, or a failure in another stage):
  // outputs written in finish() should be marked partial.
  virtual bool partial() const = 0;

  // Binds an input port declared in the spec. Throws std::logic_error if the
  // spec has no such input or declares another type.
  template <class T>
  InputPort<T> input(const std::string& name) {
    const Binding b = bindInput(name, T::kTypeName);
    InputPort<T> p;
    p.index_ = b.index;
    p.connected_ = b.connected;
    return p;
  }
  template <class T>
  InputPort<T> input(const Port<T>& port) {
    return input<T>(port.name);
  }
  template <class T>
  OutputPort<T> output(const Port<T>& port) {
    return output<T>(port.name);
  }
  template <class T>
  OutputPort<T> output(const std::string& name) {
    const Binding b = bindOutput(name, T::kTypeName);
    OutputPort<T> p;
    p.index_ = b.index;
    p.connected_ = b.connected;
    p.box_ = b.outbox;
    return p;
  }

 protected:
  struct Binding {
    int index = -1;
    bool connected = false;
    detail::Outbox* outbox = nullptr;
  };
  virtual Binding bindInput(const std::string& name, const char* type) = 0;
  virtual Binding bindOutput(const std::string& name, const char* type) = 0;
};

class Stage {
 public:
  virtual ~Stage() = default;
  virtual void configure(StageContext& ctx) {}
  virtual void process(const Input& input) {}
  virtual void finish() {}
};

// A stage without inputs that brings messages into the pipeline (a driver).
class Source : public Stage {
 public:
  // Emits the next message or messages, each port in non-decreasing stamp
  // order. Returns false once there is nothing more (messages emitted in that
  // call are still delivered).
  virtual bool produce() = 0;
  // Fraction of the input consumed, in [0, 1]; negative if unknown. Drives the
  // progress display of long runs.
  virtual double progress() const { return -1.0; }
  // What the source knows about its whole input, for `strata info`; the
  // runtime asks after finish(), so gather it in configure() or while playing: e.g. {"format": "ROS bag 2.0", "topics": [{"name": "/scan",
  // "type": "sensor_msgs/LaserScan", "messages": 13631}], "start": 1.0e9, ...}.
  // Keys are free-form; scalars and arrays of flat objects print best. Null:
  // nothing beyond what playing the input shows.
  virtual nlohmann::json summary() const { return nullptr; }
};

}  // namespace strata
