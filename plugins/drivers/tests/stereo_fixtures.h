// Helpers for the stereo and dataset tests: temporary folders, calibration files and synthetic
// stereo sequences written with OpenCV.
#pragma once

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <vector>

namespace strata::testing {

namespace fs = std::filesystem;

// A fresh folder under the system temp dir, removed with everything in it on destruction.
class TempDir {
 public:
  explicit TempDir(const std::string& tag) {
    static int n = 0;
    path_ = fs::temp_directory_path() /
            ("strata_" + tag + "_" + std::to_string(getpid()) + "_" + std::to_string(n++));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const { return path_; }
  fs::path operator/(const std::string& name) const { return path_ / name; }

 private:
  fs::path path_;
};

inline void writeText(const fs::path& file, const std::string& text) {
  fs::create_directories(file.parent_path());
  std::ofstream(file, std::ios::binary) << text;
}

inline std::string readText(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The lines of a valid calibration.yaml (1-based line numbers in the comments), so that a
// test can replace one line and know which line the error must name.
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

// Writes the calibration with line `replace.first` (1-based) replaced by the given text.
inline void writeCalibration(const fs::path& file, std::map<int, std::string> replace = {},
                             int width = 640, int height = 480) {
  std::vector<std::string> lines = calibrationLines(width, height);
  std::string text;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const auto it = replace.find(static_cast<int>(i + 1));
    text += (it == replace.end() ? lines[i] : it->second) + "\n";
  }
  writeText(file, text);
}

// A textured grey image that differs per frame and side, so content checks are meaningful.
inline cv::Mat syntheticImage(int width, int height, int frame, int side) {
  cv::Mat m(height, width, CV_8UC1);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      m.at<std::uint8_t>(y, x) =
          static_cast<std::uint8_t>((x * 3 + y * 7 + frame * 11 + side * 5) % 256);
    }
  }
  return m;
}

inline std::string frameFile(int frame, const char* side) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%06d_%s.png", frame, side);
  return buf;
}

// A stereo sequence of `n` synthetic grey frames, stamps start + i * step seconds written with
// `times` when given (one line per frame), calibration.yaml inside unless `calibration` is
// false.
inline void writeSequence(const fs::path& folder, int n, int width, int height,
                          const std::vector<std::string>& times = {}, bool calibration = true) {
  fs::create_directories(folder);
  std::string t;
  for (int i = 0; i < n; ++i) {
    cv::imwrite((folder / frameFile(i, "left")).string(), syntheticImage(width, height, i, 0));
    cv::imwrite((folder / frameFile(i, "right")).string(), syntheticImage(width, height, i, 1));
    if (times.empty()) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.1f\n", 100.0 + 0.1 * i);
      t += buf;
    }
  }
  for (const std::string& line : times) t += line + "\n";
  writeText(folder / "times.txt", t);
  if (calibration) writeCalibration(folder / "calibration.yaml", {}, width, height);
}

}  // namespace strata::testing
