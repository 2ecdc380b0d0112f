// stereo.bm and stereo.sgbm on a frame of the simulated paper room (paper section 4.2), against
// the simulator's true disparity (docs/formats.md: disparity/NNNNNN.png, round(d * 256), 0 =
// none). ctest renders the room first (fixture StereoPaperRoomRender, plugins/stereo/CMakeLists.txt);
// run alone, the binary skips without it.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "stereo_matcher.h"
#include "stereo_sequence.h"
#include "strata/formats/calibration_yaml.h"

namespace strata::stereo {
namespace {

void expectMatchesTruth(StereoAlgorithm alg, double min_good) {
  const std::filesystem::path dir = STRATA_PAPER_ROOM;
  if (!std::filesystem::exists(dir / "stereo" / "disparity" / "000100.png")) {
    GTEST_SKIP() << dir << " has no rendered frame 100 (run strata sim)";
  }
  const drivers::StereoSequence seq(dir / "stereo");
  const formats::Calibration cal = formats::loadCalibration(dir / "calibration.yaml");
  const auto frame = drivers::makeStereoFrame(seq, 100, false, cal.stereo);
  const cv::Mat truth =
      cv::imread((dir / "stereo" / "disparity" / "000100.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(truth.type(), CV_16UC1);
  const StereoResult r = StereoMatcher(defaultOptions(alg)).compute(*frame);
  std::size_t both = 0, good = 0;
  for (int v = 0; v < truth.rows; ++v) {
    for (int u = 0; u < truth.cols; ++u) {
      const float d = r.disparity->at(u, v);
      const int t = truth.at<std::uint16_t>(v, u);
      if (t == 0 || std::isnan(d)) continue;
      ++both;
      good += std::abs(d - t / 256.0) <= 1.0;
    }
  }
  ASSERT_GT(both, 100000u);
  EXPECT_GT(static_cast<double>(good) / both, min_good) << good << " of " << both;
}

TEST(PaperRoom, BlockMatchingDisparityWithinOnePixelOfTruth) {
  expectMatchesTruth(StereoAlgorithm::kBM, 0.9);
}

TEST(PaperRoom, SemiGlobalMatchingDisparityWithinOnePixelOfTruth) {
  expectMatchesTruth(StereoAlgorithm::kSGBM, 0.9);
}

}  // namespace
}  // namespace strata::stereo
