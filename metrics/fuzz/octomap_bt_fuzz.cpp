// libFuzzer harness: an OctoMap binary tree (.bt) read back by loadOcTree() (voxel_eval.h),
// what `strata eval` reads of a 3D map and its ground truth. Inputs: fuzz/octomap_bt/ (the
// simulated room's ground truth and a mapped tree).
#include <cstddef>
#include <cstdint>

#include "fuzz_support.h"
#include "voxel_eval.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = strata::fuzz::writeInput("tree.bt", data, size);
  strata::fuzz::refused([&] { strata::eval::loadOcTree(path.string()); });
  return 0;
}
