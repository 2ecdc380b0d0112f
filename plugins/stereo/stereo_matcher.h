// Stereo block matching: the first step of the depth path of Lin et al. (JISE 2012), section 3.1
// ("the disparity map is computed by block matching"), on OpenCV's StereoBM and StereoSGBM
// (https://docs.opencv.org/4.x/d9/dba/classcv_1_1StereoBM.html,
// https://docs.opencv.org/4.x/d2/d85/classcv_1_1StereoSGBM.html).
//
// Contract
// - StereoMatcherOptions holds OpenCV's parameters under OpenCV's names and meaning, plus two of
//   ours that turn disparity into depth: min_disparity_px and max_depth.
// - StereoMatcher's constructor checks what a JSON schema cannot (num_disparities a positive
//   multiple of 16, odd block and pre-filter sizes, BM's block_size in [5, 255], P2 > P1) and
//   throws strata::InputError naming the param; nothing else throws there.
// - compute() takes a rectified pair (both "mono8", same size, rows `step` bytes apart, the
//   calibration's width x height, fx > 0, baseline > 0); anything else is a strata::RuntimeError
//   that says what is wrong. It returns:
//   - disparity: OpenCV's fixed-point result divided by 16 (pixels, left image), NaN where
//     OpenCV reports no match (its marker (min_disparity - 1) * 16: border, texture, uniqueness,
//     left-right check, speckles);
//   - depth: fx * baseline / disparity along the optical axis (metres), NaN where the
//     disparity is NaN, below min_disparity_px, or gives a depth beyond max_depth (far points
//     rest on a pixel or two of disparity and their error grows with depth squared, paper
//     eq. (8)); intrinsics = calibration.left, calibration copied;
//   - the number of valid disparities and valid depths.
//   Headers (stamp, frame id) are copied from the frame.
// - A matcher keeps its OpenCV object between frames (no per-frame allocation of the matcher);
//   it is not thread-safe. cv::setNumThreads() decides how many threads OpenCV uses.
#pragma once

#include <cstddef>
#include <memory>
#include <opencv2/calib3d.hpp>
#include <string>

#include "strata/messages.h"

namespace strata::stereo {

enum class StereoAlgorithm { kBM, kSGBM };

// StereoSGBM's modes: MODE_SGBM (5 directions), MODE_HH (full 8 directions), MODE_SGBM_3WAY,
// MODE_HH4.
enum class SgbmMode { kSgbm, kHH, kSgbm3Way, kHH4 };

struct StereoMatcherOptions {
  StereoAlgorithm algorithm = StereoAlgorithm::kBM;
  int num_disparities = 64;       // search range, a positive multiple of 16
  int block_size = 15;            // odd; BM: 5..255
  int min_disparity = 0;          // smallest disparity searched
  int texture_threshold = 10;     // BM only: minimum summed |x-gradient| in the block
  int uniqueness_ratio = 15;      // percent margin of the best cost over the second best
  int speckle_window_size = 100;  // speckle filter: largest blob removed, pixels; 0 = off
  // Largest disparity step inside one blob. As OpenCV applies it: BM compares the /16 fixed-point
  // values directly (32 = 2 px), SGBM multiplies it by 16 first (2 = 2 px).
  int speckle_range = 32;
  int disp12_max_diff = 1;          // left-right check tolerance, pixels; negative = off
  int pre_filter_cap = 31;          // clip of the pre-filtered image, 1..63
  int pre_filter_size = 9;          // BM only: odd, 5..255
  int p1 = 0;                       // SGBM only: smoothness penalty of +-1 px steps; 0 = 8*bs^2
  int p2 = 0;                       // SGBM only: penalty of larger steps; 0 = 32*bs^2
  SgbmMode mode = SgbmMode::kSgbm;  // SGBM only
  double min_disparity_px = 1.0;    // depth only from disparities >= this, pixels
  double max_depth = 10.0;          // depth beyond this is NaN, metres
};

// The default options of each algorithm (OpenCV's recommended values for SGBM: block 5,
// uniqueness 10, speckle range 2).
StereoMatcherOptions defaultOptions(StereoAlgorithm algorithm);

// P1 and P2 as OpenCV will use them (OpenCV's recommended 8 * cn * bs^2 and 32 * cn * bs^2 for
// grey images, cn = 1, where the options say 0).
int effectiveP1(const StereoMatcherOptions& o);
int effectiveP2(const StereoMatcherOptions& o);

struct StereoResult {
  std::shared_ptr<msg::DisparityImage> disparity;
  std::shared_ptr<msg::DepthImage> depth;
  std::size_t valid_disparities = 0;
  std::size_t valid_depths = 0;
};

class StereoMatcher {
 public:
  explicit StereoMatcher(const StereoMatcherOptions& options);

  StereoResult compute(const msg::StereoFrame& frame);

  const StereoMatcherOptions& options() const { return options_; }

 private:
  StereoMatcherOptions options_;
  cv::Ptr<cv::StereoMatcher> matcher_;
  cv::Mat raw_;  // CV_16S fixed-point disparity, reused between frames
};

// Depth along the optical axis from a disparity image: fx * baseline / d for d >= min_disparity_px
// (and > 0) with a result <= max_depth, NaN elsewhere. Returns the number of valid depths.
std::size_t disparityToDepth(const msg::DisparityImage& disparity, double fx, double baseline,
                             double min_disparity_px, double max_depth, msg::DepthImage* depth);

}  // namespace strata::stereo
