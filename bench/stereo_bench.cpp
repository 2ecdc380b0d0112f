// Per-frame time of the stereo depth path (Lin et al. 2012, section 3.1) at 640 x 480: stereo.bm
// and stereo.sgbm alone, then the depth path (matcher + depth.median_downsample with a = 8 +
// depth.height_filter with its point cloud), then the whole stereo path of pipelines/
// paper_2p5d.yaml (BM_StereoPath*: its matcher params, the depth path, and map.stereo_grid2d's
// projection with eq. (8), per-beam laser filter and grid update), with OpenCV on 1 and 2
// threads (cv::setNumThreads; the argument of each benchmark). The paper reports 120 ms per frame
// on a 2.8 GHz quad core; the target here is <= 30 ms for the BM path on one core.
//
// The frame is frame 100 of the simulated paper room (`build/bin/strata sim scenes/paper_room.yaml
// out/paper_room`, read through the drivers' stereo sequence reader) when that dataset exists,
// else a synthetic random-texture pair with a 20 px disparity; the label says which.
//
// Run: build/bin/stereo_bench [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "depth_filters.h"
#include "stereo_matcher.h"
#include "stereo_test_util.h"  // the synthetic pair of the stereo tests

// map.stereo_grid2d's steps (the mapping family's core library).
#include "laser_scan_inserter_2d.h"
#include "log_odds_grid_2d.h"
#include "stereo_inserter_2d.h"

#ifdef STRATA_HAVE_DRIVERS
#include "stereo_sequence.h"
#include "strata/formats/calibration_yaml.h"
#endif

namespace {

using namespace strata;

struct Frame {
  std::shared_ptr<msg::StereoFrame> frame;
  std::string source;
};

const Frame& benchFrame() {
  static const Frame frame = [] {
#ifdef STRATA_HAVE_DRIVERS
    const std::filesystem::path dir = STRATA_PAPER_ROOM;
    if (std::filesystem::exists(dir / "stereo" / "times.txt")) {
      try {
        const drivers::StereoSequence seq(dir / "stereo");
        const formats::Calibration cal = formats::loadCalibration(dir / "calibration.yaml");
        const std::size_t i = std::min<std::size_t>(100, seq.size() - 1);
        return Frame{drivers::makeStereoFrame(seq, i, false, cal.stereo),
                     "paper_room frame " + std::to_string(i)};
      } catch (const std::exception& e) {
        std::fprintf(stderr, "cannot read %s (%s): synthetic frame instead\n", dir.c_str(),
                     e.what());
      }
    }
#endif
    return Frame{stereo::testing::texturedPair(640, 480, 20), "synthetic 640x480"};
  }();
  return frame;
}

void runMatcher(benchmark::State& state, stereo::StereoAlgorithm alg, bool path) {
  cv::setNumThreads(static_cast<int>(state.range(0)));
  const Frame& f = benchFrame();
  stereo::StereoMatcher matcher(stereo::defaultOptions(alg));
  msg::DepthImage small, filtered;
  std::vector<Eigen::Vector3f> points;
  std::size_t valid = 0, kept = 0;
  for (auto _ : state) {
    const stereo::StereoResult r = matcher.compute(*f.frame);
    valid = r.valid_depths;
    if (path) {
      stereo::medianDownsample(*r.depth, 8, stereo::defaultMinValid(8), &small);
      kept = stereo::heightFilter(small, stereo::HeightFilterOptions{}, &filtered, &points).kept;
    }
    benchmark::DoNotOptimize(r.depth->depth.data());
    benchmark::ClobberMemory();
  }
  const double n = static_cast<double>(f.frame->left.width) * f.frame->left.height;
  state.counters["valid_depth"] = static_cast<double>(valid) / n;
  if (path) state.counters["points_kept"] = static_cast<double>(kept);
  state.SetLabel(f.source);
}

void BM_StereoBM(benchmark::State& s) { runMatcher(s, stereo::StereoAlgorithm::kBM, false); }
void BM_StereoSGBM(benchmark::State& s) { runMatcher(s, stereo::StereoAlgorithm::kSGBM, false); }
// MODE_SGBM_3WAY: OpenCV's multi-threaded SGBM variant (MODE_SGBM itself runs on one thread).
void BM_StereoSGBM3Way(benchmark::State& state) {
  cv::setNumThreads(static_cast<int>(state.range(0)));
  const Frame& f = benchFrame();
  stereo::StereoMatcherOptions o = stereo::defaultOptions(stereo::StereoAlgorithm::kSGBM);
  o.mode = stereo::SgbmMode::kSgbm3Way;
  stereo::StereoMatcher matcher(o);
  std::size_t valid = 0;
  for (auto _ : state) {
    const stereo::StereoResult r = matcher.compute(*f.frame);
    valid = r.valid_depths;
    benchmark::DoNotOptimize(r.depth->depth.data());
  }
  state.counters["valid_depth"] = static_cast<double>(valid) /
                                  (static_cast<double>(f.frame->left.width) * f.frame->left.height);
  state.SetLabel(f.source);
}
void BM_DepthPathBM(benchmark::State& s) { runMatcher(s, stereo::StereoAlgorithm::kBM, true); }
void BM_DepthPathSGBM(benchmark::State& s) { runMatcher(s, stereo::StereoAlgorithm::kSGBM, true); }

// The filters alone, on the BM depth of the frame (single-threaded code, no OpenCV).
void BM_MedianDownsampleAndHeightFilter(benchmark::State& state) {
  const Frame& f = benchFrame();
  cv::setNumThreads(1);
  stereo::StereoMatcher matcher(stereo::defaultOptions(stereo::StereoAlgorithm::kBM));
  const stereo::StereoResult r = matcher.compute(*f.frame);
  msg::DepthImage small, filtered;
  std::vector<Eigen::Vector3f> points;
  for (auto _ : state) {
    stereo::medianDownsample(*r.depth, 8, stereo::defaultMinValid(8), &small);
    stereo::heightFilter(small, stereo::HeightFilterOptions{}, &filtered, &points);
    benchmark::DoNotOptimize(filtered.depth.data());
  }
  state.SetLabel(f.source);
}

// The stereo path of pipelines/paper_2p5d.yaml, one frame per iteration, into one growing grid:
// stereo.bm / stereo.sgbm with block_size 7, median squares a = 8, height filter, then
// map.stereo_grid2d (projection, eq. (8), the per-beam filter against a 541-beam scan every beam
// of which reads 6 m, the band and free updates). The scan's values do not change the work: each
// point is still grouped, compared with its beam's return and judged by its group's quantiles.
void runStereoPath(benchmark::State& state, stereo::StereoAlgorithm alg) {
  cv::setNumThreads(static_cast<int>(state.range(0)));
  const Frame& f = benchFrame();
  stereo::StereoMatcherOptions options = stereo::defaultOptions(alg);
  options.block_size = 7;
  stereo::StereoMatcher matcher(options);
  msg::LaserScan scan;
  scan.angle_min = static_cast<float>(-135 * M_PI / 180);
  scan.angle_increment = static_cast<float>(0.5 * M_PI / 180);
  scan.range_min = 0.05f;
  scan.range_max = 50.f;
  scan.ranges.assign(541, 6.0f);
  mapping::StereoModel model;
  model.max_depth = 6.0;
  mapping::LogOddsGrid2D::Options grid_options;
  grid_options.l_free = -2.0f;
  grid_options.l_min = -4.0f;
  mapping::LogOddsGrid2D grid(grid_options);
  msg::DepthImage small, filtered;
  std::size_t kept = 0;
  for (auto _ : state) {
    const stereo::StereoResult r = matcher.compute(*f.frame);
    stereo::medianDownsample(*r.depth, 8, stereo::defaultMinValid(8), &small);
    stereo::heightFilter(small, stereo::HeightFilterOptions{}, &filtered, nullptr);
    const auto points = mapping::projectDepth(filtered, model);
    const auto survivors = mapping::filterByLaserBeams(points, scan, mapping::BeamFilterOptions{});
    mapping::insertStereoPoints(survivors, Pose2d{1.0, 1.0, 0.3}, model.bound_sigmas, true, &grid);
    kept = survivors.size();
    benchmark::ClobberMemory();
  }
  state.counters["points_inserted"] = static_cast<double>(kept);
  state.SetLabel(f.source);
}
void BM_StereoPathBM(benchmark::State& s) { runStereoPath(s, stereo::StereoAlgorithm::kBM); }
void BM_StereoPathSGBM(benchmark::State& s) { runStereoPath(s, stereo::StereoAlgorithm::kSGBM); }

BENCHMARK(BM_StereoBM)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_StereoSGBM)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_StereoSGBM3Way)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DepthPathBM)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DepthPathSGBM)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_MedianDownsampleAndHeightFilter)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StereoPathBM)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_StereoPathSGBM)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
