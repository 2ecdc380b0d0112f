// libFuzzer harness: a sweep file (sweep_file.h: YAML with its limits, the sweep schema, axes,
// datasets, variants, the points' overrides). Inputs: fuzz/sweep/.
#include <cstddef>
#include <cstdint>

#include "fuzz_support.h"
#include "sweep_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = strata::fuzz::writeInput("input_sweep.yaml", data, size);
  strata::fuzz::refused([&] { strata::sweep::loadSweepFile(path); });
  return 0;
}
