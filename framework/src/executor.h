// Executor: instantiates the stages of a resolved pipeline and runs them.
//
// Scheduling model (deterministic by construction):
//   - Sources are merged by the stamp of their next message (ties: file order).
//     Each source message opens an *event* e = 0, 1, 2, ...
//   - A stage processes the inputs of event e only after every stage upstream
//     of it has finished event e, and it processes them in a fixed order:
//     by upstream stage (topological order), then by emission order. So every
//     stage sees exactly the same sequence of inputs whatever the thread count.
//   - After the last event, stages finish in topological order; what finish()
//     emits is delivered downstream before the downstream stages finish.
//   - With threads > 1, different stages work on different events at the same
//     time (pipelining); a stage never runs concurrently with itself. Sources
//     are read on the calling thread, at most `max_events_in_flight` ahead of
//     the slowest stage.
//
// Stopping: request_stop (e.g. from SIGINT) ends the sources; everything already
// read is processed and every stage finishes, so maps are still written, and
// the result is marked partial. An exception in a stage stops the run the same
// way, skips that stage's finish(), and makes the exit code 1 (2 for InputError).
//
// Watching (RunOptions::abandon or finish_timeout set): the run goes on a thread of its own
// and the calling thread watches it. A finish() over the timeout is abandoned like a throw
// (the rest still finish); `abandon` ends the run at once, naming the stages caught in a call.
// Either way RunResult::abandoned tells the caller that a thread is still inside a stage.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pipeline.h"
#include "strata/message.h"

namespace strata::runtime {

struct RunOptions {
  int threads = 1;                      // 1: everything on the calling thread
  std::filesystem::path out_dir;        // relative output paths land here; empty: cwd
  std::filesystem::path trace_file;     // Chrome trace-event JSON; empty: none
  bool progress = false;                // progress line on stderr
  std::atomic<bool>* stop = nullptr;    // set to request a clean stop
  // Set to abandon the run at once (a second Ctrl-C): the stage calls under way are left on
  // their threads, nothing more is processed or finished, and runPipeline returns.
  const std::atomic<bool>* abandon = nullptr;
  // The longest one stage's finish() may run, in seconds. Past it the stage is abandoned: it
  // fails (exit 1), its thread is left running, and the stages after it still finish, with
  // their outputs marked partial. 0: no limit.
  double finish_timeout = 0.0;
  std::size_t max_events_in_flight = 256;
  // Called on the calling thread for every message a source emits, before it
  // is delivered (strata info). With observe set, every output port counts as
  // connected, so sources emit everything they can.
  std::function<void(int stage, int port, const MessagePtr& message)> observe;
};

struct StageStats {
  std::string id;
  std::string type;
  std::int64_t received = 0;  // messages processed
  std::int64_t emitted = 0;
  double busy_seconds = 0.0;  // time inside configure/process/finish
  std::map<std::string, std::int64_t> counters;
  std::map<std::string, double> metrics;  // StageContext::metric
  nlohmann::json summary;  // Source::summary() after configure; null for other stages
  std::string abandoned_in;  // the call it was left in ("finish"); then the counts are not read
};

struct RunResult {
  int exit_code = 0;  // 0 ok, 1 runtime failure, 2 bad input
  bool partial = false;
  std::string error;  // first failure, naming the stage
  std::int64_t events = 0;
  double wall_seconds = 0.0;
  std::vector<StageStats> stages;  // in pipeline file order
  // Stages that did not finish: failed, abandoned, or not reached (ids, topological order).
  std::vector<std::string> unfinished;
  // A stage call was abandoned (finish_timeout, abandon) and may still be running on a thread
  // of this process, inside the stage's library. Report, then end the process with std::_Exit:
  // returning from main would unload libraries and destroy statics under that thread.
  bool abandoned = false;
  std::vector<std::string> abandoned_calls;  // "stage 'x' (type) in finish() for 5.0 s"
};

RunResult runPipeline(const ResolvedPipeline& pipeline, const RunOptions& options);

// Writes a run summary table (per stage: messages, time, counters) to `out`.
std::string formatSummary(const RunResult& result);

}  // namespace strata::runtime
