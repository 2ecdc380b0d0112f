// stereo.bm / stereo.sgbm core (paper section 3.1): on a rendered random texture shifted by a
// known disparity the matchers give that disparity and depth = fx * baseline / d; parameters
// OpenCV would reject are named at construction; malformed frames are clear errors.
#include "stereo_matcher.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "stereo_test_util.h"
#include "strata/error.h"

namespace strata::stereo {
namespace {

using testing::flatPair;
using testing::texturedPair;

constexpr std::uint32_t kW = 320, kH = 240;
constexpr int kDisparity = 20;

// Fraction of the pixels that OpenCV can match at all (right of the search range and the block,
// inside the block's border) that have a depth within 1 % of the truth; and the worst error.
struct Accuracy {
  double good_fraction = 0;
  double valid_fraction = 0;
};

Accuracy accuracy(const StereoResult& r, const StereoMatcherOptions& o, double truth) {
  const int margin = o.block_size / 2 + 1;
  const int u0 = o.num_disparities + o.min_disparity + margin;
  std::size_t n = 0, valid = 0, good = 0;
  for (int v = margin; v < static_cast<int>(kH) - margin; ++v) {
    for (int u = u0; u < static_cast<int>(kW) - margin; ++u) {
      const float z = r.depth->at(u, v);
      ++n;
      if (std::isnan(z)) continue;
      ++valid;
      if (std::abs(z - truth) <= 0.01 * truth) ++good;
    }
  }
  return {static_cast<double>(good) / n, static_cast<double>(valid) / n};
}

void expectKnownDepth(StereoAlgorithm algorithm) {
  const auto frame = texturedPair(kW, kH, kDisparity);
  const StereoMatcherOptions o = defaultOptions(algorithm);
  StereoMatcher m(o);
  const StereoResult r = m.compute(*frame);
  const double fx = frame->calibration.left.fx;
  const double truth = fx * 0.12 / kDisparity;  // 1.66 m
  ASSERT_EQ(r.depth->width, kW);
  ASSERT_EQ(r.depth->height, kH);
  const Accuracy a = accuracy(r, o, truth);
  EXPECT_GT(a.good_fraction, 0.95) << "valid " << a.valid_fraction;
  // Disparity is OpenCV's fixed point / 16.
  EXPECT_NEAR(r.disparity->at(kW / 2, kH / 2), kDisparity, 0.25);
  // Nothing can be matched left of the search range: NaN, never 0 or a negative value.
  EXPECT_TRUE(std::isnan(r.disparity->at(2, kH / 2)));
  EXPECT_TRUE(std::isnan(r.depth->at(2, kH / 2)));
  // Intrinsics and calibration travel with the depth.
  EXPECT_EQ(r.depth->intrinsics.fx, fx);
  EXPECT_EQ(r.depth->intrinsics.width, kW);
  EXPECT_EQ(r.depth->calibration.laser_height, 0.2);
  EXPECT_EQ(r.depth->header.stamp, frame->header.stamp);
  EXPECT_EQ(r.valid_depths, r.valid_disparities);
}

TEST(StereoMatcher, BlockMatchingRecoversAKnownDisparity) {
  expectKnownDepth(StereoAlgorithm::kBM);
}

TEST(StereoMatcher, SemiGlobalMatchingRecoversAKnownDisparity) {
  expectKnownDepth(StereoAlgorithm::kSGBM);
}

TEST(StereoMatcher, DepthBeyondMaxDepthIsNaN) {
  const auto frame = texturedPair(kW, kH, kDisparity);
  StereoMatcherOptions o = defaultOptions(StereoAlgorithm::kBM);
  o.max_depth = 1.5;  // the plane is at 1.66 m
  const StereoResult r = StereoMatcher(o).compute(*frame);
  EXPECT_GT(r.valid_disparities, kW * kH / 2);
  EXPECT_EQ(r.valid_depths, 0u);
}

// StereoBM's texture threshold rejects every block of a flat pair. (StereoSGBM has no texture
// test: on a flat pair every cost is 0 and it reports a disparity everywhere.)
TEST(StereoMatcher, FlatImagesGiveNoDisparityAndNoCrash) {
  const StereoResult r =
      StereoMatcher(defaultOptions(StereoAlgorithm::kBM)).compute(*flatPair(kW, kH));
  EXPECT_EQ(r.valid_disparities, 0u);
  for (float z : r.depth->depth) ASSERT_TRUE(std::isnan(z));
}

TEST(DisparityToDepth, InvalidSmallAndFarDisparitiesAreNaN) {
  msg::DisparityImage d;
  d.width = 5;
  d.height = 1;
  d.disparity = {NAN, 0.5f, 0.f, 20.f, 2.f};
  msg::DepthImage z;
  // fx * b = 36: 20 px -> 1.8 m; 2 px -> 18 m, beyond max_depth 10.
  EXPECT_EQ(disparityToDepth(d, 300.0, 0.12, 1.0, 10.0, &z), 1u);
  EXPECT_TRUE(std::isnan(z.depth[0]));
  EXPECT_TRUE(std::isnan(z.depth[1]));
  EXPECT_TRUE(std::isnan(z.depth[2]));
  EXPECT_FLOAT_EQ(z.depth[3], 1.8f);
  EXPECT_TRUE(std::isnan(z.depth[4]));
}

void expectParamError(StereoMatcherOptions o, const std::string& param) {
  try {
    StereoMatcher m(o);
    ADD_FAILURE() << "no error for " << param;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'" + param + "'"), std::string::npos) << e.what();
  }
}

TEST(StereoMatcher, ParamsOpenCvWouldRejectAreNamed) {
  StereoMatcherOptions bm = defaultOptions(StereoAlgorithm::kBM);
  StereoMatcherOptions o = bm;
  o.num_disparities = 60;
  expectParamError(o, "num_disparities");
  o = bm;
  o.block_size = 16;
  expectParamError(o, "block_size");
  o = bm;
  o.block_size = 3;  // odd, but StereoBM needs 5 or more
  expectParamError(o, "block_size");
  o = bm;
  o.pre_filter_size = 10;
  expectParamError(o, "pre_filter_size");
  StereoMatcherOptions sg = defaultOptions(StereoAlgorithm::kSGBM);
  o = sg;
  o.block_size = 4;
  expectParamError(o, "block_size");
  o = sg;
  o.p1 = 500;
  o.p2 = 400;
  expectParamError(o, "P2");
  o = sg;
  o.p1 = 900;  // above the recommended P2 of 32 * 5^2 = 800
  expectParamError(o, "P2");
}

TEST(StereoMatcher, RecommendedPenaltiesWhenZero) {
  StereoMatcherOptions o = defaultOptions(StereoAlgorithm::kSGBM);
  EXPECT_EQ(effectiveP1(o), 8 * 25);
  EXPECT_EQ(effectiveP2(o), 32 * 25);
  o.p1 = 7;
  EXPECT_EQ(effectiveP1(o), 7);
}

void expectFrameError(const msg::StereoFrame& f, const std::string& words) {
  StereoMatcher m(defaultOptions(StereoAlgorithm::kBM));
  try {
    m.compute(f);
    ADD_FAILURE() << "no error, expected one mentioning " << words;
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
  }
}

TEST(StereoMatcher, MalformedFramesAreClearErrors) {
  auto f = texturedPair(kW, kH, kDisparity);
  f->left.encoding = "rgb8";
  expectFrameError(*f, "mono8");
  f = texturedPair(kW, kH, kDisparity);
  f->right = testing::monoImage(kW - 2, kH);
  expectFrameError(*f, "one size");
  f = texturedPair(kW, kH, kDisparity);
  f->calibration.left.width = 640;
  expectFrameError(*f, "calibration");
  f = texturedPair(kW, kH, kDisparity);
  f->left.data.resize(100);
  expectFrameError(*f, "too small");
  f = texturedPair(kW, kH, kDisparity);
  f->calibration.baseline = 0;
  expectFrameError(*f, "baseline");
}

TEST(StereoMatcher, AFrameNarrowerThanTheSearchRangeHasNoDepthAndNoCrash) {
  for (StereoAlgorithm alg : {StereoAlgorithm::kBM, StereoAlgorithm::kSGBM}) {
    const StereoResult r = StereoMatcher(defaultOptions(alg)).compute(*texturedPair(40, 40, 4));
    EXPECT_EQ(r.valid_depths, 0u);
    EXPECT_EQ(r.depth->depth.size(), 40u * 40u);
  }
}

}  // namespace
}  // namespace strata::stereo
