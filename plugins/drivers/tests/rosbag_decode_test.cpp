// Tests of the ROS1 message decoders (rosbag_decode.h) on payloads serialized by the tests'
// own writers (rosbag_test_bag.h): ROS conventions kept, short, long and lying payloads
// refused, raw and compressed images. The bag container is tested in
// formats/tests/rosbag_test.cpp.
#include "rosbag_decode.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "rosbag_test_bag.h"

namespace strata::drivers {
namespace {

std::vector<std::uint8_t> bytesOf(const std::string& s) { return {s.begin(), s.end()}; }

TEST(RosDecode, LaserScanKeepsRosConventions) {
  const float nan = std::nanf("");
  const auto b = bytesOf(testbag::laserScan(7, 1'500'000'000'250'000'000, {0.f, 1.f, nan, 40.f}));
  msg::LaserScan s;
  decodeLaserScan(b.data(), b.size(), s);
  EXPECT_EQ(s.header.stamp, 1'500'000'000'250'000'000);
  EXPECT_EQ(s.header.frame_id, "laser");
  EXPECT_FLOAT_EQ(s.angle_min, -1.5f);
  EXPECT_FLOAT_EQ(s.angle_increment, 1.0f);
  EXPECT_FLOAT_EQ(s.range_max, 30.f);
  ASSERT_EQ(s.ranges.size(), 4u);  // invalid readings stay
  EXPECT_TRUE(std::isnan(s.ranges[2]));
  EXPECT_FLOAT_EQ(s.ranges[3], 40.f);
  EXPECT_FALSE(s.valid(0));
  EXPECT_TRUE(s.valid(1));
  EXPECT_TRUE(s.intensities.empty());
}

// 2^20 beams pass (formats/limits.h); one more is refused naming the limit.
TEST(RosDecode, ALaserScanOverTheBeamLimitIsRefusedNamingIt) {
  msg::LaserScan s;
  const auto at_limit = bytesOf(testbag::laserScan(1, 5, std::vector<float>(1u << 20, 2.f)));
  decodeLaserScan(at_limit.data(), at_limit.size(), s);
  EXPECT_EQ(s.ranges.size(), 1u << 20);
  const auto over = bytesOf(testbag::laserScan(1, 5, std::vector<float>((1u << 20) + 1, 2.f)));
  try {
    decodeLaserScan(over.data(), over.size(), s);
    FAIL() << "2^20 + 1 beams decoded";
  } catch (const RosDecodeError& e) {
    EXPECT_EQ(std::string(e.what()),
              "LaserScan has 1048577 ranges, over the limit of 1048576 beams per scan");
  }
}

TEST(RosDecode, ShortLongAndLyingPayloadsAreErrors) {
  const std::string good = testbag::laserScan(1, 5, {1.f, 2.f, 3.f});
  auto shorter = bytesOf(good.substr(0, good.size() - 6));
  msg::LaserScan s;
  try {
    decodeLaserScan(shorter.data(), shorter.size(), s);
    ADD_FAILURE();
  } catch (const RosDecodeError& e) {
    EXPECT_NE(std::string(e.what()).find("ranges"), std::string::npos) << e.what();
  }
  auto longer = bytesOf(good + "xy");
  EXPECT_THROW(decodeLaserScan(longer.data(), longer.size(), s), RosDecodeError);
  // A count of 1e9 floats in a 60-byte payload: refused before anything is allocated.
  auto lying = bytesOf(good);
  const std::uint32_t huge = 1'000'000'000;
  std::memcpy(lying.data() + 4 + 8 + 4 + 5 + 7 * 4, &huge, 4);
  EXPECT_THROW(decodeLaserScan(lying.data(), lying.size(), s), RosDecodeError);
  EXPECT_THROW(decodeLaserScan(nullptr, 0, s), RosDecodeError);
}

TEST(RosDecode, OdometryBecomesPlanar) {
  const auto b = bytesOf(testbag::odometry(3, 42, 1.5, -2.0, 2.5, 0.3, -0.1));
  msg::Odometry o;
  decodeOdometry(b.data(), b.size(), o);
  EXPECT_EQ(o.header.stamp, 42);
  EXPECT_EQ(o.header.frame_id, "odom");
  EXPECT_EQ(o.child_frame_id, "base_link");
  EXPECT_DOUBLE_EQ(o.pose.x, 1.5);
  EXPECT_DOUBLE_EQ(o.pose.y, -2.0);
  EXPECT_NEAR(o.pose.theta, 2.5, 1e-12);
  EXPECT_DOUBLE_EQ(o.vx, 0.3);
  EXPECT_DOUBLE_EQ(o.wz, -0.1);
  EXPECT_EQ(b.size(), 4u + 8 + 4 + 4 + 4 + 9 + 680);  // Intel's /odom messages are 713 bytes
}

TEST(RosDecode, TfMessageTransforms) {
  const auto b = bytesOf(testbag::tfMessage(9, "odom", "base_link", 1.0, 2.0, -1.0));
  std::vector<RosTransform> t;
  decodeTfMessage(b.data(), b.size(), t);
  ASSERT_EQ(t.size(), 1u);
  EXPECT_EQ(t[0].header.frame_id, "odom");
  EXPECT_EQ(t[0].child_frame_id, "base_link");
  EXPECT_DOUBLE_EQ(t[0].translation.y(), 2.0);
  EXPECT_NEAR(yawOf(t[0].rotation.x(), t[0].rotation.y(), t[0].rotation.z(), t[0].rotation.w()),
              -1.0, 1e-12);
}

TEST(RosDecode, ImagesRawAndCompressed) {
  const auto raw = bytesOf(testbag::image(5, 4, 3, "rgb8", 3));
  msg::CameraImage img;
  decodeImage(raw.data(), raw.size(), img);
  EXPECT_EQ(img.image.width, 4u);
  EXPECT_EQ(img.image.height, 3u);
  EXPECT_EQ(img.image.encoding, "rgb8");
  EXPECT_EQ(img.image.step, 12u);
  EXPECT_EQ(img.image.data.size(), 36u);
  EXPECT_EQ(img.header.frame_id, "camera");
  const auto yuv = bytesOf(testbag::image(5, 4, 3, "yuv422", 2));
  EXPECT_THROW(decodeImage(yuv.data(), yuv.size(), img), RosDecodeError);

  cv::Mat grey(5, 7, CV_8UC1);
  for (int r = 0; r < 5; ++r)
    for (int c = 0; c < 7; ++c) grey.at<std::uint8_t>(r, c) = static_cast<std::uint8_t>(r * 7 + c);
  std::vector<std::uint8_t> png;
  ASSERT_TRUE(cv::imencode(".png", grey, png));
  const auto msg = bytesOf(testbag::compressedImage(6, "png", std::string(png.begin(), png.end())));
  decodeCompressedImage(msg.data(), msg.size(), img);
  EXPECT_EQ(img.image.encoding, "mono8");
  EXPECT_EQ(img.image.width, 7u);
  EXPECT_EQ(img.image.height, 5u);
  EXPECT_EQ(img.image.data[12], 12);
  EXPECT_EQ(img.header.stamp, 6);

  cv::Mat colour(4, 4, CV_8UC3, cv::Scalar(10, 20, 30));
  std::vector<std::uint8_t> jpg;
  ASSERT_TRUE(cv::imencode(".jpg", colour, jpg));
  const auto jmsg =
      bytesOf(testbag::compressedImage(7, "jpeg", std::string(jpg.begin(), jpg.end())));
  decodeCompressedImage(jmsg.data(), jmsg.size(), img);
  EXPECT_EQ(img.image.encoding, "bgr8");
  EXPECT_NEAR(img.image.data[0], 10, 3);
  EXPECT_NEAR(img.image.data[2], 30, 3);

  const auto junk = bytesOf(testbag::compressedImage(7, "jpeg", "not an image"));
  EXPECT_THROW(decodeCompressedImage(junk.data(), junk.size(), img), RosDecodeError);

  // OpenCV's own JPEG, its frame header edited to claim 60000 x 60000 pixels (10 GB decoded):
  // refused from the header, naming the limit, before the decoder allocates.
  std::string big(jpg.begin(), jpg.end());
  std::size_t sof = 2;
  while (sof + 4 < big.size() && static_cast<std::uint8_t>(big[sof + 1]) != 0xC0) {
    sof += 2 + (static_cast<std::uint8_t>(big[sof + 2]) << 8 | static_cast<std::uint8_t>(big[sof + 3]));
  }
  ASSERT_LT(sof + 9, big.size()) << "no SOF0 in OpenCV's JPEG";
  big.replace(sof + 5, 4, std::string("\xea\x60\xea\x60", 4));
  const auto bomb = bytesOf(testbag::compressedImage(8, "jpeg", big));
  try {
    decodeCompressedImage(bomb.data(), bomb.size(), img);
    FAIL() << "a JPEG claiming 60000x60000 decoded";
  } catch (const RosDecodeError& e) {
    EXPECT_EQ(std::string(e.what()),
              "compressed image (format 'jpeg'): its JPEG header claims 60000x60000 pixels, over "
              "the limit (16384 a side, 67108864 pixels)");
  }
  // A raw Image claiming the same: refused before its data is compared with its size.
  testbag::Bytes claim;
  claim.header(0, 9, "camera").u32(60000).u32(60000).str("mono8").u8(0).u32(60000).str("abc");
  const auto claimed = bytesOf(claim.str());
  try {
    decodeImage(claimed.data(), claimed.size(), img);
    FAIL() << "an Image claiming 60000x60000 decoded";
  } catch (const RosDecodeError& e) {
    EXPECT_NE(std::string(e.what()).find("claims 60000x60000 pixels, over the limit"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace strata::drivers
