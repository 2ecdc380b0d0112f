// StereoSequence: the index of a stereo sequence folder (docs/formats.md), and lazy reading of
// its frames.
//
// Contract
// - The constructor indexes the folder and checks everything that does not need decoding;
//   each problem is a strata::InputError naming the file (and line for times.txt):
//   - the folder or FOLDER/times.txt is missing;
//   - a times.txt line that is not one decimal stamp in seconds ("FILE:LINE: ..."); blank
//     lines are allowed only after the last stamp; exponents ("1.037359e-01", as KITTI
//     writes) are accepted; stamps become int64 ns with exact decimal rounding at the ninth
//     decimal (strata/formats/time_text.h), so "0.1" is exactly 100000000 ns;
//   - a stamp earlier than the line before (equal stamps are allowed);
//   - a frame with a stamp but no left or right image, an image whose frame has no stamp,
//     or a *_left.png / *_right.png whose name is not six digits;
//   - an image that is not a PNG (checked from its header), is not 8-bit, whose left and
//     right sizes differ, or whose size differs from frame 0's.
//   Other files (calibration.yaml, disparity/, notes) are ignored.
// - Only PNG headers are read up front (a few bytes a file); read() decodes one frame, so
//   a long sequence never sits in memory. A frame that does not decode is an InputError
//   naming the file.
// - read() returns 8-bit images: grey (colour converted with cv::cvtColor, BGR weights) or,
//   with `color`, 3-channel BGR (grey images replicated), so one stream has one encoding.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "strata/formats/calibration_yaml.h"
#include "strata/message.h"
#include "strata/messages.h"

namespace strata::drivers {

class StereoSequence {
 public:
  explicit StereoSequence(const std::filesystem::path& folder);

  std::size_t size() const { return stamps_.size(); }
  Time stamp(std::size_t frame) const { return stamps_.at(frame); }
  const std::vector<Time>& stamps() const { return stamps_; }
  std::filesystem::path leftPath(std::size_t frame) const;
  std::filesystem::path rightPath(std::size_t frame) const;
  const std::filesystem::path& folder() const { return folder_; }
  std::filesystem::path timesPath() const { return folder_ / "times.txt"; }
  // Size of every image (0 x 0 for an empty sequence).
  std::uint32_t width() const { return width_; }
  std::uint32_t height() const { return height_; }

  // Throws InputError naming frame 0's left image and the calibration file if the images'
  // size is not the calibration's width x height.
  void checkSize(const formats::Calibration& calibration) const;

  // Decodes frame `frame` into 8-bit grey (or BGR with `color`) images.
  void read(std::size_t frame, bool color, cv::Mat& left, cv::Mat& right) const;

 private:
  std::filesystem::path folder_;
  std::vector<Time> stamps_;
  std::uint32_t width_ = 0, height_ = 0;
};

// The file that holds a sequence's calibration: `given` when not empty (an error if it does
// not exist), else FOLDER/calibration.yaml, else FOLDER/../calibration.yaml (a dataset's),
// else an InputError naming both places looked at.
std::filesystem::path findCalibration(const std::filesystem::path& folder,
                                      const std::filesystem::path& given);

// A copy of an 8-bit cv::Mat as a message image: "mono8" (1 channel) or "bgr8" (3 channels),
// rows packed (step = width * channels).
msg::Image toImage(const cv::Mat& mat);

// Frame `frame` of `sequence` as a message: frame id "camera", stamp from times.txt.
std::shared_ptr<msg::StereoFrame> makeStereoFrame(const StereoSequence& sequence, std::size_t frame,
                                                  bool color,
                                                  const msg::StereoCalibration& calibration);

// Which frames a player emits: start, start + stride, ... , at most max_frames of them
// (negative: no limit). InputError if start is past the end of a non-empty sequence or
// stride < 1.
std::vector<std::size_t> selectFrames(std::size_t size, std::int64_t start, std::int64_t stride,
                                      std::int64_t max_frames);

}  // namespace strata::drivers
