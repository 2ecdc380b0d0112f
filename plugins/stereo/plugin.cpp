// The "stereo" plugin: the depth path of Lin et al. (JISE 2012), section 3.1 — stereo.bm and
// stereo.sgbm (disparity and depth from a rectified pair), depth.median_downsample and
// depth.height_filter (noise filters). The stages live in stereo_stages.h.
#include "strata/plugin.h"

#include "stereo_stages.h"
#include "strata_stereo_schemas.h"

namespace strata::stereo {
namespace {

StageSpec stereoSpec(const char* type, const char* summary, const char* schema) {
  StageSpec s;
  s.type = type;
  s.summary = summary;
  s.inputs = {{"stereo", msg::StereoFrame::kTypeName, true, "rectified mono8 pair + calibration"}};
  s.outputs = {
      {"disparity", msg::DisparityImage::kTypeName, false,
       "left disparity, pixels (OpenCV's fixed point / 16), NaN where no match"},
      {"depth", msg::DepthImage::kTypeName, false,
       "depth along the optical axis, metres, NaN where invalid or beyond max_depth"},
  };
  s.params_schema = schema;
  return s;
}

}  // namespace

StageSpec StereoBMStage::spec() {
  return stereoSpec("stereo.bm",
                    "Disparity and depth by OpenCV StereoBM block matching (paper 3.1)",
                    strata_schemas::stereo_bm);
}

StageSpec StereoSGBMStage::spec() {
  return stereoSpec("stereo.sgbm", "Disparity and depth by OpenCV StereoSGBM semi-global matching",
                    strata_schemas::stereo_sgbm);
}

StageSpec MedianDownsampleStage::spec() {
  StageSpec s;
  s.type = "depth.median_downsample";
  s.summary = "Median of each a x a square of a depth image (paper 3.1, a = 8)";
  s.inputs = {{"depth", msg::DepthImage::kTypeName, true, "depth image, metres"}};
  s.outputs = {
      {"depth", msg::DepthImage::kTypeName, false,
       "floor(w/a) x floor(h/a) median depth, NaN where too few valid; intrinsics scaled"}};
  s.params_schema = strata_schemas::depth_median_downsample;
  return s;
}

StageSpec HeightFilterStage::spec() {
  StageSpec s;
  s.type = "depth.height_filter";
  s.summary = "Drops depth points on the floor or above the robot (paper 3.1)";
  s.inputs = {{"depth", msg::DepthImage::kTypeName, true,
               "depth image with intrinsics and laser-camera calibration"}};
  s.outputs = {
      {"depth", msg::DepthImage::kTypeName, false, "same size, NaN outside the height band"},
      {"points", msg::PointCloud::kTypeName, false, "kept points in the laser frame (if wired)"},
  };
  s.params_schema = strata_schemas::depth_height_filter;
  return s;
}

}  // namespace strata::stereo

STRATA_PLUGIN("stereo", "0.1.0", strata::stereo::StereoBMStage, strata::stereo::StereoSGBMStage,
              strata::stereo::MedianDownsampleStage, strata::stereo::HeightFilterStage)
