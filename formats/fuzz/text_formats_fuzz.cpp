// libFuzzer harness: the line formats, TUM trajectories (tum.h) and relations files
// (relations.h), the same input as each. Inputs: fuzz/text_formats/.
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>

#include "fuzz_support.h"
#include "strata/formats/relations.h"
#include "strata/formats/tum.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  strata::fuzz::refused([&] {
    std::istringstream in(text);
    strata::formats::readTumTrajectory(in, "input.tum");
  });
  strata::fuzz::refused([&] {
    std::istringstream in(text);
    strata::formats::readRelations(in, "input.relations");
  });
  return 0;
}
