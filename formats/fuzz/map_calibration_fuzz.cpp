// libFuzzer harness: a map_server map (map_server.h: its YAML and the PGM it names) and a
// calibration.yaml (calibration_yaml.h). The input is the YAML, a NUL byte, then the PGM; the
// YAML is also read as a calibration.yaml. Inputs: fuzz/map_calibration/ (the seeds' YAML name
// the image "map.pgm").
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "fuzz_support.h"
#include "strata/formats/calibration_yaml.h"
#include "strata/formats/map_server.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const void* nul = std::memchr(data, 0, size);
  const std::size_t yaml_size =
      nul ? static_cast<std::size_t>(static_cast<const std::uint8_t*>(nul) - data) : size;
  const auto yaml = strata::fuzz::writeInput("map.yaml", data, yaml_size);
  const std::size_t pgm_at = nul ? yaml_size + 1 : size;
  strata::fuzz::writeInput("map.pgm", data + pgm_at, size - pgm_at);
  strata::fuzz::refused([&] { strata::formats::loadMapServerMap(yaml); });
  const auto calibration = strata::fuzz::writeInput("calibration.yaml", data, yaml_size);
  strata::fuzz::refused([&] { strata::formats::loadCalibration(calibration); });
  return 0;
}
