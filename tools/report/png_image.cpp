#include "png_image.h"

#include <zlib.h>

#include <cstring>

#include "strata/error.h"

namespace strata::report {
namespace {

constexpr char kSignature[] = "\x89PNG\r\n\x1a\n";
constexpr std::size_t kSignatureSize = 8;

std::uint32_t readBigEndian32(const unsigned char* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
         std::uint32_t{p[3]};
}

void appendBigEndian32(std::string& out, std::uint32_t v) {
  out.push_back(static_cast<char>(v >> 24));
  out.push_back(static_cast<char>(v >> 16));
  out.push_back(static_cast<char>(v >> 8));
  out.push_back(static_cast<char>(v));
}

// Length, type, data, then the CRC of type and data.
void appendChunk(std::string& out, const char type[4], std::string_view data) {
  appendBigEndian32(out, static_cast<std::uint32_t>(data.size()));
  const std::size_t type_at = out.size();
  out.append(type, 4);
  out.append(data);
  const auto* crc_from = reinterpret_cast<const Bytef*>(out.data() + type_at);
  appendBigEndian32(out, static_cast<std::uint32_t>(
                             crc32(0L, crc_from, static_cast<uInt>(out.size() - type_at))));
}

}  // namespace

std::optional<ImageSize> pngSize(std::string_view bytes) {
  // Signature (8), IHDR length (4), "IHDR" (4), width (4), height (4).
  if (bytes.size() < kSignatureSize + 16) return std::nullopt;
  if (bytes.compare(0, kSignatureSize, kSignature, kSignatureSize) != 0) return std::nullopt;
  if (bytes.compare(12, 4, "IHDR") != 0) return std::nullopt;
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data());
  return ImageSize{readBigEndian32(p + 16), readBigEndian32(p + 20)};
}

std::string encodeGreyPng(const std::vector<std::uint8_t>& pixels, std::uint32_t width,
                          std::uint32_t height) {
  if (width == 0 || height == 0 || pixels.size() != std::size_t{width} * height) {
    throw RuntimeError("encodeGreyPng: " + std::to_string(pixels.size()) + " pixels for " +
                       std::to_string(width) + " x " + std::to_string(height));
  }
  std::string raw;  // each row behind its filter byte (0: none)
  raw.reserve(std::size_t{width + 1} * height);
  for (std::uint32_t row = 0; row < height; ++row) {
    raw.push_back('\0');
    raw.append(reinterpret_cast<const char*>(pixels.data()) + std::size_t{row} * width, width);
  }
  uLongf packed_size = compressBound(static_cast<uLong>(raw.size()));
  std::string packed(packed_size, '\0');
  if (compress2(reinterpret_cast<Bytef*>(packed.data()), &packed_size,
                reinterpret_cast<const Bytef*>(raw.data()), static_cast<uLong>(raw.size()),
                Z_DEFAULT_COMPRESSION) != Z_OK) {
    throw RuntimeError("encodeGreyPng: zlib could not compress the image");
  }
  packed.resize(packed_size);

  std::string header;
  appendBigEndian32(header, width);
  appendBigEndian32(header, height);
  // Bit depth 8, colour type 0 (grey), deflate, filter method 0, no interlace.
  header += std::string("\x08\x00\x00\x00\x00", 5);
  std::string png(kSignature, kSignatureSize);
  appendChunk(png, "IHDR", header);
  appendChunk(png, "IDAT", packed);
  appendChunk(png, "IEND", {});
  return png;
}

}  // namespace strata::report
