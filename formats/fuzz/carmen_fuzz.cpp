// libFuzzer harness: a CARMEN log (carmen.h), read whole, lenient (damaged lines skipped with a
// warning) and strict (the first damaged line an InputError). Inputs: fuzz/carmen/.
#include <cstddef>
#include <cstdint>

#include "fuzz_support.h"
#include "strata/formats/carmen.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = strata::fuzz::writeInput("log.clf", data, size);
  for (const bool strict : {false, true}) {
    strata::fuzz::refused([&] {
      strata::formats::CarmenReader::Options o;
      o.strict = strict;
      o.warn = [](const std::string&) {};
      strata::formats::CarmenReader reader(path, o);
      strata::formats::CarmenRecord r;
      while (reader.next(r)) {
      }
    });
  }
  return 0;
}
