// `strata sweep`: runs a sweep file's points, N at a time, one process per point, and keeps
// every run's result in DIR/sweep.db and DIR/sweep.csv (docs/sweeps.md).
//
//   strata sweep SWEEP.yaml --out DIR [-j N]     validate, render scenes, run what is missing
//   strata sweep SWEEP.yaml --validate           every check of the above; runs and writes nothing
//   strata sweep SWEEP.yaml --out DIR --plan     the same up to the runs; then one command per
//                                                missing point in DIR/plan.txt (GNU parallel)
//                                                and DIR/plan.slurm (a Slurm job array)
//   strata sweep --point KEY --out DIR           run one planned point (what plan.txt holds)
//   strata sweep --collect DIR...                merge the points' results into DIR/sweep.db
#pragma once

#include <atomic>
#include <string>
#include <vector>

#include "plugin_registry.h"

namespace strata::sweep {

struct SweepArgs {
  std::string file;                  // the sweep file (not with --point / --collect)
  std::string out_dir;
  int jobs = 1;
  bool plan = false;
  bool validate = false;             // check every point, print the count, run and write nothing
  std::string point;                 // --point KEY
  std::vector<std::string> collect;  // --collect DIR...
  bool retry_failed = false;         // also re-run points recorded as failed
  bool report = true;                // write DIR/report.html (strata report) at the end
  bool progress = false;             // rewrite one progress line (a terminal) or print lines
  bool tty = false;
  std::atomic<bool>* stop = nullptr;
  const std::atomic<bool>* abandon = nullptr;  // a second Ctrl-C: forwarded to the runs
  double finish_timeout = 600.0;               // RunOptions::finish_timeout of each point
};

// Exit codes as strata's: 0 every point ok, 1 a point failed (its row says why), 2 bad input
// (nothing ran), 130 interrupted (the database holds every point that finished).
int runSweep(const SweepArgs& args, const runtime::PluginRegistry& registry);

}  // namespace strata::sweep
