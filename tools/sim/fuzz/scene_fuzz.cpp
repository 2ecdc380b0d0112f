// libFuzzer harness: a scene file for `strata sim` (scene.h: YAML with its limits, the scene
// schema, boxes, the robot and its sensors, the path, a calibration section). Parsing only: no
// rendering. Inputs: fuzz/scene/.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_support.h"
#include "scene.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  strata::fuzz::refused([&] { strata::sim::parseScene(text, "input_scene.yaml"); });
  return 0;
}
