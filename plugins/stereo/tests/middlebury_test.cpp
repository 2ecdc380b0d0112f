// stereo.bm and stereo.sgbm's matchers on real images: the four Middlebury pairs of
// ../shared/data/middlebury (Scharstein and Szeliski 2002, 2003) against their dense true
// disparities, with the matchers' default options (the schemas' defaults) and the paper
// pipeline's BM block of 7 px.
//
// Figures, over the pixels whose true disparity is known (0 = unknown in the files) and at
// least one block away from the image border (neither matcher can match there):
// - density: the share of those pixels with a disparity;
// - bad-1: the share of the matched ones more than 1 px off (the Middlebury benchmark's
//   threshold).
// Measured (this test prints them): BM density 87-94 %, bad-1 3.5-8.8 %; BM at 7 px 79-88 %,
// 2.4-6.8 %; SGBM 95.5-99.4 %, 2.0-9.1 % (teddy is the hardest). The bounds leave a margin above
// that, so a broken conversion (the fixed-point scale, the sign or the image order of a pair, a
// wrong invalid marker) fails them.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "stereo_matcher.h"

namespace strata::stereo {
namespace {

namespace fs = std::filesystem;

const fs::path kMiddlebury = STRATA_MIDDLEBURY_DIR;

struct Pair {
  const char* name;
  const char* left;
  const char* right;
  const char* truth;
  double truth_scale;  // true disparity = pixel value / scale
};

constexpr Pair kPairs[] = {
    {"tsukuba", "im3.png", "im4.png", "disp3.pgm", 16.0},
    {"venus", "im2.png", "im6.png", "disp2.pgm", 8.0},
    {"teddy", "im2.png", "im6.png", "disp2.png", 4.0},
    {"cones", "im2.png", "im6.png", "disp2.png", 4.0},
};

msg::Image toImage(const cv::Mat& grey) {
  msg::Image im;
  im.width = static_cast<std::uint32_t>(grey.cols);
  im.height = static_cast<std::uint32_t>(grey.rows);
  im.encoding = "mono8";
  im.step = im.width;
  im.data.resize(static_cast<std::size_t>(im.width) * im.height);
  for (int r = 0; r < grey.rows; ++r) {
    std::copy(grey.ptr<std::uint8_t>(r), grey.ptr<std::uint8_t>(r) + grey.cols,
              im.data.begin() + static_cast<std::ptrdiff_t>(r) * grey.cols);
  }
  return im;
}

struct Score {
  double density = 0.0;
  double bad1 = 0.0;
};

// Runs `options` on `pair`; ASSERTs that the files load.
void score(const Pair& pair, const StereoMatcherOptions& options, Score* out) {
  const fs::path dir = kMiddlebury / pair.name;
  const cv::Mat left = cv::imread((dir / pair.left).string(), cv::IMREAD_GRAYSCALE);
  const cv::Mat right = cv::imread((dir / pair.right).string(), cv::IMREAD_GRAYSCALE);
  const cv::Mat truth = cv::imread((dir / pair.truth).string(), cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(left.empty() || right.empty() || truth.empty()) << dir;
  ASSERT_EQ(left.size(), truth.size()) << pair.name;
  msg::StereoFrame frame;
  frame.left = toImage(left);
  frame.right = toImage(right);
  // Depth is not scored here; any positive focal length and baseline will do.
  frame.calibration.left = {500.0,
                            500.0,
                            left.cols / 2.0,
                            left.rows / 2.0,
                            static_cast<std::uint32_t>(left.cols),
                            static_cast<std::uint32_t>(left.rows)};
  frame.calibration.baseline = 0.1;
  StereoMatcher matcher(options);
  const StereoResult r = matcher.compute(frame);
  const int margin = options.block_size / 2 + options.min_disparity + options.num_disparities;
  std::size_t known = 0, matched = 0, bad = 0;
  for (int v = options.block_size / 2; v < left.rows - options.block_size / 2; ++v) {
    for (int u = margin; u < left.cols - options.block_size / 2; ++u) {
      const int t = truth.at<std::uint8_t>(v, u);
      if (t == 0) continue;
      ++known;
      const float d = r.disparity->at(static_cast<std::uint32_t>(u), static_cast<std::uint32_t>(v));
      if (!std::isfinite(d)) continue;
      ++matched;
      if (std::abs(d - t / pair.truth_scale) > 1.0) ++bad;
    }
  }
  ASSERT_GT(known, 10000u) << pair.name;
  out->density = static_cast<double>(matched) / known;
  out->bad1 = matched ? static_cast<double>(bad) / matched : 1.0;
}

class Middlebury : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::is_directory(kMiddlebury)) GTEST_SKIP() << "data not found: " << kMiddlebury;
  }
};

void expectAll(const char* label, const StereoMatcherOptions& o, double min_density,
               double max_bad1) {
  for (const Pair& p : kPairs) {
    Score s;
    score(p, o, &s);
    if (::testing::Test::HasFatalFailure()) return;
    std::printf("  %-10s %-8s density %5.1f %%  bad-1 %5.1f %%\n", label, p.name, 100 * s.density,
                100 * s.bad1);
    EXPECT_GE(s.density, min_density) << label << " on " << p.name;
    EXPECT_LE(s.bad1, max_bad1) << label << " on " << p.name;
  }
}

TEST_F(Middlebury, BlockMatchingWithTheDefaultsAndThePipelinesBlock) {
  StereoMatcherOptions o = defaultOptions(StereoAlgorithm::kBM);
  expectAll("bm", o, 0.75, 0.12);
  o.block_size = 7;  // pipelines/paper_2p5d.yaml
  expectAll("bm 7 px", o, 0.75, 0.12);
}

TEST_F(Middlebury, SemiGlobalMatchingWithTheDefaults) {
  expectAll("sgbm", defaultOptions(StereoAlgorithm::kSGBM), 0.90, 0.12);
}

}  // namespace
}  // namespace strata::stereo
