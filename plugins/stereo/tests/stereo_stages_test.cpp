// The stages of the "stereo" plugin through a fake StageContext: ports, counters, configure
// errors naming the param, unusable inputs dropped and counted, the schemas' defaults.
#include "stereo_stages.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <string>

#include "fake_stage_context.h"
#include "stereo_test_util.h"

namespace strata::stereo {
namespace {

using strata::testing::FakeStageContext;

void declareStereo(FakeStageContext& ctx) {
  ctx.declareInput("stereo", msg::StereoFrame::kTypeName, true);
  ctx.declareOutput("disparity", msg::DisparityImage::kTypeName);
  ctx.declareOutput("depth", msg::DepthImage::kTypeName);
}
void declareDepth(FakeStageContext& ctx, bool points = false) {
  ctx.declareInput("depth", msg::DepthImage::kTypeName, true);
  ctx.declareOutput("depth", msg::DepthImage::kTypeName);
  if (points) ctx.declareOutput("points", msg::PointCloud::kTypeName, true);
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
  FakeStageContext ctx(std::move(params));
  S stage;
  if constexpr (std::is_base_of_v<StereoStage, S>) {
    declareStereo(ctx);
  } else {
    declareDepth(ctx, true);
  }
  try {
    stage.configure(ctx);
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
  FakeStageContext ctx;
  declareStereo(ctx);
  StereoBMStage stage;
  stage.configure(ctx);
  const auto frame = testing::texturedPair(320, 240, 20);
  stage.process(Input(ctx.inputIndex("stereo"), frame));
  ASSERT_EQ(ctx.count("disparity"), 1u);
  ASSERT_EQ(ctx.count("depth"), 1u);
  const auto depth = ctx.messages<msg::DepthImage>("depth")[0];
  const double truth = frame->calibration.left.fx * 0.12 / 20;
  EXPECT_NEAR(depth->at(200, 120), truth, 0.01 * truth);
  EXPECT_EQ(depth->header.frame_id, "camera");
  EXPECT_EQ(ctx.counterValue("frames_without_disparity"), 0);
}

TEST(StereoStages, FramesWithoutDisparityAreCountedAndWarnedOnce) {
  for (bool sgbm : {false, true}) {
    SCOPED_TRACE(sgbm ? "sgbm" : "bm");
    FakeStageContext ctx;
    declareStereo(ctx);
    std::unique_ptr<StereoStage> stage;
    if (sgbm) {
      stage = std::make_unique<StereoSGBMStage>();
    } else {
      stage = std::make_unique<StereoBMStage>();
    }
    stage->configure(ctx);
    // BM finds nothing in a flat pair; SGBM, without a texture test, needs a pair narrower than
    // its search range.
    for (int i = 0; i < 3; ++i) {
      stage->process(
          Input(0, sgbm ? testing::texturedPair(40, 40, 4) : testing::flatPair(160, 120)));
    }
    EXPECT_EQ(ctx.counterValue("frames_without_disparity"), 3);
    ASSERT_EQ(ctx.count("depth"), 3u);
    for (float z : ctx.messages<msg::DepthImage>("depth")[2]->depth) ASSERT_TRUE(std::isnan(z));
    const std::string log = ctx.logText();
    const auto first = log.find("no valid disparity");
    ASSERT_NE(first, std::string::npos);
    EXPECT_EQ(log.find("no valid disparity", first + 1), std::string::npos) << log;
  }
}

TEST(StereoStages, AColourFrameIsAClearError) {
  FakeStageContext ctx;
  declareStereo(ctx);
  StereoBMStage stage;
  stage.configure(ctx);
  auto frame = testing::texturedPair(160, 120, 10);
  frame->right.encoding = "bgr8";
  try {
    stage.process(Input(0, frame));
    ADD_FAILURE() << "no error";
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find("mono8"), std::string::npos) << e.what();
  }
}

TEST(StereoStages, MismatchedDepthImagesAreDroppedAndCounted) {
  const auto bad = flatDepth(64, 48, 640, 480);  // intrinsics for 640 x 480: wrong
  for (int which = 0; which < 2; ++which) {
    FakeStageContext ctx;
    declareDepth(ctx, which == 1);
    std::unique_ptr<Stage> stage;
    if (which == 0) {
      stage = std::make_unique<MedianDownsampleStage>();
    } else {
      stage = std::make_unique<HeightFilterStage>();
    }
    stage->configure(ctx);
    stage->process(Input(0, bad));
    stage->process(Input(0, bad));
    EXPECT_TRUE(ctx.emitted.empty());
    EXPECT_EQ(ctx.counterValue("frames_rejected"), 2);
    EXPECT_NE(ctx.logText().find("intrinsics"), std::string::npos) << ctx.logText();
  }
}

TEST(StereoStages, ADepthImageSmallerThanOneSquareIsDroppedAndCounted) {
  FakeStageContext ctx;
  declareDepth(ctx);
  MedianDownsampleStage med;
  med.configure(ctx);
  med.process(Input(0, flatDepth(7, 20, 7, 20)));
  EXPECT_TRUE(ctx.emitted.empty());
  EXPECT_EQ(ctx.counterValue("frames_rejected"), 1);
  EXPECT_NE(ctx.logText().find("smaller than one 8 x 8 square"), std::string::npos)
      << ctx.logText();
}

// BM, then the paper's a = 8 squares, then the height band: a fronto-parallel textured plane at
// 1.66 m in front of the camera, 0.43 m above the floor.
TEST(StereoStages, TheDepthPathChains) {
  FakeStageContext bm_ctx, med_ctx, hf_ctx;
  declareStereo(bm_ctx);
  declareDepth(med_ctx);
  declareDepth(hf_ctx, true);
  StereoBMStage bm;
  MedianDownsampleStage med;
  HeightFilterStage hf;
  bm.configure(bm_ctx);
  med.configure(med_ctx);
  hf.configure(hf_ctx);
  bm.process(Input(0, testing::texturedPair(320, 240, 20)));
  med.process(Input(0, bm_ctx.messages<msg::DepthImage>("depth")[0]));
  ASSERT_EQ(med_ctx.count("depth"), 1u);
  const auto small = med_ctx.messages<msg::DepthImage>("depth")[0];
  EXPECT_EQ(small->width, 40u);
  EXPECT_EQ(small->height, 30u);
  hf.process(Input(0, small));
  ASSERT_EQ(hf_ctx.count("points"), 1u);
  const auto cloud = hf_ctx.messages<msg::PointCloud>("points")[0];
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
  EXPECT_GT(hf_ctx.counterValue("points_below_floor"), 0);
}

TEST(StereoStages, PointsAreOnlyBuiltWhenWired) {
  FakeStageContext ctx;
  declareDepth(ctx, false);
  ctx.declareOutput("points", msg::PointCloud::kTypeName, false);
  HeightFilterStage hf;
  hf.configure(ctx);
  hf.process(Input(0, flatDepth(8, 6, 8, 6)));
  EXPECT_EQ(ctx.count("depth"), 1u);
  EXPECT_EQ(ctx.count("points"), 0u);
}

nlohmann::json schemaDefaults(const std::string& name) {
  std::ifstream in(std::string(STRATA_STEREO_SCHEMA_DIR) + "/" + name + ".json");
  const nlohmann::json schema = nlohmann::json::parse(in);
  EXPECT_EQ(schema["$schema"], "http://json-schema.org/draft-07/schema#");
  EXPECT_EQ(schema["additionalProperties"], false);
  nlohmann::json defaults = nlohmann::json::object();
  for (const auto& [key, prop] : schema["properties"].items()) {
    EXPECT_TRUE(prop.contains("default")) << name << "." << key;
    EXPECT_TRUE(prop.contains("description")) << name << "." << key;
    defaults[key] = prop["default"];
  }
  return defaults;
}

// The code's defaults (used when a param is absent, as in these tests) are the schemas'.
TEST(StereoStages, SchemaDefaultsEqualTheCodesDefaults) {
  for (StereoAlgorithm alg : {StereoAlgorithm::kBM, StereoAlgorithm::kSGBM}) {
    const bool bm = alg == StereoAlgorithm::kBM;
    const nlohmann::json defaults = schemaDefaults(bm ? "stereo.bm" : "stereo.sgbm");
    const StereoMatcherOptions a = stereoOptions(Params(defaults), alg);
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
    EXPECT_EQ(defaults.contains("P1"), !bm);
    EXPECT_EQ(defaults.contains("texture_threshold"), bm);
  }
  const nlohmann::json med = schemaDefaults("depth.median_downsample");
  EXPECT_EQ(med["square"], 8);
  EXPECT_EQ(med["min_valid"], 0);
  const nlohmann::json hf = schemaDefaults("depth.height_filter");
  const HeightFilterOptions o;
  EXPECT_EQ(hf["floor_clearance"].get<double>(), o.floor_clearance);
  EXPECT_EQ(hf["robot_height"].get<double>(), o.robot_height);
  EXPECT_EQ(hf["laser_frame"], "base_laser");
}

}  // namespace
}  // namespace strata::stereo
