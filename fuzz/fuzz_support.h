// Helpers for the libFuzzer harnesses (cmake/StrataFuzz.cmake).
//
// - InputFile: the readers that take a path get the input through a file in one folder per
//   process under /dev/shm (else the temp folder), rewritten for every input.
// - refused(): what a harness does with the exception a reader throws on bad input: nothing,
//   since a clear refusal is the reader doing its job; std::bad_alloc (a size taken from the
//   input and allocated) aborts, so that the fuzzer reports it.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <new>
#include <string>

namespace strata::fuzz {

inline const std::filesystem::path& workDir() {
  static const std::filesystem::path dir = [] {
    std::filesystem::path base = std::filesystem::exists("/dev/shm")
                                     ? std::filesystem::path("/dev/shm")
                                     : std::filesystem::temp_directory_path();
    base /= "strata_fuzz_" + std::to_string(::getpid());
    std::filesystem::create_directories(base);
    return base;
  }();
  return dir;
}

// Writes `size` bytes to workDir()/name and returns the path.
inline std::filesystem::path writeInput(const std::string& name, const std::uint8_t* data,
                                        std::size_t size) {
  const std::filesystem::path p = workDir() / name;
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return p;
}

// Runs `f`; a reader's exception is a refusal, an allocation failure a finding.
template <typename F>
void refused(F&& f) {
  try {
    f();
  } catch (const std::bad_alloc&) {
    std::abort();
  } catch (const std::exception&) {
  }
}

}  // namespace strata::fuzz
