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

#include "calibration_fixture.h"  // tests/support: calibrationLines(), writeCalibration()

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
