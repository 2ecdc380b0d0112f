// `strata info FILE`: summarises a log, bag or dataset folder (see info.cpp).
#pragma once

#include <atomic>
#include <filesystem>
#include <string>
#include <vector>

#include "plugin_registry.h"

namespace strata::cli {

struct InfoArgs {
  std::string file;
  std::string driver;             // empty: chosen by the drivers' file probes (file_probe.h)
  std::vector<std::string> sets;  // driver params, "key=value"
  bool json = false;
  bool progress = false;
  std::atomic<bool>* stop = nullptr;
};

// Plays the file through its driver and prints what it holds. Returns the exit code.
int runInfo(const InfoArgs& args, const runtime::PluginRegistry& registry);

}  // namespace strata::cli
