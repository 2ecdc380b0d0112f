// Reading a ROS bag: the whole Intel bag (45 bz2 chunks, 13,631 scans, 26,915 odometry
// messages, 4 MB on disk, 35 MB uncompressed) through formats::RosbagReader, decoding every
// scan and odometry message into Strata messages (the drivers' decoders); and opening it for its
// summary (index only).
//
//   build/bin/rosbag_bench
#include <benchmark/benchmark.h>

#include <filesystem>

#include "rosbag_decode.h"
#include "strata/formats/rosbag.h"

namespace {

using strata::formats::RosbagMessageView;
using strata::formats::RosbagReader;

const std::filesystem::path kIntelBag = STRATA_INTEL_BAG;

void BM_IntelReadDecodeScansAndOdom(benchmark::State& state) {
  if (!std::filesystem::exists(kIntelBag)) {
    state.SkipWithError("the Intel bag is not in ../shared/data");
    return;
  }
  std::size_t scans = 0, odoms = 0;
  for (auto _ : state) {
    RosbagReader reader(kIntelBag);
    const auto* scan_conn = reader.connectionsOf("/scan").at(0);
    const auto* odom_conn = reader.connectionsOf("/odom").at(0);
    scans = odoms = 0;
    RosbagMessageView m;
    while (reader.next(m)) {
      // A fresh message each time, as the driver must (messages are shared and immutable).
      if (m.connection == scan_conn) {
        auto scan = std::make_shared<strata::msg::LaserScan>();
        strata::drivers::decodeLaserScan(m.data, m.size, *scan);
        benchmark::DoNotOptimize(scan->ranges.data());
        ++scans;
      } else if (m.connection == odom_conn) {
        auto odom = std::make_shared<strata::msg::Odometry>();
        strata::drivers::decodeOdometry(m.data, m.size, *odom);
        benchmark::DoNotOptimize(odom->pose.x);
        ++odoms;
      }
    }
  }
  state.counters["scans"] = static_cast<double>(scans);
  state.counters["odom"] = static_cast<double>(odoms);
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(std::filesystem::file_size(kIntelBag)));
}
BENCHMARK(BM_IntelReadDecodeScansAndOdom)->Unit(benchmark::kMillisecond)->MinTime(3.0);

// What `strata info` pays: the bag header, the index section and the chunk headers.
void BM_IntelOpenForSummary(benchmark::State& state) {
  if (!std::filesystem::exists(kIntelBag)) {
    state.SkipWithError("the Intel bag is not in ../shared/data");
    return;
  }
  for (auto _ : state) {
    RosbagReader reader(kIntelBag);
    benchmark::DoNotOptimize(reader.connections().size());
  }
}
BENCHMARK(BM_IntelOpenForSummary)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
