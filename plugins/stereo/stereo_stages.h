// The stages of the "stereo" plugin: stereo.bm, stereo.sgbm (stereo_matcher.h),
// depth.median_downsample and depth.height_filter (depth_filters.h) — the depth path of
// Lin et al. (JISE 2012), section 3.1.
//
// Contract
// - stereo.bm / stereo.sgbm: input `stereo` (StereoFrame), outputs `disparity` (DisparityImage)
//   and `depth` (DepthImage), one of each per frame. Params: schemas/stereo.{bm,sgbm}.json, with
//   OpenCV's names; configure() throws InputError naming the param for what the schema cannot
//   check (multiples of 16, odd sizes, P2 > P1). A frame that is not a mono8 pair of one size
//   matching its calibration is a RuntimeError saying so. A frame without a single valid
//   disparity still yields its (all-NaN) images; it is counted ("frames_without_disparity") and
//   warned about once. Counters: frames, frames_without_disparity.
// - depth.median_downsample: input `depth`, output `depth` (floor(w/a) x floor(h/a), intrinsics
//   scaled). Params: square (a), min_valid (0: defaultMinValid(a)); min_valid > a*a is an
//   InputError. An input whose size does not match its buffer or intrinsics (checkDepthImage),
//   or that is smaller than one square, is dropped, counted ("frames_rejected") and warned
//   about once per run; nothing wrong is emitted.
// - depth.height_filter: input `depth`, outputs `depth` (same size, NaN outside the height
//   band) and, when connected, `points` (PointCloud of the kept points in param laser_frame).
//   Params: floor_clearance, robot_height (floor_clearance < robot_height, else InputError),
//   laser_frame. Unusable inputs as for median_downsample. Counters: points_kept,
//   points_below_floor, points_above_robot, frames_rejected.
#pragma once

#include <string>

#include "depth_filters.h"
#include "stereo_matcher.h"
#include "strata/messages.h"
#include "strata/params.h"
#include "strata/stage.h"

namespace strata::stereo {

// Matcher options from validated, default-filled params (schemas/stereo.{bm,sgbm}.json: every
// key of the algorithm's schema must be there); the other algorithm's fields keep
// StereoMatcherOptions' values, which the matcher ignores.
StereoMatcherOptions stereoOptions(const Params& p, StereoAlgorithm algorithm);

// stereo.bm and stereo.sgbm: one class, the algorithm and the schema apart.
class StereoStage : public Stage {
 public:
  static constexpr Port<msg::StereoFrame> kStereo{"stereo"};
  static constexpr Port<msg::DisparityImage> kDisparity{"disparity"};
  static constexpr Port<msg::DepthImage> kDepth{"depth"};

  explicit StereoStage(StereoAlgorithm algorithm) : algorithm_(algorithm) {}
  void configure(StageContext& ctx) override;
  void process(const Input& input) override;
  // The matcher's resolved options (null before configure()), for tests.
  const StereoMatcherOptions* options() const { return matcher_ ? &matcher_->options() : nullptr; }

 protected:
  // The spec both share: their ports, and `type`, `summary` and `schema`.
  static StageSpec specOf(const char* type, const char* summary, const char* schema);

 private:
  StereoAlgorithm algorithm_;
  StageContext* ctx_ = nullptr;
  std::unique_ptr<StereoMatcher> matcher_;
  InputPort<msg::StereoFrame> in_;
  OutputPort<msg::DisparityImage> disparity_out_;
  OutputPort<msg::DepthImage> depth_out_;
  Counter* frames_ = nullptr;
  Counter* without_ = nullptr;
};

class StereoBMStage : public StereoStage {
 public:
  StereoBMStage() : StereoStage(StereoAlgorithm::kBM) {}
  static StageSpec spec();
};

class StereoSGBMStage : public StereoStage {
 public:
  StereoSGBMStage() : StereoStage(StereoAlgorithm::kSGBM) {}
  static StageSpec spec();
};

class MedianDownsampleStage : public Stage {
 public:
  static constexpr Port<msg::DepthImage> kDepthIn{"depth"};
  static constexpr Port<msg::DepthImage> kDepthOut{"depth"};
  static StageSpec spec();
  void configure(StageContext& ctx) override;
  void process(const Input& input) override;
  // The resolved params (for tests): a, and min_valid with 0 resolved to defaultMinValid(a).
  int square() const { return square_; }
  int minValid() const { return min_valid_; }

 private:
  StageContext* ctx_ = nullptr;
  int square_ = 0;
  int min_valid_ = 0;
  InputPort<msg::DepthImage> in_;
  OutputPort<msg::DepthImage> out_;
  Counter* rejected_ = nullptr;
};

class HeightFilterStage : public Stage {
 public:
  static constexpr Port<msg::DepthImage> kDepthIn{"depth"};
  static constexpr Port<msg::DepthImage> kDepthOut{"depth"};
  static constexpr Port<msg::PointCloud> kPoints{"points"};
  static StageSpec spec();
  void configure(StageContext& ctx) override;
  void process(const Input& input) override;
  // The resolved params (for tests).
  const HeightFilterOptions& options() const { return options_; }
  const std::string& laserFrame() const { return laser_frame_; }

 private:
  StageContext* ctx_ = nullptr;
  HeightFilterOptions options_;  // every field set by configure()
  std::string laser_frame_;
  InputPort<msg::DepthImage> in_;
  OutputPort<msg::DepthImage> depth_out_;
  OutputPort<msg::PointCloud> points_out_;
  Counter* kept_ = nullptr;
  Counter* below_ = nullptr;
  Counter* above_ = nullptr;
  Counter* rejected_ = nullptr;
};

}  // namespace strata::stereo
