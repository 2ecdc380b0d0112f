// The size an encoded image claims in its header, read before it is decoded, and the limit on
// it: a decoder allocates width x height x channels from the header alone, so a 100-byte file
// can ask for gigabytes. PNG (the IHDR chunk, ISO/IEC 15948) and JPEG (the first
// start-of-frame marker, ITU T.81 B.2.2) are read; those are the formats of stereo sequences
// and of ROS CompressedImage messages.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

namespace strata::formats {

inline constexpr std::uint32_t kMaxImageSide = 16384;          // pixels, either side
inline constexpr std::uint64_t kMaxImagePixels = 1ull << 26;   // 67108864 (64 Mpixel)

struct ImageSize {
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  const char* format = "";  // "PNG" or "JPEG"
};

// The size in the header of `n` bytes of PNG or JPEG. nullopt: neither format, or the header
// is cut or damaged before it says.
std::optional<ImageSize> encodedImageSize(const std::uint8_t* data, std::size_t n);

// The same for a file, reading at most its first 1 MiB (a JPEG's frame header follows its
// metadata segments). Throws InputError if the file cannot be read.
std::optional<ImageSize> imageFileSize(const std::filesystem::path& file);

// Throws InputError "WHAT: its PNG header claims 100000x100000 pixels, over the limit (16384
// a side, 67108864 pixels)" when `size` is zero or over the limit.
void checkImageSize(const ImageSize& size, const std::string& what);

}  // namespace strata::formats
