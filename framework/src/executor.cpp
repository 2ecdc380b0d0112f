// Executor: see executor.h for the scheduling model. Implementation notes:
//
// Every stage has a queue of pending inputs keyed by event number and a
// `done` mark: the last event whose inputs it has fully processed. A stage may
// work on event e once every upstream stage has done >= e, because by then all
// of e's inputs have reached it. Inputs of one event are sorted by (upstream
// topological position, emission sequence) before they are processed, which is
// the same order whichever thread delivered them first. Single-threaded runs
// use the very same step function, called on the calling thread after each
// event is opened, so both modes produce the same input sequence per stage.
#include "executor.h"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <exception>
#include <fstream>
#include <limits>
#include <memory>
#include <mutex>
#include <sstream>
#include <thread>
#include <unistd.h>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "strata/error.h"
#include "strata/stage.h"

namespace strata::runtime {
namespace {

using Clock = std::chrono::steady_clock;

// One input waiting to be processed.
struct Item {
  int upstream_pos = 0;  // topological position of the emitting stage
  std::int64_t seq = 0;  // emission order within that stage and event
  int port = 0;          // input port of the receiving stage
  MessagePtr message;
};

struct Target {
  int stage = -1;
  int port = -1;
};

struct TraceEvent {
  std::string name;
  const char* what = "";  // "configure", "process", "produce", "finish"
  std::int64_t event = -1;
  double ts_us = 0;
  double dur_us = 0;
  int tid = 0;
};

class Instance;

// Collects what a stage emits during one call.
class CollectingOutbox : public detail::Outbox {
 public:
  explicit CollectingOutbox(const std::vector<PortSpec>& outputs) : outputs_(outputs) {}
  void push(int port, MessagePtr message) override {
    if (port < 0 || static_cast<std::size_t>(port) >= outputs_.size()) {
      throw std::logic_error("emit on output port index " + std::to_string(port) +
                             " that the stage does not declare");
    }
    if (message == nullptr) throw std::logic_error("emit of a null message");
    // The typed port makes this a compile-time matter for a stage built against these headers;
    // a message whose own type says otherwise (another build's headers, a cast) must not reach
    // stages that read it as the declared type.
    const PortSpec& spec = outputs_[static_cast<std::size_t>(port)];
    if (spec.type != message->typeName()) {
      throw std::logic_error("emitted a " + std::string(message->typeName()) +
                             " on output port '" + spec.name + "', declared " + spec.type);
    }
    emitted.emplace_back(port, std::move(message));
  }
  std::vector<std::pair<int, MessagePtr>> emitted;

 private:
  const std::vector<PortSpec>& outputs_;
};

class Context final : public StageContext {
 public:
  Context(const StageDecl& decl, const StageType& type, const RunOptions& options,
          const std::vector<bool>& inputs_connected, const std::vector<bool>& outputs_connected,
          CollectingOutbox* outbox, const std::atomic<bool>* partial)
      : id_(decl.id),
        type_(decl.type),
        params_(decl.params),
        spec_(type.spec),
        out_dir_(options.out_dir),
        inputs_connected_(inputs_connected),
        outputs_connected_(outputs_connected),
        outbox_(outbox),
        partial_(partial) {
    // Not registered with spdlog: several runs (tests) may use the same ids.
    auto base = spdlog::default_logger();
    logger_ = std::make_shared<spdlog::logger>(id_, base->sinks().begin(), base->sinks().end());
    logger_->set_level(base->level());
  }

  const std::string& id() const override { return id_; }
  const std::string& type() const override { return type_; }
  const Params& params() const override { return params_; }
  std::filesystem::path inputPath(const std::string& path) const override {
    return std::filesystem::path(path);
  }
  std::filesystem::path outputPath(const std::string& path) const override {
    std::filesystem::path p(path);
    if (p.is_absolute() || out_dir_.empty()) return p;
    return out_dir_ / p;
  }
  spdlog::logger& log() const override { return *logger_; }
  Counter& counter(const std::string& name) override {
    std::lock_guard<std::mutex> lock(counters_mutex_);
    auto& c = counters_[name];
    if (!c) c = std::make_unique<Counter>();
    return *c;
  }
  bool partial() const override { return partial_->load(); }
  void metric(const std::string& name, double value) override {
    std::lock_guard<std::mutex> lock(counters_mutex_);
    metrics_[name] = value;
  }
  std::map<std::string, double> metricValues() const {
    std::lock_guard<std::mutex> lock(counters_mutex_);
    return metrics_;
  }

  std::map<std::string, std::int64_t> counterValues() const {
    std::lock_guard<std::mutex> lock(counters_mutex_);
    std::map<std::string, std::int64_t> out;
    for (const auto& [k, v] : counters_) out[k] = v->value();
    return out;
  }

 protected:
  Binding bindInput(const std::string& name, const char* type) override {
    return bind(spec_.inputs, inputs_connected_, name, type, "input", nullptr);
  }
  Binding bindOutput(const std::string& name, const char* type) override {
    return bind(spec_.outputs, outputs_connected_, name, type, "output", outbox_);
  }

 private:
  Binding bind(const std::vector<PortSpec>& ports, const std::vector<bool>& connected,
               const std::string& name, const char* type, const char* kind,
               detail::Outbox* box) const {
    for (std::size_t i = 0; i < ports.size(); ++i) {
      if (ports[i].name != name) continue;
      if (ports[i].type != type) {
        throw std::logic_error(std::string(kind) + " port '" + name + "' is declared as " +
                               ports[i].type + " but bound as " + type);
      }
      return Binding{static_cast<int>(i), connected[i], box};
    }
    throw std::logic_error(std::string("stage binds ") + kind + " port '" + name +
                           "' that its spec does not declare");
  }

  std::string id_;
  std::string type_;
  Params params_;
  const StageSpec& spec_;
  std::filesystem::path out_dir_;
  std::vector<bool> inputs_connected_;
  std::vector<bool> outputs_connected_;
  CollectingOutbox* outbox_;
  const std::atomic<bool>* partial_;
  std::shared_ptr<spdlog::logger> logger_;
  mutable std::mutex counters_mutex_;
  std::map<std::string, std::unique_ptr<Counter>> counters_;
  std::map<std::string, double> metrics_;
};

struct SourceItem {
  int port;
  MessagePtr message;
};

// Per-stage runtime state. Fields below "guarded" are protected by Run::mutex_.
class Instance {
 public:
  int index = 0;  // position in the pipeline file
  int pos = 0;    // topological position
  const StageDecl* decl = nullptr;
  const StageType* type = nullptr;
  std::unique_ptr<Stage> stage;
  Source* source = nullptr;  // non-null for sources
  std::unique_ptr<CollectingOutbox> outbox;
  std::unique_ptr<Context> context;
  std::vector<std::vector<Target>> fanout;  // per output port
  std::vector<int> upstream;                // stage indices feeding this one
  bool root = false;                        // no upstream: done follows the opened events

  // Sources: messages produced but not yet turned into events.
  std::deque<SourceItem> buffered;
  bool exhausted = false;

  // The call under way ("configure", "produce", "process", "finish"; null between calls) and
  // when it began: what the watcher names when it abandons the run.
  std::atomic<const char*> in_call{nullptr};
  std::atomic<Clock::rep> call_start{0};

  // guarded
  std::map<std::int64_t, std::vector<Item>> pending;
  std::int64_t done = -1;
  bool busy = false;
  bool failed = false;
  bool finished = false;  // finish() returned

  // statistics (written by whoever runs the stage, one at a time)
  std::int64_t received = 0;
  std::vector<std::int64_t> received_on;  // per input port
  std::int64_t emitted = 0;
  double busy_seconds = 0.0;
};

// Marks a stage as inside one call for as long as the scope lasts.
class CallScope {
 public:
  CallScope(Instance& s, const char* what) : s_(s) {
    s.call_start = Clock::now().time_since_epoch().count();
    s.in_call = what;
  }
  ~CallScope() { s_.in_call = nullptr; }
  CallScope(const CallScope&) = delete;
  CallScope& operator=(const CallScope&) = delete;

 private:
  Instance& s_;
};

std::string formatSeconds(double seconds) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1f", seconds);
  return text;
}

class Run {
 public:
  Run(const ResolvedPipeline& pipeline, const RunOptions& options)
      : pipeline_(pipeline), options_(options) {}

  RunResult execute();

 private:
  bool instantiate();
  bool configureAll();
  void openEvents();
  bool openOne();
  bool fillSource(Instance& s);
  // Runs one unit of work of some ready stage. Returns false if none is ready.
  // Called with `lock` held; releases it while the stage runs.
  bool step(std::unique_lock<std::mutex>& lock);
  std::int64_t limitOf(const Instance& s) const;
  void deliver(Instance& from, std::int64_t event,
               std::vector<std::pair<int, MessagePtr>>& emitted);
  void fail(Instance& s, const char* what, const std::exception* e);
  void failWith(Instance& s, const char* what, const std::exception_ptr& error);
  // Finishes the stages from topological position `from` on; returns early, touching nothing
  // more, once `generation` is no longer current (the watcher abandoned this thread).
  void finishAll(std::size_t from, int generation);
  // Runs configure, the events and the finish phase on a thread of their own and watches it
  // (RunOptions::abandon, finish_timeout). Returns whether every stage configured.
  bool runWatched();
  void abandonAll();  // with mutex_ held
  std::string describeCall(const Instance& s) const;
  void workerLoop(int tid);
  void trace(const Instance& s, const char* what, std::int64_t event, Clock::time_point start,
             Clock::time_point end, int tid);
  void writeTrace();
  void printProgress(bool final_line);
  bool allDone() const;
  std::int64_t slowestDone() const;

  const ResolvedPipeline& pipeline_;
  const RunOptions& options_;
  std::vector<std::unique_ptr<Instance>> stages_;  // by file index
  std::vector<Instance*> topo_;                    // by topological position
  std::vector<Instance*> sources_;

  std::mutex mutex_;
  std::condition_variable cv_;
  std::int64_t opened_ = 0;  // events opened so far (guarded)
  bool closed_ = false;      // no more events will be opened (guarded)
  bool shutdown_ = false;    // workers exit (guarded)
  // Watching (guarded): the current generation of the run thread (a thread left inside a stage
  // belongs to an older one), whether that generation is done, the stage in finish() and since
  // when, the calls left running, whether a thread was left.
  int generation_ = 0;
  bool body_done_ = false;
  bool configured_ = false;
  Instance* finishing_ = nullptr;
  Clock::time_point finish_start_;
  std::vector<std::string> abandoned_calls_;
  bool detached_ = false;
  std::atomic<bool> abandoned_{false};  // the whole run was abandoned: no new call starts
  std::atomic<bool> partial_{false};
  std::atomic<bool> failed_{false};

  std::mutex error_mutex_;
  std::string error_;
  int exit_code_ = 0;

  Clock::time_point t0_ = Clock::now();
  Clock::time_point last_progress_ = Clock::now();
  std::mutex trace_mutex_;
  std::vector<TraceEvent> trace_;
  bool tracing_ = false;
  int workers_ = 0;
};

thread_local int t_thread_id = 0;

bool Run::instantiate() {
  const auto& doc = pipeline_.doc;
  const std::size_t n = doc.stages.size();
  stages_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    auto inst = std::make_unique<Instance>();
    inst->index = static_cast<int>(i);
    inst->decl = &doc.stages[i];
    inst->type = pipeline_.types[i];
    inst->fanout.resize(inst->type->spec.outputs.size());
    stages_[i] = std::move(inst);
  }
  for (std::size_t p = 0; p < pipeline_.order.size(); ++p) {
    Instance* s = stages_[pipeline_.order[p]].get();
    s->pos = static_cast<int>(p);
    topo_.push_back(s);
  }
  std::vector<std::vector<bool>> in_connected(n), out_connected(n);
  for (std::size_t i = 0; i < n; ++i) {
    in_connected[i].assign(stages_[i]->type->spec.inputs.size(), false);
    out_connected[i].assign(stages_[i]->type->spec.outputs.size(), false);
  }
  for (const Edge& e : pipeline_.edges) {
    stages_[e.from_stage]->fanout[e.from_port].push_back({e.to_stage, e.to_port});
    auto& up = stages_[e.to_stage]->upstream;
    if (std::find(up.begin(), up.end(), e.from_stage) == up.end()) up.push_back(e.from_stage);
    in_connected[e.to_stage][e.to_port] = true;
    out_connected[e.from_stage][e.from_port] = true;
  }
  if (options_.observe) {
    for (auto& ports : out_connected) ports.assign(ports.size(), true);
  }
  for (std::size_t i = 0; i < n; ++i) {
    Instance& s = *stages_[i];
    s.root = s.upstream.empty();
    s.received_on.assign(s.type->spec.inputs.size(), 0);
    s.outbox = std::make_unique<CollectingOutbox>(s.type->spec.outputs);
    s.context = std::make_unique<Context>(*s.decl, *s.type, options_, in_connected[i],
                                          out_connected[i], s.outbox.get(), &partial_);
    try {
      s.stage = s.type->make();
      if (!s.stage) throw std::runtime_error("factory returned no stage");
    } catch (const std::exception& e) {
      fail(s, "create", &e);
      return false;
    } catch (...) {
      fail(s, "create", nullptr);
      return false;
    }
    s.source = dynamic_cast<Source*>(s.stage.get());
    if (s.source != nullptr && !s.root) {
      // A Source with wired inputs would never see them; resolvePipeline allows
      // only declared inputs, so this is a plugin bug worth naming.
      s.source = nullptr;
    }
  }
  for (Instance* s : topo_) {
    if (s->source != nullptr) sources_.push_back(s);
  }
  // Ties between sources are broken by file order.
  std::sort(sources_.begin(), sources_.end(),
            [](const Instance* a, const Instance* b) { return a->index < b->index; });
  return true;
}

void Run::trace(const Instance& s, const char* what, std::int64_t event, Clock::time_point start,
                Clock::time_point end, int tid) {
  if (!tracing_ || abandoned_) return;
  TraceEvent ev;
  ev.name = s.decl->id;
  ev.what = what;
  ev.event = event;
  ev.ts_us = std::chrono::duration<double, std::micro>(start - t0_).count();
  ev.dur_us = std::chrono::duration<double, std::micro>(end - start).count();
  ev.tid = tid;
  std::lock_guard<std::mutex> lock(trace_mutex_);
  trace_.push_back(std::move(ev));
}

void Run::fail(Instance& s, const char* what, const std::exception* e) {
  if (abandoned_) return;  // the run is over; this thread was left behind
  const bool input_error = dynamic_cast<const InputError*>(e) != nullptr;
  std::string text = "stage '" + s.decl->id + "' (" + s.decl->type + ") failed in " + what +
                     ": " + (e != nullptr ? e->what() : "unknown exception");
  {
    std::lock_guard<std::mutex> lock(error_mutex_);
    if (error_.empty()) {
      error_ = text;
      exit_code_ = input_error ? 2 : 1;
    }
  }
  spdlog::error("{}", text);
  s.failed = true;
  failed_ = true;
  partial_ = true;
}

bool Run::configureAll() {
  for (Instance* s : topo_) {
    if (abandoned_) return false;
    const auto start = Clock::now();
    try {
      const CallScope call(*s, "configure");
      s->stage->configure(*s->context);
    } catch (const std::exception& e) {
      fail(*s, "configure", &e);
    } catch (...) {
      fail(*s, "configure", nullptr);
    }
    const auto end = Clock::now();
    s->busy_seconds += std::chrono::duration<double>(end - start).count();
    trace(*s, "configure", -1, start, end, 0);
    if (s->failed) return false;
    if (!s->outbox->emitted.empty()) {
      s->outbox->emitted.clear();
      const std::logic_error e("emitted a message in configure(); emit in process() or finish()");
      fail(*s, "configure", &e);
      return false;
    }
  }
  return true;
}

// Calls produce() until the source has a buffered message or is exhausted.
bool Run::fillSource(Instance& s) {
  while (s.buffered.empty() && !s.exhausted && !s.failed) {
    const auto start = Clock::now();
    bool more = false;
    if (abandoned_) break;
    try {
      const CallScope call(s, "produce");
      more = s.source->produce();
    } catch (const std::exception& e) {
      fail(s, "produce", &e);
    } catch (...) {
      fail(s, "produce", nullptr);
    }
    const auto end = Clock::now();
    s.busy_seconds += std::chrono::duration<double>(end - start).count();
    trace(s, "produce", opened_, start, end, 0);
    if (s.failed) {
      s.outbox->emitted.clear();
      s.exhausted = true;
      break;
    }
    for (auto& [port, msg] : s.outbox->emitted) s.buffered.push_back({port, std::move(msg)});
    s.outbox->emitted.clear();
    if (!more) s.exhausted = true;
  }
  return !s.buffered.empty();
}

// Opens the next event: the earliest buffered source message. Returns false
// when every source is exhausted.
bool Run::openOne() {
  Instance* best = nullptr;
  for (Instance* s : sources_) {
    if (!fillSource(*s)) continue;
    if (best == nullptr || s->buffered.front().message->header.stamp <
                               best->buffered.front().message->header.stamp) {
      best = s;
    }
  }
  if (best == nullptr) return false;
  SourceItem item = std::move(best->buffered.front());
  best->buffered.pop_front();
  best->emitted++;
  if (options_.observe) options_.observe(best->index, item.port, item.message);
  std::lock_guard<std::mutex> lock(mutex_);
  const std::int64_t e = opened_;
  for (const Target& t : best->fanout[item.port]) {
    stages_[t.stage]->pending[e].push_back(Item{best->pos, 0, t.port, item.message});
  }
  opened_ = e + 1;
  return true;
}

std::int64_t Run::limitOf(const Instance& s) const {
  std::int64_t limit = opened_ - 1;
  for (int u : s.upstream) {
    const Instance& up = *stages_[u];
    if (!up.root) limit = std::min(limit, up.done);
  }
  return limit;
}

std::int64_t Run::slowestDone() const {
  std::int64_t slowest = opened_ - 1;
  for (const auto& s : stages_) {
    if (!s->root) slowest = std::min(slowest, s->done);
  }
  return slowest;
}

bool Run::allDone() const {
  return closed_ && slowestDone() >= opened_ - 1;
}

void Run::deliver(Instance& from, std::int64_t event,
                  std::vector<std::pair<int, MessagePtr>>& emitted) {
  std::int64_t seq = 0;
  for (auto& [port, msg] : emitted) {
    for (const Target& t : from.fanout[port]) {
      stages_[t.stage]->pending[event].push_back(Item{from.pos, seq, t.port, msg});
    }
    ++seq;
  }
  from.emitted += static_cast<std::int64_t>(emitted.size());
  emitted.clear();
}

bool Run::step(std::unique_lock<std::mutex>& lock) {
  if (abandoned_) return false;
  for (Instance* s : topo_) {
    if (s->root || s->busy) continue;
    const std::int64_t limit = limitOf(*s);
    if (s->done >= limit) continue;
    auto it = s->pending.begin();
    if (s->failed || it == s->pending.end() || it->first > limit) {
      // Nothing (or nothing that will be processed) up to `limit`: skip ahead.
      if (s->failed) s->pending.erase(s->pending.begin(), s->pending.upper_bound(limit));
      s->done = limit;
      cv_.notify_all();
      return true;
    }
    const std::int64_t event = it->first;
    std::vector<Item> items = std::move(it->second);
    s->pending.erase(it);
    s->busy = true;
    lock.unlock();

    std::sort(items.begin(), items.end(), [](const Item& a, const Item& b) {
      return a.upstream_pos != b.upstream_pos ? a.upstream_pos < b.upstream_pos : a.seq < b.seq;
    });
    const auto start = Clock::now();
    bool ok = true;
    const CallScope call(*s, "process");
    for (const Item& item : items) {
      try {
        s->stage->process(Input(item.port, item.message));
      } catch (const std::exception& e) {
        fail(*s, "process", &e);
        ok = false;
      } catch (...) {
        fail(*s, "process", nullptr);
        ok = false;
      }
      if (!ok) break;
      s->received++;
      s->received_on[item.port]++;
    }
    const auto end = Clock::now();
    s->busy_seconds += std::chrono::duration<double>(end - start).count();
    trace(*s, "process", event, start, end, t_thread_id);

    lock.lock();
    if (abandoned_) return false;
    if (ok) {
      deliver(*s, event, s->outbox->emitted);
    } else {
      s->outbox->emitted.clear();
    }
    s->done = event;
    s->busy = false;
    cv_.notify_all();
    return true;
  }
  return false;
}

void Run::workerLoop(int tid) {
  t_thread_id = tid;
  std::unique_lock<std::mutex> lock(mutex_);
  while (true) {
    if (step(lock)) continue;
    if (shutdown_) return;
    cv_.wait(lock);
  }
}

void Run::printProgress(bool final_line) {
  if (abandoned_) return;
  const auto now = Clock::now();
  if (!final_line && now - last_progress_ < std::chrono::milliseconds(250)) return;
  last_progress_ = now;
  double sum = 0.0;
  int known = 0;
  for (Instance* s : sources_) {
    const double p = s->source->progress();
    if (p >= 0.0) {
      sum += std::min(1.0, p);
      ++known;
    }
  }
  const double secs = std::chrono::duration<double>(now - t0_).count();
  if (known > 0) {
    std::fprintf(stderr, "\r[strata] %5.1f %%  %lld events  %.1f s", 100.0 * sum / known,
                 static_cast<long long>(opened_), secs);
  } else {
    std::fprintf(stderr, "\r[strata] %lld events  %.1f s", static_cast<long long>(opened_), secs);
  }
  if (final_line) std::fputc('\n', stderr);
  std::fflush(stderr);
}

void Run::openEvents() {
  std::vector<std::thread> workers;
  for (int i = 0; i < workers_; ++i) workers.emplace_back(&Run::workerLoop, this, i + 1);

  while (true) {
    if (abandoned_) break;
    if (failed_ || (options_.stop != nullptr && options_.stop->load())) {
      partial_ = true;
      break;
    }
    if (workers_ > 0) {
      // Back-pressure: do not read more than max_events_in_flight ahead.
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait(lock, [&] {
        return failed_ ||
               opened_ - slowestDone() <= static_cast<std::int64_t>(options_.max_events_in_flight);
      });
    }
    if (!openOne()) break;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      if (workers_ == 0) {
        while (step(lock)) {
        }
      } else {
        cv_.notify_all();
      }
    }
    if (options_.progress) printProgress(false);
  }

  std::unique_lock<std::mutex> lock(mutex_);
  closed_ = true;
  cv_.notify_all();
  if (workers_ == 0) {
    while (step(lock)) {
    }
  } else {
    cv_.wait(lock, [&] { return allDone(); });
    shutdown_ = true;
    cv_.notify_all();
    lock.unlock();
    for (auto& w : workers) w.join();
  }
  if (options_.progress) printProgress(true);
}

// Finish phase, in topological order: a stage first processes what upstream stages emitted
// while finishing, then finishes. On the calling thread, or on the watched run thread.
void Run::finishAll(std::size_t from, int generation) {
  const std::int64_t event = opened_;  // a last event that carries finish() output
  for (std::size_t k = from; k < topo_.size(); ++k) {
    Instance* s = topo_[k];
    std::unique_lock<std::mutex> lock(mutex_);
    if (generation != generation_) return;
    std::vector<Item> items;
    for (auto& [e, list] : s->pending) {
      for (auto& i : list) items.push_back(std::move(i));
    }
    s->pending.clear();
    lock.unlock();
    if (s->failed) continue;
    std::stable_sort(items.begin(), items.end(), [](const Item& a, const Item& b) {
      return a.upstream_pos != b.upstream_pos ? a.upstream_pos < b.upstream_pos : a.seq < b.seq;
    });
    const auto start = Clock::now();
    const char* what = "process";
    std::exception_ptr error;
    try {
      {
        const CallScope call(*s, "process");
        for (const Item& item : items) {
          s->stage->process(Input(item.port, item.message));
          s->received++;
          s->received_on[item.port]++;
        }
      }
      what = "finish";
      lock.lock();
      finishing_ = s;
      finish_start_ = Clock::now();
      lock.unlock();
      const CallScope call(*s, "finish");
      s->stage->finish();
    } catch (...) {
      error = std::current_exception();
    }
    lock.lock();
    // Abandoned while in the call: the watcher has failed this stage and moved on.
    if (generation != generation_) return;
    finishing_ = nullptr;
    lock.unlock();
    if (error) failWith(*s, what, error);
    const auto end = Clock::now();
    s->busy_seconds += std::chrono::duration<double>(end - start).count();
    trace(*s, "finish", event, start, end, 0);
    lock.lock();
    if (s->failed) {
      s->outbox->emitted.clear();
    } else {
      deliver(*s, event, s->outbox->emitted);
      s->finished = true;
    }
  }
}

void Run::failWith(Instance& s, const char* what, const std::exception_ptr& error) {
  try {
    std::rethrow_exception(error);
  } catch (const std::exception& e) {
    fail(s, what, &e);
  } catch (...) {
    fail(s, what, nullptr);
  }
}

std::string Run::describeCall(const Instance& s) const {
  const char* what = s.in_call.load();
  const Clock::time_point since{Clock::duration{s.call_start.load()}};
  return "stage '" + s.decl->id + "' (" + s.decl->type + ") in " +
         (what != nullptr ? what : "a call") + "() for " +
         formatSeconds(std::chrono::duration<double>(Clock::now() - since).count()) + " s";
}

void Run::abandonAll() {
  abandoned_ = true;
  partial_ = true;
  ++generation_;
  for (Instance* s : topo_) {
    if (s->in_call.load() != nullptr) abandoned_calls_.push_back(describeCall(*s));
  }
  spdlog::error("interrupted again: the run is abandoned");
}

bool Run::runWatched() {
  std::unique_lock<std::mutex> lock(mutex_);
  const int first = generation_;
  std::thread runner([this, first] {
    const bool ok = configureAll();
    {
      std::lock_guard<std::mutex> guard(mutex_);
      if (first == generation_) configured_ = ok;
    }
    if (ok) {
      openEvents();
      finishAll(0, first);
    }
    std::lock_guard<std::mutex> guard(mutex_);
    if (first == generation_) {
      body_done_ = true;
      cv_.notify_all();
    }
  });
  const auto timeout = std::chrono::duration<double>(options_.finish_timeout);
  while (!body_done_) {
    // A signal handler cannot notify a condition variable: poll the abandon flag.
    cv_.wait_for(lock, std::chrono::milliseconds(50));
    if (body_done_) break;
    if (options_.abandon != nullptr && options_.abandon->load()) {
      abandonAll();
      break;
    }
    if (options_.finish_timeout <= 0.0 || finishing_ == nullptr ||
        Clock::now() - finish_start_ < timeout) {
      continue;
    }
    // finish() over its time: fail the stage as if it had thrown, leave its thread, and go on
    // finishing the stages after it on a new one.
    Instance& s = *finishing_;
    finishing_ = nullptr;
    const int generation = ++generation_;
    abandoned_calls_.push_back(describeCall(s));
    runner.detach();
    detached_ = true;
    lock.unlock();
    const RuntimeError e("did not return within " + formatSeconds(options_.finish_timeout) +
                         " s (the finish timeout, strata run --finish-timeout); abandoned, its "
                         "outputs are not written, the other stages still finish");
    fail(s, "finish", &e);
    lock.lock();
    const std::size_t next = static_cast<std::size_t>(s.pos) + 1;
    runner = std::thread([this, generation, next] {
      finishAll(next, generation);
      std::lock_guard<std::mutex> guard(mutex_);
      if (generation == generation_) {
        body_done_ = true;
        cv_.notify_all();
      }
    });
  }
  if (body_done_) {
    lock.unlock();
    runner.join();
    lock.lock();
  } else {
    runner.detach();
    detached_ = true;
  }
  return configured_;
}

void Run::writeTrace() {
  const std::lock_guard<std::mutex> trace_lock(trace_mutex_);
  nlohmann::json events = nlohmann::json::array();
  events.push_back({{"name", "process_name"}, {"ph", "M"}, {"pid", 1}, {"tid", 0},
                    {"args", {{"name", "strata run " + pipeline_.doc.name}}}});
  for (int t = 0; t <= workers_; ++t) {
    events.push_back({{"name", "thread_name"}, {"ph", "M"}, {"pid", 1}, {"tid", t},
                      {"args", {{"name", t == 0 ? std::string("main") :
                                                  "worker " + std::to_string(t)}}}});
  }
  for (const TraceEvent& ev : trace_) {
    nlohmann::json j = {{"name", ev.name}, {"cat", ev.what}, {"ph", "X"}, {"pid", 1},
                        {"tid", ev.tid},   {"ts", ev.ts_us}, {"dur", ev.dur_us}};
    if (ev.event >= 0) j["args"] = {{"event", ev.event}, {"call", ev.what}};
    events.push_back(std::move(j));
  }
  const nlohmann::json doc = {{"traceEvents", std::move(events)}, {"displayTimeUnit", "ms"}};
  const std::filesystem::path file = options_.trace_file;
  std::filesystem::path tmp = file;
  tmp += ".tmp";
  {
    std::ofstream out(tmp);
    out << doc.dump();
    if (!out) {
      spdlog::error("cannot write trace file {}", file.string());
      return;
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, file, ec);
  if (ec) spdlog::error("cannot write trace file {}: {}", file.string(), ec.message());
}

RunResult Run::execute() {
  t0_ = Clock::now();
  tracing_ = !options_.trace_file.empty();
  workers_ = options_.threads > 1 ? options_.threads : 0;
  RunResult result;
  const bool created = instantiate();
  bool configured = false;
  if (created && (options_.abandon != nullptr || options_.finish_timeout > 0.0)) {
    configured = runWatched();
  } else if (created) {
    configured = configureAll();
    if (configured) {
      openEvents();
      finishAll(0, generation_);
    }
  }
  if (options_.stop != nullptr && options_.stop->load()) partial_ = true;
  if (configured && exit_code_ == 0 && !detached_) {
    // A required input that stayed silent for a whole run usually means a wrong wire or topic.
    for (const auto& s : stages_) {
      if (!s) continue;
      const auto& inputs = s->type->spec.inputs;
      for (std::size_t p = 0; p < inputs.size(); ++p) {
        if (inputs[p].required && s->received_on[p] == 0) {
          spdlog::warn("stage '{}' ({}): required input '{}' received no message in this run",
                       s->decl->id, s->decl->type, inputs[p].name);
        }
      }
    }
  }

  {
    std::lock_guard<std::mutex> lock(error_mutex_);
    result.exit_code = exit_code_;
    result.error = error_;
  }
  std::unique_lock<std::mutex> lock(mutex_);
  result.partial = partial_;
  result.events = opened_;
  result.wall_seconds = std::chrono::duration<double>(Clock::now() - t0_).count();
  result.abandoned = detached_;
  result.abandoned_calls = abandoned_calls_;
  for (Instance* s : topo_) {
    if (!s->finished) result.unfinished.push_back(s->decl->id);
  }
  lock.unlock();
  for (const auto& s : stages_) {
    if (!s) continue;
    StageStats st;
    st.id = s->decl->id;
    st.type = s->decl->type;
    // A stage still inside a call (abandoned) is not read: its thread may be writing.
    if (const char* call = s->in_call.load(); call != nullptr) {
      st.abandoned_in = call;
      result.stages.push_back(std::move(st));
      continue;
    }
    st.received = s->received;
    st.emitted = s->emitted;
    st.busy_seconds = s->busy_seconds;
    if (s->context) {
      st.counters = s->context->counterValues();
      st.metrics = s->context->metricValues();
    }
    if (s->source != nullptr && configured) {
      try {
        st.summary = s->source->summary();
      } catch (const std::exception& e) {
        spdlog::warn("stage '{}': summary() failed: {}", st.id, e.what());
      } catch (...) {
        spdlog::warn("stage '{}': summary() failed with a non-standard exception", st.id);
      }
    }
    result.stages.push_back(std::move(st));
  }
  if (tracing_) writeTrace();
  // Stages are destroyed here, before the registry could drop their libraries; not when a
  // thread was left inside one (the caller ends the process).
  if (!detached_) {
    for (auto& s : stages_) {
      if (s) s->stage.reset();
    }
  }
  return result;
}

}  // namespace

RunResult runPipeline(const ResolvedPipeline& pipeline, const RunOptions& options) {
  auto run = std::make_unique<Run>(pipeline, options);
  RunResult result = run->execute();
  // A thread left inside a stage still refers to the run: it lives until the process ends.
  if (result.abandoned) static_cast<void>(run.release());
  return result;
}

std::string formatSummary(const RunResult& result) {
  std::size_t id_w = 5, type_w = 4;
  for (const auto& s : result.stages) {
    id_w = std::max(id_w, s.id.size());
    type_w = std::max(type_w, s.type.size());
  }
  std::ostringstream out;
  char line[512];
  std::snprintf(line, sizeof line, "%-*s  %-*s  %10s  %10s  %9s  %s\n", static_cast<int>(id_w),
                "stage", static_cast<int>(type_w), "type", "received", "emitted", "busy [s]",
                "counters");
  out << line;
  for (const auto& s : result.stages) {
    std::string counters;
    if (!s.abandoned_in.empty()) counters = "(abandoned in " + s.abandoned_in + "(): not counted)";
    for (const auto& [k, v] : s.counters) {
      if (!counters.empty()) counters += ", ";
      counters += k + "=" + std::to_string(v);
    }
    std::snprintf(line, sizeof line, "%-*s  %-*s  %10lld  %10lld  %9.3f  %s\n",
                  static_cast<int>(id_w), s.id.c_str(), static_cast<int>(type_w), s.type.c_str(),
                  static_cast<long long>(s.received), static_cast<long long>(s.emitted),
                  s.busy_seconds, counters.c_str());
    out << line;
  }
  std::snprintf(line, sizeof line, "%lld events in %.3f s%s\n",
                static_cast<long long>(result.events), result.wall_seconds,
                result.partial ? " (partial: the run ended early)" : "");
  out << line;
  return out.str();
}

}  // namespace strata::runtime
