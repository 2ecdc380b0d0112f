#include "strata/formats/image_header.h"

#include <algorithm>
#include <array>
#include <fstream>
#include <vector>

#include "strata/error.h"

namespace strata::formats {
namespace {

std::uint32_t be16(const std::uint8_t* p) { return std::uint32_t(p[0]) << 8 | p[1]; }
std::uint32_t be32(const std::uint8_t* p) { return be16(p) << 16 | be16(p + 2); }

std::optional<ImageSize> pngSize(const std::uint8_t* d, std::size_t n) {
  // Signature (8), then the first chunk: length (4), "IHDR", width (4), height (4).
  static constexpr std::array<std::uint8_t, 8> kSignature = {0x89, 'P', 'N', 'G',
                                                             '\r', '\n', 0x1a, '\n'};
  if (n < 24 || !std::equal(kSignature.begin(), kSignature.end(), d)) return std::nullopt;
  if (!std::equal(d + 12, d + 16, "IHDR")) return std::nullopt;
  return ImageSize{be32(d + 16), be32(d + 20), "PNG"};
}

std::optional<ImageSize> jpegSize(const std::uint8_t* d, std::size_t n) {
  if (n < 4 || d[0] != 0xFF || d[1] != 0xD8) return std::nullopt;  // SOI
  std::size_t p = 2;
  while (p + 4 <= n) {
    if (d[p] != 0xFF) return std::nullopt;  // segments follow one another
    const std::uint8_t marker = d[p + 1];
    if (marker == 0xFF) {  // fill byte
      ++p;
      continue;
    }
    // Markers without a length: TEM, RSTn; SOS starts entropy-coded data (no frame seen).
    if (marker == 0x01 || (marker >= 0xD0 && marker <= 0xD7)) {
      p += 2;
      continue;
    }
    if (marker == 0xDA || marker == 0xD9) return std::nullopt;
    const std::size_t len = be16(d + p + 2);
    if (len < 2) return std::nullopt;
    // SOF0-SOF15 except DHT (C4), JPG (C8) and DAC (CC): precision (1), height (2), width (2).
    if (marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC) {
      if (p + 9 > n || len < 7) return std::nullopt;
      return ImageSize{be16(d + p + 7), be16(d + p + 5), "JPEG"};
    }
    p += 2 + len;
  }
  return std::nullopt;
}

}  // namespace

std::optional<ImageSize> encodedImageSize(const std::uint8_t* data, std::size_t n) {
  if (data == nullptr) return std::nullopt;
  if (auto s = pngSize(data, n)) return s;
  return jpegSize(data, n);
}

std::optional<ImageSize> imageFileSize(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError("cannot open image '" + file.string() + "'");
  std::vector<std::uint8_t> head(1 << 20);
  in.read(reinterpret_cast<char*>(head.data()), static_cast<std::streamsize>(head.size()));
  return encodedImageSize(head.data(), static_cast<std::size_t>(in.gcount()));
}

void checkImageSize(const ImageSize& size, const std::string& what) {
  const std::string claim = std::string(size.format) + " header claims " +
                            std::to_string(size.width) + "x" + std::to_string(size.height) +
                            " pixels";
  if (size.width == 0 || size.height == 0) {
    throw InputError(what + ": its " + claim + " (an empty image: corrupt)");
  }
  if (size.width > kMaxImageSide || size.height > kMaxImageSide ||
      std::uint64_t{size.width} * size.height > kMaxImagePixels) {
    throw InputError(what + ": its " + claim + ", over the limit (" +
                     std::to_string(kMaxImageSide) + " a side, " +
                     std::to_string(kMaxImagePixels) + " pixels)");
  }
}

}  // namespace strata::formats
