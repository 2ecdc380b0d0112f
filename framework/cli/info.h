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
  std::string driver;             // empty: chosen from the file (detectDriver)
  std::vector<std::string> sets;  // driver params, "key=value"
  bool json = false;
  bool progress = false;
  std::atomic<bool>* stop = nullptr;
};

// The driver stage type that reads `path`: driver.rosbag for a ROS bag 2.0,
// driver.dataset or driver.stereo_sequence for a folder, driver.carmen for any
// other file. Throws InputError for a path it cannot place.
std::string detectDriver(const std::filesystem::path& path);

// Plays the file through its driver and prints what it holds. Returns the exit code.
int runInfo(const InfoArgs& args, const runtime::PluginRegistry& registry);

}  // namespace strata::cli
