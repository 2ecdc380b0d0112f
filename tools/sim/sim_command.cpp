// strata sim SCENE OUT_DIR: the simulator (tools/sim) behind a command. The scene, with the
// --set flags applied, is checked completely before anything is written (one error line with
// FILE:LINE:COL or the --set flag, exit 2); then the dataset is rendered into a temporary folder
// that replaces OUT_DIR at the end, with a progress line on a terminal and a one-line summary on
// stderr. A scene with a calibration: section renders a capture (writer.h, capture.h).
#include "sim_command.h"

#include <cinttypes>
#include <cstdio>

#include "scene.h"
#include "writer.h"

namespace strata::cli {

int runSim(const SimArgs& args) {
  sim::Scene scene = sim::loadScene(args.scene, args.sets);
  if (args.seed) scene.seed = *args.seed;
  for (const auto& w : sim::unseenBoxes(scene)) {
    std::fprintf(stderr, "strata: warning: %s: %s\n", args.scene.c_str(), w.c_str());
  }
  sim::WriteOptions options;
  options.force = args.force;
  options.threads = args.threads;
  if (args.progress) {
    options.progress = [](const std::string& phase, std::size_t done, std::size_t total) {
      std::fprintf(stderr, "\rsim: %s %zu/%zu   ", phase.c_str(), done, total);
      std::fflush(stderr);
    };
  }
  const sim::WriteSummary s = sim::writeDataset(scene, args.out_dir, options);
  if (args.progress) std::fprintf(stderr, "\r\033[K");
  if (scene.calibration.present) {
    std::fprintf(stderr,
                 "sim: %s (seed %" PRIu64
                 ") -> %s: capture of %zu board poses, %zu scans, %zu stereo frames, %.1f s "
                 "simulated, %.1f MB, %.1f s\n",
                 scene.name.c_str(), scene.seed, args.out_dir.c_str(), s.frames, s.scans, s.frames,
                 s.duration, static_cast<double>(s.bytes) / 1e6, s.seconds);
    return 0;
  }
  std::fprintf(stderr,
               "sim: %s (seed %" PRIu64
               ") -> %s: %zu scans, %zu stereo frames, %.1f s "
               "simulated, %.1f MB, %.1f s\n",
               scene.name.c_str(), scene.seed, args.out_dir.c_str(), s.scans, s.frames, s.duration,
               static_cast<double>(s.bytes) / 1e6, s.seconds);
  return 0;
}

}  // namespace strata::cli
