#include "stereo_stages.h"

#include <spdlog/spdlog.h>

#include <memory>
#include <string>
#include <utility>

#include "strata_stereo_schemas.h"

namespace strata::stereo {
namespace {

SgbmMode parseMode(const std::string& s) {
  if (s == "sgbm") return SgbmMode::kSgbm;
  if (s == "hh") return SgbmMode::kHH;
  if (s == "sgbm_3way") return SgbmMode::kSgbm3Way;
  if (s == "hh4") return SgbmMode::kHH4;
  throw InputError("param 'mode' ('" + s + "') must be one of sgbm, hh, sgbm_3way, hh4");
}

// Drops an unusable depth image: counted, warned about on the first one.
bool rejectDepth(StageContext& ctx, Counter& rejected, const msg::DepthImage& depth) {
  const std::optional<std::string> why = checkDepthImage(depth);
  if (!why) return false;
  if (rejected.value() == 0) {
    ctx.log().warn("{}: frame dropped (warned once, counted in frames_rejected)", *why);
  }
  rejected.add();
  return true;
}

}  // namespace

StereoMatcherOptions stereoOptions(const Params& p, StereoAlgorithm algorithm) {
  StereoMatcherOptions o;
  o.algorithm = algorithm;
  o.num_disparities = p.get<int>("num_disparities");
  o.block_size = p.get<int>("block_size");
  o.min_disparity = p.get<int>("min_disparity");
  o.uniqueness_ratio = p.get<int>("uniqueness_ratio");
  o.speckle_window_size = p.get<int>("speckle_window_size");
  o.speckle_range = p.get<int>("speckle_range");
  o.disp12_max_diff = p.get<int>("disp12_max_diff");
  o.pre_filter_cap = p.get<int>("pre_filter_cap");
  o.min_disparity_px = p.get<double>("min_disparity_px");
  o.max_depth = p.get<double>("max_depth");
  if (algorithm == StereoAlgorithm::kBM) {
    o.texture_threshold = p.get<int>("texture_threshold");
    o.pre_filter_size = p.get<int>("pre_filter_size");
  } else {
    o.p1 = p.get<int>("P1");
    o.p2 = p.get<int>("P2");
    o.mode = parseMode(p.get<std::string>("mode"));
  }
  return o;
}

StageSpec StereoStage::specOf(const char* type, const char* summary, const char* schema) {
  StageSpec s;
  s.type = type;
  s.summary = summary;
  s.inputs = {portSpec(kStereo, true, "rectified mono8 pair + calibration")};
  s.outputs = {
      portSpec(kDisparity,
               "left disparity, pixels (OpenCV's fixed point / 16), NaN where no match"),
      portSpec(kDepth,
               "depth along the optical axis, metres, NaN where invalid or beyond max_depth"),
  };
  s.params_schema = schema;
  return s;
}

StageSpec StereoBMStage::spec() {
  return specOf("stereo.bm", "Disparity and depth by OpenCV StereoBM block matching (paper 3.1)",
                strata_schemas::stereo_bm);
}

StageSpec StereoSGBMStage::spec() {
  return specOf("stereo.sgbm", "Disparity and depth by OpenCV StereoSGBM semi-global matching",
                strata_schemas::stereo_sgbm);
}

void StereoStage::configure(StageContext& ctx) {
  ctx_ = &ctx;
  in_ = ctx.input(kStereo);
  disparity_out_ = ctx.output(kDisparity);
  depth_out_ = ctx.output(kDepth);
  matcher_ = std::make_unique<StereoMatcher>(stereoOptions(ctx.params(), algorithm_));
  frames_ = &ctx.counter("frames");
  without_ = &ctx.counter("frames_without_disparity");
}

void StereoStage::process(const Input& input) {
  const Ptr<msg::StereoFrame> frame = input.get(in_);
  if (!frame) return;
  StereoResult r = matcher_->compute(*frame);
  frames_->add();
  if (r.valid_disparities == 0) {
    if (without_->value() == 0) {
      ctx_->log().warn(
          "frame at {:.6f} s has no valid disparity (texture-less or too close?); its depth is "
          "all NaN (warned once, counted in frames_without_disparity)",
          toSeconds(frame->header.stamp));
    }
    without_->add();
  }
  disparity_out_.emit(std::move(r.disparity));
  depth_out_.emit(std::move(r.depth));
}

StageSpec MedianDownsampleStage::spec() {
  StageSpec s;
  s.type = "depth.median_downsample";
  s.summary = "Median of each a x a square of a depth image (paper 3.1, a = 8)";
  s.inputs = {portSpec(kDepthIn, true, "depth image, metres")};
  s.outputs = {
      portSpec(kDepthOut,
               "floor(w/a) x floor(h/a) median depth, NaN where too few valid; intrinsics scaled")};
  s.params_schema = strata_schemas::depth_median_downsample;
  return s;
}

void MedianDownsampleStage::configure(StageContext& ctx) {
  ctx_ = &ctx;
  in_ = ctx.input(kDepthIn);
  out_ = ctx.output(kDepthOut);
  const Params& p = ctx.params();
  square_ = p.get<int>("square");
  if (square_ < 1)
    throw InputError("param 'square' (" + std::to_string(square_) + ") must be >= 1");
  const int mv = p.get<int>("min_valid");
  if (mv < 0 || mv > square_ * square_) {
    throw InputError("param 'min_valid' (" + std::to_string(mv) +
                     ") must be in [0, square^2 = " + std::to_string(square_ * square_) + "]");
  }
  min_valid_ = mv == 0 ? defaultMinValid(square_) : mv;
  rejected_ = &ctx.counter("frames_rejected");
}

void MedianDownsampleStage::process(const Input& input) {
  const Ptr<msg::DepthImage> depth = input.get(in_);
  if (!depth || rejectDepth(*ctx_, *rejected_, *depth)) return;
  if (depth->width < static_cast<std::uint32_t>(square_) ||
      depth->height < static_cast<std::uint32_t>(square_)) {
    if (rejected_->value() == 0) {
      ctx_->log().warn(
          "depth image of {} x {} is smaller than one {} x {} square: dropped "
          "(warned once, counted in frames_rejected)",
          depth->width, depth->height, square_, square_);
    }
    rejected_->add();
    return;
  }
  auto out = std::make_shared<msg::DepthImage>();
  medianDownsample(*depth, square_, min_valid_, out.get());
  out_.emit(std::move(out));
}

StageSpec HeightFilterStage::spec() {
  StageSpec s;
  s.type = "depth.height_filter";
  s.summary = "Drops depth points on the floor or above the robot (paper 3.1)";
  s.inputs = {portSpec(kDepthIn, true, "depth image with intrinsics and laser-camera calibration")};
  s.outputs = {
      portSpec(kDepthOut, "same size, NaN outside the height band"),
      portSpec(kPoints, "kept points in the laser frame (if wired)"),
  };
  s.params_schema = strata_schemas::depth_height_filter;
  return s;
}

void HeightFilterStage::configure(StageContext& ctx) {
  ctx_ = &ctx;
  in_ = ctx.input(kDepthIn);
  depth_out_ = ctx.output(kDepthOut);
  points_out_ = ctx.output(kPoints);
  const Params& p = ctx.params();
  options_.floor_clearance = p.get<double>("floor_clearance");
  options_.robot_height = p.get<double>("robot_height");
  if (!(options_.floor_clearance < options_.robot_height)) {
    throw InputError("param 'floor_clearance' (" + std::to_string(options_.floor_clearance) +
                     ") must be below 'robot_height' (" + std::to_string(options_.robot_height) +
                     "), or no point is kept");
  }
  laser_frame_ = p.get<std::string>("laser_frame");
  kept_ = &ctx.counter("points_kept");
  below_ = &ctx.counter("points_below_floor");
  above_ = &ctx.counter("points_above_robot");
  rejected_ = &ctx.counter("frames_rejected");
}

void HeightFilterStage::process(const Input& input) {
  const Ptr<msg::DepthImage> depth = input.get(in_);
  if (!depth || rejectDepth(*ctx_, *rejected_, *depth)) return;
  auto out = std::make_shared<msg::DepthImage>();
  std::shared_ptr<msg::PointCloud> cloud;
  if (points_out_.connected()) {
    cloud = std::make_shared<msg::PointCloud>();
    cloud->header.stamp = depth->header.stamp;
    cloud->header.frame_id = laser_frame_;
    cloud->sensor_origin = depth->calibration.laser_to_camera.translation().cast<float>();
  }
  const HeightFilterStats s =
      heightFilter(*depth, options_, out.get(), cloud ? &cloud->points : nullptr);
  kept_->add(static_cast<std::int64_t>(s.kept));
  below_->add(static_cast<std::int64_t>(s.below));
  above_->add(static_cast<std::int64_t>(s.above));
  depth_out_.emit(std::move(out));
  if (cloud) points_out_.emit(std::move(cloud));
}

}  // namespace strata::stereo
