// Tests of RosbagReader (the bag format) and the ROS1 message decoders, on the Intel bag and on
// synthetic bags written by the test-only writer, including every way of cutting a bag.
#include "rosbag_reader.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "rosbag_decode.h"
#include "rosbag_test_bag.h"
#include "strata/error.h"

namespace strata::drivers {
namespace {

namespace fs = std::filesystem;
using testbag::BagWriter;

const fs::path kIntelBag = STRATA_INTEL_BAG;

#define SKIP_WITHOUT(path) \
  if (!fs::exists(path)) GTEST_SKIP() << "data not found: " << (path)

struct Played {
  std::vector<std::string> topics;
  std::vector<std::string> payloads;
  std::vector<Time> times;
  std::vector<std::string> warnings;
};

Played playAll(const fs::path& path, bool strict = false) {
  Played p;
  RosbagReader::Options options;
  options.strict = strict;
  options.warn = [&p](const std::string& w) { p.warnings.push_back(w); };
  RosbagReader reader(path, options);
  RosbagMessageView m;
  while (reader.next(m)) {
    p.topics.push_back(m.connection->topic);
    p.payloads.emplace_back(reinterpret_cast<const char*>(m.data), m.size);
    p.times.push_back(m.time);
  }
  EXPECT_DOUBLE_EQ(reader.progress(), 1.0);
  return p;
}

bool anyContains(const std::vector<std::string>& texts, const std::string& a,
                 const std::string& b = "") {
  for (const auto& t : texts) {
    if (t.find(a) != std::string::npos && t.find(b) != std::string::npos) return true;
  }
  return false;
}

std::string joinedWarnings(const std::vector<std::string>& w) {
  std::string s;
  for (const auto& x : w) s += x + "\n";
  return s;
}

// A bag with a scan and an odom topic, `chunks` chunks of 5 messages each.
BagWriter smallBag(const std::string& compression, int chunks = 3) {
  BagWriter w(compression);
  const auto scan = w.connection("/scan", kRosLaserScan.name, kRosLaserScan.md5sum);
  const auto odom = w.connection("/odom", kRosOdometry.name, kRosOdometry.md5sum);
  std::uint32_t seq = 0;
  for (int c = 0; c < chunks; ++c) {
    for (int i = 0; i < 5; ++i, ++seq) {
      const Time t = 1'000'000'000'000 + seq * 100'000'000LL;
      if (i % 2 == 0) {
        w.message(scan, t, testbag::laserScan(seq, t, {1.f, 2.f, float(seq)}));
      } else {
        w.message(odom, t, testbag::odometry(seq, t, seq * 0.1, 0.0, 0.0));
      }
    }
    w.closeChunk();
  }
  return w;
}

TEST(RosbagReader, IntelIndexGivesTheSummaryWithoutPlaying) {
  SKIP_WITHOUT(kIntelBag);
  std::vector<std::string> warnings;
  RosbagReader::Options options;
  options.warn = [&](const std::string& w) { warnings.push_back(w); };
  RosbagReader reader(kIntelBag, options);
  EXPECT_TRUE(reader.indexed());
  EXPECT_TRUE(warnings.empty()) << joinedWarnings(warnings);
  EXPECT_EQ(reader.compression(), "bz2");
  EXPECT_EQ(reader.chunkCount(), 45u);
  EXPECT_EQ(reader.topics(), (std::vector<std::string>{"/odom", "/scan", "/tf", "/tf_static"}));
  ASSERT_EQ(reader.connectionsOf("/scan").size(), 1u);
  const RosbagConnection& scan = *reader.connectionsOf("/scan")[0];
  const RosbagConnection& odom = *reader.connectionsOf("/odom")[0];
  const RosbagConnection& tf = *reader.connectionsOf("/tf")[0];
  EXPECT_EQ(scan.type, kRosLaserScan.name);
  EXPECT_EQ(scan.md5sum, kRosLaserScan.md5sum);  // the md5sums we check against are the bag's
  EXPECT_EQ(odom.type, kRosOdometry.name);
  EXPECT_EQ(odom.md5sum, kRosOdometry.md5sum);
  EXPECT_EQ(tf.type, kRosTfMessage.name);
  EXPECT_EQ(tf.md5sum, kRosTfMessage.md5sum);
  EXPECT_NE(scan.message_definition.find("float32[] ranges"), std::string::npos);
  EXPECT_EQ(scan.messages, 13631u);
  EXPECT_EQ(odom.messages, 26915u);
  EXPECT_LE(reader.start(), scan.first);
  EXPECT_LT(scan.first, scan.last);
  EXPECT_LE(scan.last, reader.end());
  EXPECT_EQ(scan.first / kNanosPerSecond, 976052857);
  EXPECT_NEAR(toSeconds(reader.end() - reader.start()), 2691.0, 5.0);  // about 45 minutes
  EXPECT_DOUBLE_EQ(reader.progress(), 0.0);                            // nothing decompressed yet
}

TEST(RosbagReader, IntelPlaysEveryMessageInBagOrder) {
  SKIP_WITHOUT(kIntelBag);
  RosbagReader reader(kIntelBag);
  RosbagMessageView m;
  std::map<std::string, std::size_t> counts;
  std::size_t scans_decoded = 0;
  msg::LaserScan scan;
  std::optional<Time> last_record_time;
  std::size_t record_time_backwards = 0;
  double last_progress = 0.0;
  while (reader.next(m)) {
    ++counts[m.connection->topic];
    if (last_record_time && m.time < *last_record_time) ++record_time_backwards;
    last_record_time = m.time;
    if (m.connection->topic == "/scan") {
      decodeLaserScan(m.data, m.size, scan);
      ASSERT_EQ(scan.ranges.size(), 180u);
      ++scans_decoded;
    }
    EXPECT_GE(reader.progress(), last_progress);
    last_progress = reader.progress();
  }
  EXPECT_EQ(counts["/scan"], 13631u);
  EXPECT_EQ(counts["/odom"], 26915u);
  EXPECT_EQ(scans_decoded, 13631u);
  EXPECT_EQ(reader.damagedChunks(), 0u);
  EXPECT_DOUBLE_EQ(reader.progress(), 1.0);
  EXPECT_EQ(reader.messagesRead(),
            counts["/scan"] + counts["/odom"] + counts["/tf"] + counts["/tf_static"]);
  (void)record_time_backwards;
}

TEST(RosbagReader, RoundTripsEachCompression) {
  for (const std::string compression : {"none", "bz2", "lz4"}) {
    SCOPED_TRACE(compression);
    BagWriter w = smallBag(compression);
    const fs::path path = testbag::writeTemp(w.write(), compression);
    RosbagReader reader(path);
    EXPECT_TRUE(reader.indexed());
    EXPECT_EQ(reader.compression(), compression);
    EXPECT_EQ(reader.chunkCount(), 3u);
    EXPECT_EQ(reader.connectionsOf("/scan")[0]->messages, 9u);
    EXPECT_EQ(reader.connectionsOf("/odom")[0]->messages, 6u);
    EXPECT_EQ(reader.connectionsOf("/scan")[0]->first, w.messages().front().time);
    EXPECT_EQ(reader.connectionsOf("/scan")[0]->last, w.messages().back().time);
    EXPECT_EQ(reader.start(), w.messages().front().time);
    EXPECT_EQ(reader.end(), w.messages().back().time);
    const Played p = playAll(path);
    ASSERT_EQ(p.payloads.size(), w.messages().size());
    for (std::size_t i = 0; i < p.payloads.size(); ++i) {
      EXPECT_EQ(p.payloads[i], w.messages()[i].payload);
      EXPECT_EQ(p.times[i], w.messages()[i].time);
    }
    EXPECT_TRUE(p.warnings.empty()) << joinedWarnings(p.warnings);
    fs::remove(path);
  }
}

// Every cut offset of a small bag: never a crash; exactly the complete messages before the
// cut for uncompressed chunks (at least those of complete chunks for compressed ones), always
// a prefix of the full sequence, and a warning naming the file and the offset.
TEST(RosbagReader, TruncatedAnywhereKeepsTheMessagesBeforeTheCut) {
  for (const std::string compression : {"none", "bz2", "lz4"}) {
    SCOPED_TRACE(compression);
    BagWriter w = smallBag(compression);
    const std::string bag = w.write();
    std::size_t cuts = 0;
    for (std::size_t cut = 13; cut < bag.size(); ++cut) {
      SCOPED_TRACE("cut at " + std::to_string(cut));
      const fs::path path = testbag::writeTemp(bag.substr(0, cut), "cut");
      Played p;
      try {
        p = playAll(path);
      } catch (const InputError& e) {
        // Only a cut inside the bag header record itself leaves nothing to read.
        EXPECT_LT(cut, w.chunks().front().pos);
        EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos);
        fs::remove(path);
        continue;
      }
      std::size_t complete = 0, before_cut = 0, started = 0;
      for (const auto& m : w.messages()) {
        const auto& c = w.chunks()[m.chunk];
        if (c.end <= cut) ++complete;
        if (m.end_in_file <= cut && c.data_pos <= cut) ++before_cut;
        if (c.data_pos < cut) ++started;
      }
      ASSERT_LE(p.payloads.size(), w.messages().size());
      for (std::size_t i = 0; i < p.payloads.size(); ++i) {
        ASSERT_EQ(p.payloads[i], w.messages()[i].payload) << "message " << i;
      }
      if (compression == "none") {
        EXPECT_EQ(p.payloads.size(), before_cut);
      } else {
        EXPECT_GE(p.payloads.size(), complete);
        EXPECT_LE(p.payloads.size(), started);
      }
      EXPECT_TRUE(anyContains(p.warnings, path.string(), std::to_string(cut)))
          << joinedWarnings(p.warnings);
      // Strict mode turns the damage into an InputError (or plays a bag that lost only
      // its index section's tail... which is still damage).
      EXPECT_THROW(playAll(path, true), InputError);
      fs::remove(path);
      ++cuts;
    }
    EXPECT_GT(cuts, 500u);
  }
}

TEST(RosbagReader, CutInsideAChunkNamesTheChunkAndTheCount) {
  BagWriter w = smallBag("none");
  const std::string bag = w.write();
  // Cut in the middle of the second chunk's third message.
  const auto& second = w.chunks()[1];
  const std::uint64_t cut = w.messages()[7].end_in_file - 10;
  ASSERT_GT(cut, second.data_pos);
  const fs::path path = testbag::writeTemp(bag.substr(0, cut), "midchunk");
  const Played p = playAll(path);
  EXPECT_EQ(p.payloads.size(), 7u);  // 5 of the first chunk, 2 complete ones of the second
  EXPECT_TRUE(anyContains(p.warnings, "inside the chunk at offset " + std::to_string(second.pos),
                          "2 complete messages"))
      << joinedWarnings(p.warnings);
  EXPECT_TRUE(
      anyContains(p.warnings, path.string() + ": the file is cut at byte " + std::to_string(cut)))
      << joinedWarnings(p.warnings);
  fs::remove(path);
}

TEST(RosbagReader, CorruptBz2ChunkIsLostAndTheOthersAreRead) {
  BagWriter w = smallBag("bz2");
  std::string bag = w.write();
  const auto& middle = w.chunks()[1];
  // Garble the middle of the compressed data: bzip2's block CRC catches it.
  for (std::uint64_t i = middle.data_pos + 20; i < middle.data_pos + 40; ++i) bag[i] ^= 0x5a;
  const fs::path path = testbag::writeTemp(bag, "corrupt");
  const Played p = playAll(path);
  ASSERT_EQ(p.payloads.size(), 10u);
  for (std::size_t i = 0; i < 5; ++i) EXPECT_EQ(p.payloads[i], w.messages()[i].payload);
  for (std::size_t i = 5; i < 10; ++i) EXPECT_EQ(p.payloads[i], w.messages()[i + 5].payload);
  EXPECT_TRUE(anyContains(p.warnings, path.string() + ": offset " + std::to_string(middle.pos),
                          "its 5 messages are lost"))
      << joinedWarnings(p.warnings);
  EXPECT_TRUE(anyContains(p.warnings, "bz2 data is corrupt")) << joinedWarnings(p.warnings);
  try {
    playAll(path, true);
    ADD_FAILURE() << "strict mode must throw";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("offset " + std::to_string(middle.pos)),
              std::string::npos);
  }
  fs::remove(path);
}

TEST(RosbagReader, CorruptLz4ChunkIsLost) {
  BagWriter w = smallBag("lz4");
  std::string bag = w.write();
  const auto& first = w.chunks()[0];
  // Break the frame's magic number.
  bag[first.data_pos] ^= 0x7f;
  const fs::path path = testbag::writeTemp(bag, "lz4corrupt");
  const Played p = playAll(path);
  EXPECT_EQ(p.payloads.size(), 10u);
  EXPECT_TRUE(anyContains(p.warnings, "offset " + std::to_string(first.pos), "lz4"))
      << joinedWarnings(p.warnings);
  fs::remove(path);
}

TEST(RosbagReader, UnknownCompressionIsAnErrorNamingIt) {
  BagWriter w = smallBag("zstd", 1);
  const fs::path path = testbag::writeTemp(w.write(), "zstd");
  try {
    RosbagReader reader(path);
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("'zstd'"), std::string::npos) << what;
    EXPECT_NE(what.find(path.string()), std::string::npos) << what;
  }
  fs::remove(path);
}

TEST(RosbagReader, NotABagOrAnotherVersionIsAnInputError) {
  const fs::path text = testbag::writeTemp("hello world\n", "text");
  EXPECT_THROW(RosbagReader{text}, InputError);
  const fs::path v12 = testbag::writeTemp("#ROSBAG V1.2\nxxxxxxxxxxxxxxxxxxx", "v12");
  try {
    RosbagReader reader(v12);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("version 1.2"), std::string::npos) << e.what();
  }
  EXPECT_THROW(RosbagReader{"/nonexistent/x.bag"}, InputError);
  fs::remove(text);
  fs::remove(v12);
}

TEST(RosbagReader, WithoutIndexPlaysByScanningAndCountsFromIndexData) {
  for (const std::string compression : {"none", "bz2"}) {
    BagWriter w = smallBag(compression);
    const fs::path path = testbag::writeTemp(w.write(false), "noindex");
    std::vector<std::string> warnings;
    RosbagReader::Options options;
    options.warn = [&](const std::string& s) { warnings.push_back(s); };
    {
      RosbagReader reader(path, options);
      EXPECT_FALSE(reader.indexed());
      EXPECT_EQ(reader.chunkCount(), 3u);
      ASSERT_EQ(reader.connectionsOf("/scan").size(), 1u);
      EXPECT_EQ(reader.connectionsOf("/scan")[0]->type, kRosLaserScan.name);
      EXPECT_EQ(reader.connectionsOf("/scan")[0]->messages, 9u);
      EXPECT_EQ(reader.connectionsOf("/odom")[0]->messages, 6u);
      EXPECT_EQ(reader.start(), w.messages().front().time);
    }
    EXPECT_TRUE(anyContains(warnings, "scanning")) << joinedWarnings(warnings);
    const Played p = playAll(path);
    EXPECT_EQ(p.payloads.size(), 15u);
    fs::remove(path);
  }
}

TEST(RosbagReader, HugeLengthFieldsAllocateNothingAndAreReported) {
  BagWriter w = smallBag("none", 2);
  std::string bag = w.write();
  // The first message record's header_len, inside the first (uncompressed) chunk: set it to
  // 4 GB - 1. The rest of that chunk is lost; the second chunk still plays.
  const auto& first = w.chunks()[0];
  const std::uint64_t first_msg = w.messages()[0].start_in_file;
  std::uint32_t huge = 0xffffffffu;
  std::memcpy(&bag[first_msg], &huge, 4);
  const fs::path path = testbag::writeTemp(bag, "huge");
  const Played p = playAll(path);
  EXPECT_EQ(p.payloads.size(), 5u);
  EXPECT_TRUE(anyContains(p.warnings, "offset " + std::to_string(first.pos), "runs past"))
      << joinedWarnings(p.warnings);

  // A chunk that declares 4 GB - 1 uncompressed bytes for its small bz2 data.
  BagWriter wb = smallBag("bz2", 1);
  std::string bz = wb.write();
  const auto size_field = bz.find("size=", wb.chunks()[0].pos);
  ASSERT_NE(size_field, std::string::npos);
  std::memcpy(&bz[size_field + 5], &huge, 4);
  const fs::path path2 = testbag::writeTemp(bz, "hugesize");
  const Played p2 = playAll(path2);
  EXPECT_EQ(p2.payloads.size(), 5u);  // the output buffer grew with the real data only
  fs::remove(path);
  fs::remove(path2);
}

// ---------------------------------------------------------------------------------------------
// Decoders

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
}

}  // namespace
}  // namespace strata::drivers
