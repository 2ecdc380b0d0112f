// libFuzzer harness: the size an encoded image claims (image_header.h), PNG and JPEG headers,
// and the limit on it. Inputs: fuzz/image_header/.
#include <cstddef>
#include <cstdint>

#include "fuzz_support.h"
#include "strata/formats/image_header.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto claimed = strata::formats::encodedImageSize(data, size);
  if (claimed) strata::fuzz::refused([&] { strata::formats::checkImageSize(*claimed, "input"); });
  return 0;
}
