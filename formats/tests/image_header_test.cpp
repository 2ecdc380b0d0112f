// image_header.h: the size a PNG or JPEG header claims, read without decoding, and the limit
// on it. The headers are written here byte by byte from the format descriptions.
#include "strata/formats/image_header.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "strata/error.h"

namespace {

using strata::formats::checkImageSize;
using strata::formats::encodedImageSize;
using strata::formats::ImageSize;

using Bytes = std::vector<std::uint8_t>;

void be16(Bytes& b, std::uint32_t v) {
  b.push_back(static_cast<std::uint8_t>(v >> 8));
  b.push_back(static_cast<std::uint8_t>(v));
}
void be32(Bytes& b, std::uint32_t v) {
  be16(b, v >> 16);
  be16(b, v & 0xFFFF);
}

Bytes png(std::uint32_t w, std::uint32_t h) {
  Bytes b = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  be32(b, 13);
  for (char c : std::string("IHDR")) b.push_back(static_cast<std::uint8_t>(c));
  be32(b, w);
  be32(b, h);
  for (std::uint8_t x : {8, 2, 0, 0, 0, 0, 0, 0, 0}) b.push_back(x);  // depth, colour, ..., CRC
  return b;
}

// SOI, an APP0 segment and a comment before the frame header, as cameras write them.
Bytes jpeg(std::uint32_t w, std::uint32_t h, std::uint8_t sof = 0xC0) {
  Bytes b = {0xFF, 0xD8, 0xFF, 0xE0};
  be16(b, 16);
  for (char c : std::string("JFIF")) b.push_back(static_cast<std::uint8_t>(c));
  for (std::uint8_t x : {0, 1, 1, 0, 0, 1, 0, 1, 0, 0}) b.push_back(x);
  b.insert(b.end(), {0xFF, 0xFE});
  be16(b, 2 + 5);
  for (char c : std::string("hello")) b.push_back(static_cast<std::uint8_t>(c));
  b.insert(b.end(), {0xFF, 0xC4});  // a DHT before the frame: not a frame header
  be16(b, 2 + 3);
  b.insert(b.end(), {0, 0, 0});
  b.insert(b.end(), {0xFF, sof});
  be16(b, 8 + 3 * 3);
  b.push_back(8);
  be16(b, h);
  be16(b, w);
  b.push_back(3);
  for (std::uint8_t x : {1, 0x22, 0, 2, 0x11, 1, 3, 0x11, 1}) b.push_back(x);
  b.insert(b.end(), {0xFF, 0xD9});
  return b;
}

TEST(ImageHeader, ReadsTheSizeOfPngAndJpegHeaders) {
  const Bytes p = png(640, 480);
  const auto ps = encodedImageSize(p.data(), p.size());
  ASSERT_TRUE(ps);
  EXPECT_EQ(ps->width, 640u);
  EXPECT_EQ(ps->height, 480u);
  EXPECT_STREQ(ps->format, "PNG");
  for (std::uint8_t sof : {0xC0, 0xC1, 0xC2}) {  // baseline, extended, progressive
    const Bytes j = jpeg(1280, 720, sof);
    const auto js = encodedImageSize(j.data(), j.size());
    ASSERT_TRUE(js) << int(sof);
    EXPECT_EQ(js->width, 1280u);
    EXPECT_EQ(js->height, 720u);
    EXPECT_STREQ(js->format, "JPEG");
  }
}

TEST(ImageHeader, CutOrForeignHeadersSayNothing) {
  for (const Bytes& whole : {png(640, 480), jpeg(640, 480)}) {
    // Every cut before the size fields ends, down to nothing.
    const std::size_t sized = whole[0] == 0x89 ? 24 : whole.size() - 12;
    for (std::size_t n = 0; n < sized; ++n) {
      EXPECT_FALSE(encodedImageSize(whole.data(), n)) << n << " of " << whole.size();
    }
  }
  const std::string bmp = "BM6\x10\x0e\x00\x00\x00\x00\x00";
  EXPECT_FALSE(encodedImageSize(reinterpret_cast<const std::uint8_t*>(bmp.data()), bmp.size()));
  Bytes scan_first = {0xFF, 0xD8, 0xFF, 0xDA, 0x00, 0x08, 1, 2, 3, 4, 5, 6};  // SOS, no frame
  EXPECT_FALSE(encodedImageSize(scan_first.data(), scan_first.size()));
  Bytes zero_length = {0xFF, 0xD8, 0xFF, 0xE0, 0x00, 0x00, 0xFF, 0xC0};
  EXPECT_FALSE(encodedImageSize(zero_length.data(), zero_length.size()));
}

TEST(ImageHeader, SizesOverTheLimitAreRefusedNamingIt) {
  EXPECT_NO_THROW(checkImageSize({4096, 4096, "PNG"}, "a.png"));
  EXPECT_NO_THROW(checkImageSize({16384, 4096, "PNG"}, "a.png"));  // 64 Mpixel exactly
  const std::vector<ImageSize> over = {
      {100000, 100000, "PNG"}, {16385, 1, "PNG"}, {1, 16385, "JPEG"}, {16384, 4097, "JPEG"}};
  for (const ImageSize& s : over) {
    try {
      checkImageSize(s, "img.png");
      ADD_FAILURE() << s.width << "x" << s.height << " accepted";
    } catch (const strata::InputError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("img.png: its " + std::string(s.format) + " header claims " +
                          std::to_string(s.width) + "x" + std::to_string(s.height) + " pixels"),
                std::string::npos)
          << what;
      EXPECT_NE(what.find("over the limit (16384 a side, 67108864 pixels)"), std::string::npos)
          << what;
    }
  }
  EXPECT_THROW(checkImageSize({0, 480, "PNG"}, "empty.png"), strata::InputError);
}

}  // namespace
