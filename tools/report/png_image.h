// The little of PNG that `strata report` needs: a PNG's size (to check that a map's render
// matches its map_server grid, pixel for pixel) and an 8-bit greyscale encoder (a map that has
// only its PGM is shown as a PNG, since a browser cannot show a PGM).
//
// Contract
// - pngSize() reads the width and height of the IHDR chunk, which the PNG specification puts
//   first; it returns nullopt for bytes that do not start with the PNG signature and an IHDR.
// - encodeGreyPng() writes a valid PNG (colour type 0, bit depth 8, no interlace, filter 0 on
//   every row, zlib at its default level) of width x height pixels, `pixels` row-major with row
//   0 at the top. A pixel count other than width x height, a zero size, or a failure of zlib is
//   a strata::RuntimeError.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace strata::report {

struct ImageSize {
  std::uint32_t width = 0;
  std::uint32_t height = 0;
};

std::optional<ImageSize> pngSize(std::string_view bytes);

std::string encodeGreyPng(const std::vector<std::uint8_t>& pixels, std::uint32_t width,
                          std::uint32_t height);

}  // namespace strata::report
