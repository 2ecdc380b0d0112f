#include "stereo_matcher.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "strata/error.h"

namespace strata::stereo {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

[[noreturn]] void badParam(const std::string& name, int value, const std::string& why) {
  throw InputError("param '" + name + "' (" + std::to_string(value) + ") " + why);
}

void checkOptions(const StereoMatcherOptions& o) {
  const bool bm = o.algorithm == StereoAlgorithm::kBM;
  if (o.num_disparities <= 0 || o.num_disparities % 16 != 0) {
    badParam("num_disparities", o.num_disparities,
             "must be a positive multiple of 16 (OpenCV's stereo matchers search in steps of 16)");
  }
  if (o.block_size % 2 == 0) badParam("block_size", o.block_size, "must be odd");
  if (bm && (o.block_size < 5 || o.block_size > 255)) {
    badParam("block_size", o.block_size, "must be in [5, 255] for StereoBM");
  }
  if (!bm && o.block_size < 1) badParam("block_size", o.block_size, "must be at least 1");
  if (bm && (o.pre_filter_size % 2 == 0 || o.pre_filter_size < 5 || o.pre_filter_size > 255)) {
    badParam("pre_filter_size", o.pre_filter_size, "must be odd and in [5, 255]");
  }
  if (o.pre_filter_cap < 1 || o.pre_filter_cap > 63) {
    badParam("pre_filter_cap", o.pre_filter_cap, "must be in [1, 63]");
  }
  if (!bm) {
    const int p1 = effectiveP1(o), p2 = effectiveP2(o);
    if (p2 <= p1) {
      throw InputError("param 'P2' (" + std::to_string(p2) + (o.p2 == 0 ? ", from 0" : "") +
                       ") must be greater than 'P1' (" + std::to_string(p1) +
                       (o.p1 == 0 ? ", from 0" : "") + ")");
    }
  }
  if (!(o.max_depth > 0.0)) throw InputError("param 'max_depth' must be positive");
}

int cvMode(SgbmMode m) {
  switch (m) {
    case SgbmMode::kHH:
      return cv::StereoSGBM::MODE_HH;
    case SgbmMode::kSgbm3Way:
      return cv::StereoSGBM::MODE_SGBM_3WAY;
    case SgbmMode::kHH4:
      return cv::StereoSGBM::MODE_HH4;
    case SgbmMode::kSgbm:
    default:
      return cv::StereoSGBM::MODE_SGBM;
  }
}

void checkImage(const msg::Image& img, const char* which) {
  if (img.encoding != "mono8") {
    throw RuntimeError(std::string("stereo frame: ") + which + " image has encoding '" +
                       img.encoding + "', expected mono8 (8-bit grey)");
  }
  if (img.width == 0 || img.height == 0) {
    throw RuntimeError(std::string("stereo frame: ") + which + " image is empty");
  }
  if (img.step < img.width ||
      img.data.size() < static_cast<std::size_t>(img.step) * (img.height - 1) + img.width) {
    throw RuntimeError(std::string("stereo frame: ") + which + " image buffer (" +
                       std::to_string(img.data.size()) + " bytes, step " +
                       std::to_string(img.step) + ") is too small for " +
                       std::to_string(img.width) + " x " + std::to_string(img.height));
  }
}

cv::Mat wrap(const msg::Image& img) {
  // OpenCV only reads the pixels; the const_cast never leads to a write.
  return cv::Mat(static_cast<int>(img.height), static_cast<int>(img.width), CV_8UC1,
                 const_cast<std::uint8_t*>(img.data.data()), img.step);
}

}  // namespace

StereoMatcherOptions defaultOptions(StereoAlgorithm algorithm) {
  StereoMatcherOptions o;
  o.algorithm = algorithm;
  if (algorithm == StereoAlgorithm::kSGBM) {
    o.block_size = 5;
    o.uniqueness_ratio = 10;
    o.speckle_range = 2;
  }
  return o;
}

int effectiveP1(const StereoMatcherOptions& o) {
  return o.p1 != 0 ? o.p1 : 8 * o.block_size * o.block_size;
}
int effectiveP2(const StereoMatcherOptions& o) {
  return o.p2 != 0 ? o.p2 : 32 * o.block_size * o.block_size;
}

StereoMatcher::StereoMatcher(const StereoMatcherOptions& options) : options_(options) {
  checkOptions(options_);
  const StereoMatcherOptions& o = options_;
  if (o.algorithm == StereoAlgorithm::kBM) {
    cv::Ptr<cv::StereoBM> bm = cv::StereoBM::create(o.num_disparities, o.block_size);
    bm->setMinDisparity(o.min_disparity);
    bm->setTextureThreshold(o.texture_threshold);
    bm->setUniquenessRatio(o.uniqueness_ratio);
    bm->setSpeckleWindowSize(o.speckle_window_size);
    bm->setSpeckleRange(o.speckle_range);
    bm->setDisp12MaxDiff(o.disp12_max_diff);
    bm->setPreFilterCap(o.pre_filter_cap);
    bm->setPreFilterSize(o.pre_filter_size);
    matcher_ = bm;
  } else {
    matcher_ = cv::StereoSGBM::create(o.min_disparity, o.num_disparities, o.block_size,
                                      effectiveP1(o), effectiveP2(o), o.disp12_max_diff,
                                      o.pre_filter_cap, o.uniqueness_ratio, o.speckle_window_size,
                                      o.speckle_range, cvMode(o.mode));
  }
}

StereoResult StereoMatcher::compute(const msg::StereoFrame& frame) {
  checkImage(frame.left, "left");
  checkImage(frame.right, "right");
  if (frame.left.width != frame.right.width || frame.left.height != frame.right.height) {
    throw RuntimeError("stereo frame: left image is " + std::to_string(frame.left.width) + " x " +
                       std::to_string(frame.left.height) + ", right image " +
                       std::to_string(frame.right.width) + " x " +
                       std::to_string(frame.right.height) + "; a rectified pair has one size");
  }
  const msg::StereoCalibration& cal = frame.calibration;
  const std::uint32_t w = frame.left.width, h = frame.left.height;
  if (cal.left.width != w || cal.left.height != h) {
    throw RuntimeError("stereo frame: images are " + std::to_string(w) + " x " + std::to_string(h) +
                       " but the calibration is for " + std::to_string(cal.left.width) + " x " +
                       std::to_string(cal.left.height));
  }
  if (!(cal.left.fx > 0.0) || !(cal.baseline > 0.0)) {
    throw RuntimeError("stereo frame: calibration needs fx > 0 and baseline > 0 (fx " +
                       std::to_string(cal.left.fx) + ", baseline " + std::to_string(cal.baseline) +
                       ")");
  }

  try {
    matcher_->compute(wrap(frame.left), wrap(frame.right), raw_);
  } catch (const cv::Exception& e) {
    // E.g. an image narrower than the search range plus the block.
    throw RuntimeError("stereo frame " + std::to_string(w) + " x " + std::to_string(h) +
                       ": OpenCV stereo matcher failed: " + e.what());
  }

  StereoResult r;
  auto disp = std::make_shared<msg::DisparityImage>();
  disp->header = frame.header;
  disp->width = w;
  disp->height = h;
  disp->calibration = cal;
  disp->disparity.resize(static_cast<std::size_t>(w) * h);
  // OpenCV marks "no match" with (min_disparity - 1) * 16; everything at or above
  // min_disparity * 16 is a match.
  const int first_valid = options_.min_disparity * 16;
  for (std::uint32_t v = 0; v < h; ++v) {
    const std::int16_t* src = raw_.ptr<std::int16_t>(static_cast<int>(v));
    float* dst = disp->disparity.data() + static_cast<std::size_t>(v) * w;
    for (std::uint32_t u = 0; u < w; ++u) {
      const int d16 = src[u];
      if (d16 >= first_valid) {
        dst[u] = static_cast<float>(d16) * (1.f / 16.f);
        ++r.valid_disparities;
      } else {
        dst[u] = kNaN;
      }
    }
  }

  auto depth = std::make_shared<msg::DepthImage>();
  depth->header = frame.header;
  r.valid_depths = disparityToDepth(*disp, cal.left.fx, cal.baseline, options_.min_disparity_px,
                                    options_.max_depth, depth.get());
  r.disparity = std::move(disp);
  r.depth = std::move(depth);
  return r;
}

std::size_t disparityToDepth(const msg::DisparityImage& disparity, double fx, double baseline,
                             double min_disparity_px, double max_depth, msg::DepthImage* depth) {
  depth->width = disparity.width;
  depth->height = disparity.height;
  depth->calibration = disparity.calibration;
  depth->intrinsics = disparity.calibration.left;
  depth->depth.resize(disparity.disparity.size());
  const float fb = static_cast<float>(fx * baseline);
  // A depth limit is a disparity limit: d >= fb / max_depth, so one comparison per pixel.
  const float d_min =
      std::max({static_cast<float>(min_disparity_px), static_cast<float>(fx * baseline / max_depth),
                std::numeric_limits<float>::min()});
  std::size_t valid = 0;
  const float* src = disparity.disparity.data();
  float* dst = depth->depth.data();
  for (std::size_t i = 0, n = disparity.disparity.size(); i < n; ++i) {
    const float d = src[i];
    if (d >= d_min) {  // false for NaN
      dst[i] = fb / d;
      ++valid;
    } else {
      dst[i] = kNaN;
    }
  }
  return valid;
}

}  // namespace strata::stereo
