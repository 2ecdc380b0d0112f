// libFuzzer harness: a ROS1 bag 2.0 (rosbag.h): record headers, the index, chunks (none, bz2,
// lz4), read whole, lenient and strict. Inputs: fuzz/rosbag/ (rosbag.dict: the header fields).
#include <cstddef>
#include <cstdint>

#include "fuzz_support.h"
#include "strata/formats/rosbag.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = strata::fuzz::writeInput("input.bag", data, size);
  for (const bool strict : {false, true}) {
    strata::fuzz::refused([&] {
      strata::formats::RosbagReader::Options o;
      o.strict = strict;
      o.warn = [](const std::string&) {};
      strata::formats::RosbagReader reader(path, o);
      strata::formats::RosbagMessageView m;
      std::size_t bytes = 0;
      while (reader.next(m)) bytes += m.size;
      (void)bytes;
    });
  }
  return 0;
}
