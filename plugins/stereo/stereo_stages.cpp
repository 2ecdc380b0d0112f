#include "stereo_stages.h"

#include <spdlog/spdlog.h>

#include <memory>
#include <string>
#include <utility>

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
  StereoMatcherOptions o = defaultOptions(algorithm);
  o.num_disparities = p.get<int>("num_disparities", o.num_disparities);
  o.block_size = p.get<int>("block_size", o.block_size);
  o.min_disparity = p.get<int>("min_disparity", o.min_disparity);
  o.uniqueness_ratio = p.get<int>("uniqueness_ratio", o.uniqueness_ratio);
  o.speckle_window_size = p.get<int>("speckle_window_size", o.speckle_window_size);
  o.speckle_range = p.get<int>("speckle_range", o.speckle_range);
  o.disp12_max_diff = p.get<int>("disp12_max_diff", o.disp12_max_diff);
  o.pre_filter_cap = p.get<int>("pre_filter_cap", o.pre_filter_cap);
  o.min_disparity_px = p.get<double>("min_disparity_px", o.min_disparity_px);
  o.max_depth = p.get<double>("max_depth", o.max_depth);
  if (algorithm == StereoAlgorithm::kBM) {
    o.texture_threshold = p.get<int>("texture_threshold", o.texture_threshold);
    o.pre_filter_size = p.get<int>("pre_filter_size", o.pre_filter_size);
  } else {
    o.p1 = p.get<int>("P1", o.p1);
    o.p2 = p.get<int>("P2", o.p2);
    o.mode = parseMode(p.get<std::string>("mode", "sgbm"));
  }
  return o;
}

void StereoStage::configure(StageContext& ctx) {
  ctx_ = &ctx;
  in_ = ctx.input<msg::StereoFrame>("stereo");
  disparity_out_ = ctx.output<msg::DisparityImage>("disparity");
  depth_out_ = ctx.output<msg::DepthImage>("depth");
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

void MedianDownsampleStage::configure(StageContext& ctx) {
  ctx_ = &ctx;
  in_ = ctx.input<msg::DepthImage>("depth");
  out_ = ctx.output<msg::DepthImage>("depth");
  const Params& p = ctx.params();
  square_ = p.get<int>("square", 8);
  if (square_ < 1)
    throw InputError("param 'square' (" + std::to_string(square_) + ") must be >= 1");
  const int mv = p.get<int>("min_valid", 0);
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

void HeightFilterStage::configure(StageContext& ctx) {
  ctx_ = &ctx;
  in_ = ctx.input<msg::DepthImage>("depth");
  depth_out_ = ctx.output<msg::DepthImage>("depth");
  points_out_ = ctx.output<msg::PointCloud>("points");
  const Params& p = ctx.params();
  options_.floor_clearance = p.get<double>("floor_clearance", options_.floor_clearance);
  options_.robot_height = p.get<double>("robot_height", options_.robot_height);
  if (!(options_.floor_clearance < options_.robot_height)) {
    throw InputError("param 'floor_clearance' (" + std::to_string(options_.floor_clearance) +
                     ") must be below 'robot_height' (" + std::to_string(options_.robot_height) +
                     "), or no point is kept");
  }
  laser_frame_ = p.get<std::string>("laser_frame", laser_frame_);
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
