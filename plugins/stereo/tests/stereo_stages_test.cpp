// The stages of the "stereo" plugin under strata::testing::StageRunner: ports, counters,
// configure errors naming the param, unusable inputs dropped and counted, the schemas' defaults.
#include "stereo_stages.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "stereo_test_util.h"
#include "strata/testing.h"

namespace strata::stereo {
namespace {

using strata::testing::StageRunner;

// Height filter with its `points` output wired or not.
StageRunner heightFilter(bool points) {
  StageRunner::Options options;
  if (!points) options.unconnected = {HeightFilterStage::kPoints.name};
  return StageRunner::of<HeightFilterStage>({}, options);
}

// A w x h depth image of 2 m everywhere, calibrated for cal_w x cal_h (the paper's camera).
Ptr<msg::DepthImage> flatDepth(std::uint32_t w, std::uint32_t h, std::uint32_t cal_w,
                               std::uint32_t cal_h) {
  auto d = std::make_shared<msg::DepthImage>();
  d->width = w;
  d->height = h;
  d->depth.assign(static_cast<std::size_t>(w) * h, 2.f);
  d->calibration = testing::paperCalibration(cal_w, cal_h);
  d->intrinsics = d->calibration.left;
  return d;
}

template <class S>
void expectConfigureError(nlohmann::json params, const std::string& param) {
  try {
    StageRunner::of<S>(std::move(params));
    ADD_FAILURE() << "no error for " << param;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'" + param + "'"), std::string::npos) << e.what();
  }
}

TEST(StereoStages, ConfigureErrorsNameTheParam) {
  expectConfigureError<StereoBMStage>({{"num_disparities", 40}}, "num_disparities");
  expectConfigureError<StereoBMStage>({{"block_size", 14}}, "block_size");
  expectConfigureError<StereoBMStage>({{"pre_filter_size", 6}}, "pre_filter_size");
  expectConfigureError<StereoSGBMStage>({{"num_disparities", 24}}, "num_disparities");
  expectConfigureError<StereoSGBMStage>({{"block_size", 4}}, "block_size");
  expectConfigureError<StereoSGBMStage>({{"P1", 500}, {"P2", 400}}, "P2");
  expectConfigureError<MedianDownsampleStage>({{"square", 4}, {"min_valid", 17}}, "min_valid");
  expectConfigureError<HeightFilterStage>({{"floor_clearance", 1.0}, {"robot_height", 0.5}},
                                          "floor_clearance");
}

TEST(StereoStages, BlockMatchingEmitsDisparityAndDepth) {
  auto r = StageRunner::of<StereoBMStage>();
  const auto frame = testing::texturedPair(320, 240, 20);
  r.push(StereoStage::kStereo, frame);
  ASSERT_EQ(r.count(StereoStage::kDisparity.name), 1u);
  ASSERT_EQ(r.count(StereoStage::kDepth.name), 1u);
  const auto depth = r.outputs(StereoStage::kDepth)[0];
  const double truth = frame->calibration.left.fx * 0.12 / 20;
  EXPECT_NEAR(depth->at(200, 120), truth, 0.01 * truth);
  EXPECT_EQ(depth->header.frame_id, "camera");
  EXPECT_EQ(r.counter("frames_without_disparity"), 0);
}

TEST(StereoStages, FramesWithoutDisparityAreCountedAndWarnedOnce) {
  for (bool sgbm : {false, true}) {
    SCOPED_TRACE(sgbm ? "sgbm" : "bm");
    auto r = sgbm ? StageRunner::of<StereoSGBMStage>() : StageRunner::of<StereoBMStage>();
    // BM finds nothing in a flat pair; SGBM, without a texture test, needs a pair narrower than
    // its search range.
    for (int i = 0; i < 3; ++i) {
      r.push(StereoStage::kStereo,
             sgbm ? testing::texturedPair(40, 40, 4) : testing::flatPair(160, 120));
    }
    EXPECT_EQ(r.counter("frames_without_disparity"), 3);
    ASSERT_EQ(r.count(StereoStage::kDepth.name), 3u);
    for (float z : r.outputs(StereoStage::kDepth)[2]->depth) ASSERT_TRUE(std::isnan(z));
    const std::string log = r.log();
    const auto first = log.find("no valid disparity");
    ASSERT_NE(first, std::string::npos);
    EXPECT_EQ(log.find("no valid disparity", first + 1), std::string::npos) << log;
  }
}

TEST(StereoStages, AColourFrameIsAClearError) {
  auto r = StageRunner::of<StereoBMStage>();
  auto frame = testing::texturedPair(160, 120, 10);
  frame->right.encoding = "bgr8";
  try {
    r.push(StereoStage::kStereo, frame);
    ADD_FAILURE() << "no error";
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find("mono8"), std::string::npos) << e.what();
  }
}

TEST(StereoStages, MismatchedDepthImagesAreDroppedAndCounted) {
  const auto bad = flatDepth(64, 48, 640, 480);  // intrinsics for 640 x 480: wrong
  for (int which = 0; which < 2; ++which) {
    auto r = which == 0 ? StageRunner::of<MedianDownsampleStage>() : heightFilter(true);
    const auto& in = which == 0 ? MedianDownsampleStage::kDepthIn : HeightFilterStage::kDepthIn;
    r.push(in, bad);
    r.push(in, bad);
    EXPECT_TRUE(r.emitted().empty());
    EXPECT_EQ(r.counter("frames_rejected"), 2);
    EXPECT_NE(r.log().find("intrinsics"), std::string::npos) << r.log();
  }
}

TEST(StereoStages, ADepthImageSmallerThanOneSquareIsDroppedAndCounted) {
  auto r = StageRunner::of<MedianDownsampleStage>();
  r.push(MedianDownsampleStage::kDepthIn, flatDepth(7, 20, 7, 20));
  EXPECT_TRUE(r.emitted().empty());
  EXPECT_EQ(r.counter("frames_rejected"), 1);
  EXPECT_NE(r.log().find("smaller than one 8 x 8 square"), std::string::npos) << r.log();
}

// BM, then the paper's a = 8 squares, then the height band: a fronto-parallel textured plane at
// 1.66 m in front of the camera, 0.43 m above the floor.
TEST(StereoStages, TheDepthPathChains) {
  auto bm = StageRunner::of<StereoBMStage>();
  auto med = StageRunner::of<MedianDownsampleStage>();
  auto hf = heightFilter(true);
  bm.push(StereoStage::kStereo, testing::texturedPair(320, 240, 20));
  med.push(MedianDownsampleStage::kDepthIn, bm.outputs(StereoStage::kDepth)[0]);
  ASSERT_EQ(med.count(MedianDownsampleStage::kDepthOut.name), 1u);
  const auto small = med.outputs(MedianDownsampleStage::kDepthOut)[0];
  EXPECT_EQ(small->width, 40u);
  EXPECT_EQ(small->height, 30u);
  hf.push(HeightFilterStage::kDepthIn, small);
  ASSERT_EQ(hf.count(HeightFilterStage::kPoints.name), 1u);
  const auto cloud = hf.outputs(HeightFilterStage::kPoints)[0];
  EXPECT_EQ(cloud->header.frame_id, "base_laser");
  // The rays start at the camera, which the calibration puts in the laser frame.
  EXPECT_TRUE(cloud->sensor_origin.isApprox(
      small->calibration.laser_to_camera.translation().cast<float>()));
  EXPECT_GT(cloud->sensor_origin.z(), 0.2f);
  ASSERT_GT(cloud->points.size(), 200u);
  const double truth = small->calibration.left.fx * 0.12 / 20;
  for (const auto& p : cloud->points) {
    ASSERT_NEAR(p.x(), truth, 0.01 * truth);
    ASSERT_GE(p.z() + 0.2, 0.05 - 1e-6);
  }
  // The camera, 0.43 m up, sees the plane from -0.29 m to 1.15 m: its lowest rows are "floor".
  EXPECT_GT(hf.counter("points_below_floor"), 0);
}

TEST(StereoStages, PointsAreOnlyBuiltWhenWired) {
  auto hf = heightFilter(false);
  hf.push(HeightFilterStage::kDepthIn, flatDepth(8, 6, 8, 6));
  EXPECT_EQ(hf.count(HeightFilterStage::kDepthOut.name), 1u);
  EXPECT_EQ(hf.count(HeightFilterStage::kPoints.name), 0u);
}

// The schema's default of every property (each stage of the family has no required param), and
// a failure for each property without a default or a description.
nlohmann::json schemaDefaults(const StageSpec& spec) {
  const nlohmann::json schema = nlohmann::json::parse(spec.params_schema);
  EXPECT_EQ(schema["$schema"], "http://json-schema.org/draft-07/schema#");
  EXPECT_EQ(schema["additionalProperties"], false);
  EXPECT_FALSE(schema.contains("required")) << spec.type;
  nlohmann::json defaults = nlohmann::json::object();
  for (const auto& [key, prop] : schema["properties"].items()) {
    EXPECT_TRUE(prop.contains("default")) << spec.type << "." << key;
    EXPECT_TRUE(prop.contains("description")) << spec.type << "." << key;
    defaults[key] = prop["default"];
  }
  EXPECT_EQ(strata::testing::filledParams(spec), defaults) << spec.type;
  return defaults;
}

// Each stage configured from {} runs with its schema's defaults, and the matcher library's own
// defaults (defaultOptions(), HeightFilterOptions{}: the bench and the matcher tests use them)
// are the same values.
TEST(StereoStages, EverySchemaDefaultIsWhatTheStageReadsFromEmptyParams) {
  for (StereoAlgorithm alg : {StereoAlgorithm::kBM, StereoAlgorithm::kSGBM}) {
    const bool bm = alg == StereoAlgorithm::kBM;
    SCOPED_TRACE(bm ? "stereo.bm" : "stereo.sgbm");
    const nlohmann::json defaults =
        schemaDefaults(bm ? StereoBMStage::spec() : StereoSGBMStage::spec());
    auto r = bm ? StageRunner::of<StereoBMStage>() : StageRunner::of<StereoSGBMStage>();
    EXPECT_EQ(r.params(), defaults);
    const StereoMatcherOptions a = *r.as<StereoStage>().options();
    EXPECT_EQ(a.algorithm, alg);
    EXPECT_EQ(a.num_disparities, defaults["num_disparities"].get<int>());
    EXPECT_EQ(a.block_size, defaults["block_size"].get<int>());
    EXPECT_EQ(a.min_disparity, defaults["min_disparity"].get<int>());
    EXPECT_EQ(a.uniqueness_ratio, defaults["uniqueness_ratio"].get<int>());
    EXPECT_EQ(a.speckle_window_size, defaults["speckle_window_size"].get<int>());
    EXPECT_EQ(a.speckle_range, defaults["speckle_range"].get<int>());
    EXPECT_EQ(a.disp12_max_diff, defaults["disp12_max_diff"].get<int>());
    EXPECT_EQ(a.pre_filter_cap, defaults["pre_filter_cap"].get<int>());
    EXPECT_EQ(a.min_disparity_px, defaults["min_disparity_px"].get<double>());
    EXPECT_EQ(a.max_depth, defaults["max_depth"].get<double>());
    if (bm) {
      EXPECT_EQ(a.texture_threshold, defaults["texture_threshold"].get<int>());
      EXPECT_EQ(a.pre_filter_size, defaults["pre_filter_size"].get<int>());
    } else {
      EXPECT_EQ(a.p1, defaults["P1"].get<int>());
      EXPECT_EQ(a.p2, defaults["P2"].get<int>());
      EXPECT_EQ(a.mode, SgbmMode::kSgbm);
      EXPECT_EQ(defaults["mode"], "sgbm");
    }
    EXPECT_EQ(defaults.contains("P1"), !bm);
    EXPECT_EQ(defaults.contains("texture_threshold"), bm);
    const StereoMatcherOptions b = defaultOptions(alg);
    EXPECT_EQ(a.num_disparities, b.num_disparities);
    EXPECT_EQ(a.block_size, b.block_size);
    EXPECT_EQ(a.min_disparity, b.min_disparity);
    EXPECT_EQ(a.texture_threshold, b.texture_threshold);
    EXPECT_EQ(a.uniqueness_ratio, b.uniqueness_ratio);
    EXPECT_EQ(a.speckle_window_size, b.speckle_window_size);
    EXPECT_EQ(a.speckle_range, b.speckle_range);
    EXPECT_EQ(a.disp12_max_diff, b.disp12_max_diff);
    EXPECT_EQ(a.pre_filter_cap, b.pre_filter_cap);
    EXPECT_EQ(a.pre_filter_size, b.pre_filter_size);
    EXPECT_EQ(a.p1, b.p1);
    EXPECT_EQ(a.p2, b.p2);
    EXPECT_EQ(a.mode, b.mode);
    EXPECT_EQ(a.min_disparity_px, b.min_disparity_px);
    EXPECT_EQ(a.max_depth, b.max_depth);
  }
  {
    SCOPED_TRACE("depth.median_downsample");
    const nlohmann::json med = schemaDefaults(MedianDownsampleStage::spec());
    EXPECT_EQ(med["square"], 8);
    EXPECT_EQ(med["min_valid"], 0);
    auto r = StageRunner::of<MedianDownsampleStage>();
    EXPECT_EQ(r.params(), med);
    EXPECT_EQ(r.as<MedianDownsampleStage>().square(), 8);
    EXPECT_EQ(r.as<MedianDownsampleStage>().minValid(), defaultMinValid(8));  // min_valid 0
  }
  {
    SCOPED_TRACE("depth.height_filter");
    const nlohmann::json hf = schemaDefaults(HeightFilterStage::spec());
    auto r = heightFilter(true);
    EXPECT_EQ(r.params(), hf);
    const HeightFilterStage& s = r.as<HeightFilterStage>();
    EXPECT_EQ(s.options().floor_clearance, hf["floor_clearance"].get<double>());
    EXPECT_EQ(s.options().robot_height, hf["robot_height"].get<double>());
    EXPECT_EQ(s.laserFrame(), hf["laser_frame"].get<std::string>());
    EXPECT_EQ(hf["laser_frame"], "base_laser");
    const HeightFilterOptions o;
    EXPECT_EQ(hf["floor_clearance"].get<double>(), o.floor_clearance);
    EXPECT_EQ(hf["robot_height"].get<double>(), o.robot_height);
  }
}

}  // namespace
}  // namespace strata::stereo
