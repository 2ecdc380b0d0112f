// A valid calibration.yaml (docs/formats.md), one key per line, for the tests of its reader
// (formats/tests) and of the drivers that load it (plugins/drivers/tests): a test replaces line
// N (1-based) and knows which line the error must name.
#pragma once

#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

namespace strata::testing {

inline std::vector<std::string> calibrationLines(int width = 640, int height = 480) {
  return {
      "camera:",                                    // 1
      "  width: " + std::to_string(width),          // 2
      "  height: " + std::to_string(height),        // 3
      "  fx: 554.256",                              // 4
      "  fy: 554.25",                               // 5
      "  cx: 319.5",                                // 6
      "  cy: 239.5",                                // 7
      "  baseline: 0.12",                           // 8
      "laser_to_camera:",                           // 9
      "  rotation: [0, 0, 1, -1, 0, 0, 0, -1, 0]",  // 10
      "  translation: [0.05, -0.01, 0.23]",         // 11
      "laser_height: 0.2",                          // 12
  };
}

// Writes the calibration with each line `replace` names (1-based) replaced by its text.
inline void writeCalibration(const std::filesystem::path& file,
                             const std::map<int, std::string>& replace = {}, int width = 640,
                             int height = 480) {
  const std::vector<std::string> lines = calibrationLines(width, height);
  std::string text;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const auto it = replace.find(static_cast<int>(i + 1));
    text += (it == replace.end() ? lines[i] : it->second) + "\n";
  }
  if (!file.parent_path().empty()) std::filesystem::create_directories(file.parent_path());
  std::ofstream(file, std::ios::binary) << text;
}

}  // namespace strata::testing
