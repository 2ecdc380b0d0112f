// `strata sim SCENE OUT_DIR`: renders a dataset folder from a scene file (see sim.cpp).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace strata::cli {

struct SimArgs {
  std::string scene;
  std::string out_dir;
  std::optional<std::uint64_t> seed;  // overrides the scene's seed
  std::vector<std::string> sets;      // --set KEY=VALUE, applied in order (sim::loadScene)
  bool force = false;                 // replace a non-empty OUT_DIR that is not sim output
  bool progress = false;              // a progress line on stderr
  int threads = 0;                    // 0: one per core
};

// Loads, checks and renders the scene. Returns the exit code; a bad scene file, --set flag or
// OUT_DIR throws strata::InputError (exit 2 in main), a failure while writing std::exception
// (exit 1).
int runSim(const SimArgs& args);

}  // namespace strata::cli
