// Tests of the ROS bag 2.0 container (rosbag.h): RosbagWriter's bags read back by RosbagReader
// field by field, in each chunk compression, with and without the index section; the reader
// on the Intel bag; and every way of cutting or damaging a bag, each reported with the file and
// the offset. Payloads here are opaque bytes: their ROS serialization is the drivers' business
// (plugins/drivers/tests/rosbag_decode_test.cpp).
#include "strata/formats/rosbag.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "strata/error.h"

namespace strata::formats {
namespace {

namespace fs = std::filesystem;

const fs::path kIntelBag = STRATA_INTEL_BAG;

#define SKIP_WITHOUT(path) \
  if (!fs::exists(path)) GTEST_SKIP() << "data not found: " << (path)

// The types and md5sums of the Intel bag's topics, as genmsg computes them.
constexpr const char* kLaserScan = "sensor_msgs/LaserScan";
constexpr const char* kLaserScanMd5 = "90c7ef2dc6895d81024acba2ac42f369";
constexpr const char* kOdometry = "nav_msgs/Odometry";
constexpr const char* kOdometryMd5 = "cd5e73d190d741a2f92e81eda573aca7";
constexpr const char* kTfMessage = "tf2_msgs/TFMessage";
constexpr const char* kTfMessageMd5 = "94810edda583a504dfda3829e70d7eec";

RosbagConnectionHeader header(const std::string& topic, const std::string& type,
                              const std::string& md5sum, const std::string& definition = "") {
  return {topic, type, md5sum, definition, "", false};
}

fs::path tempPath(const std::string& tag) {
  static int n = 0;
  return fs::temp_directory_path() / ("formats_rosbag_" + tag + "_" + std::to_string(::getpid()) +
                                      "_" + std::to_string(n++) + ".bag");
}

fs::path writeTemp(const std::string& bytes, const std::string& tag) {
  const fs::path p = tempPath(tag);
  std::ofstream(p, std::ios::binary) << bytes;
  return p;
}

std::string readBytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

struct Played {
  std::vector<std::string> topics;
  std::vector<std::uint32_t> connections;
  std::vector<std::string> payloads;
  std::vector<Time> times;
  std::vector<std::uint64_t> chunk_offsets;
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
    p.connections.push_back(m.connection->id);
    p.payloads.emplace_back(reinterpret_cast<const char*>(m.data), m.size);
    p.times.push_back(m.time);
    p.chunk_offsets.push_back(m.chunk_offset);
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

// Opaque payload bytes of message `seq`: every byte value appears, zeros included.
std::string payload(std::uint32_t seq, std::size_t size) {
  std::string s(size, '\0');
  for (std::size_t i = 0; i < size; ++i) s[i] = static_cast<char>((seq * 131 + i * 7) % 256);
  return s;
}

// A written bag: where it is, what went in, where the writer put it.
struct TestBag {
  fs::path path;
  std::vector<std::string> payloads;
  std::vector<RosbagWriter::ChunkLayout> chunks;
  std::vector<RosbagWriter::MessageLayout> messages;

  // File offset just past message i's record; meaningful for uncompressed chunks.
  std::uint64_t endInFile(std::size_t i) const {
    return chunks[messages[i].chunk].data_pos + messages[i].end;
  }
  std::uint64_t startInFile(std::size_t i) const {
    return chunks[messages[i].chunk].data_pos + messages[i].offset;
  }
};

// A bag with a /scan and an /odom connection, `chunks` chunks of 5 messages each (scan, odom,
// scan, odom, scan), 100 ms apart.
TestBag smallBag(const std::string& compression, int chunks = 3, bool index = true) {
  TestBag bag{tempPath("small_" + compression), {}, {}, {}};
  RosbagWriter::Options options;
  options.compression = compression;
  options.index = index;
  options.layout = true;
  RosbagWriter w(bag.path, options);
  const auto scan =
      w.addConnection(header("/scan", kLaserScan, kLaserScanMd5, "float32[] ranges\n"));
  const auto odom = w.addConnection(header("/odom", kOdometry, kOdometryMd5, "# odometry\n"));
  std::uint32_t seq = 0;
  for (int c = 0; c < chunks; ++c) {
    for (int i = 0; i < 5; ++i, ++seq) {
      const Time t = 1'000'000'000'000 + seq * 100'000'000LL;
      bag.payloads.push_back(payload(seq, i % 2 == 0 ? 70 : 200));
      w.write(i % 2 == 0 ? scan : odom, t, bag.payloads.back());
    }
    w.closeChunk();
  }
  w.close();
  bag.chunks = w.chunks();
  bag.messages = w.messages();
  return bag;
}

// ---------------------------------------------------------------------------------------------
// Round trips: what the writer writes, the reader reads, field by field.

TEST(RosbagRoundTrip, EveryFieldInEachCompressionWithAndWithoutIndex) {
  for (const std::string compression : {"none", "bz2", "lz4"}) {
    for (const bool index : {true, false}) {
      SCOPED_TRACE(compression + (index ? ", indexed" : ", no index"));
      const fs::path path = tempPath("roundtrip");
      RosbagWriter::Options options;
      options.compression = compression;
      options.index = index;
      options.chunk_size = 4096;  // several chunks, closed by size
      options.layout = true;
      RosbagWriter w(path, options);
      const std::vector<RosbagConnectionHeader> headers = {
          {"/scan", kLaserScan, kLaserScanMd5, "Header header\nfloat32[] ranges\n", "", false},
          {"/tf_static", kTfMessage, kTfMessageMd5, "geometry_msgs/TransformStamped[] t\n",
           "/static_publisher", true},
          {"/odom", kOdometry, kOdometryMd5, "", "/base", false},
          {"/unused", "std_msgs/Empty", "d41d8cd98f00b204e9800998ecf8427e", "", "", false},
      };
      for (std::size_t i = 0; i < headers.size(); ++i) {
        EXPECT_EQ(w.addConnection(headers[i]), i);
      }
      struct Sent {
        std::uint32_t conn;
        Time time;
        std::string data;
      };
      std::vector<Sent> sent;
      // Stamps to the nanosecond, the first and last ROS times, record times out of order, an
      // empty payload and one larger than a chunk. (Each connection's earliest time is in its
      // first chunk and its latest in its last: the index gives those chunks' extremes.)
      const Time base = 1'134'864'629'895'182'001;
      sent.push_back({1, base - 1'000'000'000, payload(0, 33)});
      sent.push_back({2, 0, payload(99, 1)});
      sent.push_back({0, base + 999, ""});
      for (std::uint32_t k = 1; k < 60; ++k) {
        sent.push_back({k % 3 == 0 ? 2u : 0u, base + k * 25'000'001LL, payload(k, 50 + k * 7)});
        // Earlier than the message before it.
        if (k == 40) sent.push_back({0, base + 30 * 25'000'001LL - 7, payload(100, 70)});
      }
      sent.push_back({0, Time{4'294'967'295} * kNanosPerSecond + 999'999'999, payload(98, 9000)});
      sent.push_back({2, base + 5 * kNanosPerSecond, payload(97, 12)});
      for (const Sent& s : sent) w.write(s.conn, s.time, s.data);
      w.close();
      ASSERT_EQ(w.messages().size(), sent.size());
      ASSERT_GT(w.chunks().size(), 3u);

      std::vector<std::string> warnings;
      RosbagReader::Options ro;
      ro.warn = [&](const std::string& s) { warnings.push_back(s); };
      RosbagReader reader(path, ro);
      EXPECT_EQ(reader.indexed(), index);
      EXPECT_EQ(reader.compression(), compression);
      EXPECT_EQ(reader.chunkCount(), w.chunks().size());
      EXPECT_EQ(reader.fileSize(), fs::file_size(path));
      EXPECT_FALSE(reader.truncatedAt().has_value());
      // Without the index, a connection no message used is in no chunk: it is not found.
      std::vector<std::string> topics = {"/odom", "/scan", "/tf_static"};
      if (index) topics.push_back("/unused");
      EXPECT_EQ(reader.topics(), topics);

      // Connections: the headers as written; counts and first/last record times per
      // connection as the index (or, without it, the index data records) says.
      std::map<std::uint32_t, std::uint64_t> count;
      std::map<std::uint32_t, Time> first, last;
      for (const Sent& s : sent) {
        first[s.conn] = count[s.conn] == 0 ? s.time : std::min(first[s.conn], s.time);
        last[s.conn] = count[s.conn] == 0 ? s.time : std::max(last[s.conn], s.time);
        ++count[s.conn];
      }
      const std::size_t expected_connections = index ? headers.size() : headers.size() - 1;
      ASSERT_EQ(reader.connections().size(), expected_connections);
      for (std::uint32_t id = 0; id < expected_connections; ++id) {
        SCOPED_TRACE("connection " + std::to_string(id));
        const RosbagConnection* c = reader.connection(id);
        ASSERT_NE(c, nullptr);
        EXPECT_EQ(c->id, id);
        EXPECT_EQ(c->topic, headers[id].topic);
        EXPECT_EQ(c->type, headers[id].type);
        EXPECT_EQ(c->md5sum, headers[id].md5sum);
        EXPECT_EQ(c->message_definition, headers[id].message_definition);
        EXPECT_EQ(c->callerid, headers[id].callerid);
        EXPECT_EQ(c->latching, headers[id].latching);
        EXPECT_EQ(c->messages, count[id]);
        EXPECT_EQ(c->first, first[id]);
        EXPECT_EQ(c->last, last[id]);
      }
      if (index) {
        EXPECT_EQ(reader.connection(3)->messages, 0u);
      }
      EXPECT_EQ(reader.start(), 0);
      EXPECT_EQ(reader.end(), Time{4'294'967'295} * kNanosPerSecond + 999'999'999);

      // Messages: in write order, each with its connection, time, bytes and chunk.
      RosbagMessageView m;
      std::size_t i = 0;
      while (reader.next(m)) {
        ASSERT_LT(i, sent.size());
        SCOPED_TRACE("message " + std::to_string(i));
        EXPECT_EQ(m.connection->id, sent[i].conn);
        EXPECT_EQ(m.connection->topic, headers[sent[i].conn].topic);
        EXPECT_EQ(m.time, sent[i].time);
        EXPECT_EQ(std::string(reinterpret_cast<const char*>(m.data), m.size), sent[i].data);
        EXPECT_EQ(m.chunk_offset, w.chunks()[w.messages()[i].chunk].pos);
        EXPECT_EQ(w.messages()[i].connection, sent[i].conn);
        EXPECT_EQ(w.messages()[i].time, sent[i].time);
        ++i;
      }
      EXPECT_EQ(i, sent.size());
      EXPECT_EQ(reader.messagesRead(), sent.size());
      EXPECT_EQ(reader.damagedChunks(), 0u);
      if (index) {
        EXPECT_TRUE(warnings.empty()) << joinedWarnings(warnings);
      } else {
        // A bag that was never closed is only unindexed: one warning, no damage.
        ASSERT_EQ(warnings.size(), 1u) << joinedWarnings(warnings);
        EXPECT_EQ(warnings[0], path.string() +
                                   ": the bag header has no index position (the recorder did "
                                   "not close the bag) (the file has " +
                                   std::to_string(fs::file_size(path)) +
                                   " bytes); playing it by scanning its chunks");
      }
      fs::remove(path);
    }
  }
}

TEST(RosbagRoundTrip, ChunksAreCompressedAsAskedAndLaidOutAsReported) {
  for (const std::string compression : {"none", "bz2", "lz4"}) {
    SCOPED_TRACE(compression);
    const fs::path path = tempPath("layout");
    RosbagWriter::Options options;
    options.compression = compression;
    RosbagWriter w(path, options);
    const auto c =
        w.addConnection(header("/text", "std_msgs/String", "992ce8a1687cec8c8bd883ec73ca41d1"));
    const std::string text(3000, 'a');  // compresses well
    for (int k = 0; k < 4; ++k) w.write(c, (k + 1) * kNanosPerSecond, text);
    w.close();
    const std::string bytes = readBytes(path);
    ASSERT_EQ(w.chunks().size(), 1u);
    const RosbagWriter::ChunkLayout& chunk = w.chunks()[0];
    // The file's first line, then the bag header record padded to 4096 bytes.
    EXPECT_EQ(bytes.substr(0, 13), "#ROSBAG V2.0\n");
    EXPECT_EQ(chunk.pos, 13u + 4096u);
    EXPECT_EQ(chunk.start_time, kNanosPerSecond);
    EXPECT_EQ(chunk.end_time, 4 * kNanosPerSecond);
    EXPECT_LT(chunk.pos, chunk.data_pos);
    EXPECT_EQ(chunk.data_pos + chunk.data_len, chunk.end);
    EXPECT_LT(chunk.end, chunk.index_end);  // its index data record
    EXPECT_LE(chunk.index_end, bytes.size());
    if (compression == "none") {
      EXPECT_EQ(chunk.data_len, chunk.size);
      EXPECT_NE(bytes.find(text, chunk.data_pos), std::string::npos);
    } else {
      EXPECT_LT(chunk.data_len, chunk.size / 10);
      EXPECT_EQ(bytes.find(text.substr(0, 100)), std::string::npos);
    }
    const std::string field = "compression=" + compression;
    EXPECT_NE(bytes.find(field, chunk.pos), std::string::npos);
    const Played p = playAll(path);
    ASSERT_EQ(p.payloads.size(), 4u);
    for (const auto& s : p.payloads) EXPECT_EQ(s, text);
    fs::remove(path);
  }
}

TEST(RosbagRoundTrip, TheWriterRefusesWhatABagCannotHold) {
  const fs::path path = tempPath("refuse");
  RosbagWriter::Options zstd;
  zstd.compression = "zstd";
  try {
    RosbagWriter w(path, zstd);
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'zstd'"), std::string::npos) << e.what();
  }
  RosbagWriter w(path);
  EXPECT_THROW(w.addConnection(header("", kLaserScan, kLaserScanMd5)), InputError);
  const auto c = w.addConnection(header("/scan", kLaserScan, kLaserScanMd5));
  EXPECT_THROW(w.write(c + 1, 0, "x"), InputError);
  EXPECT_THROW(w.write(c, -1, "x"), InputError);
  EXPECT_THROW(w.write(c, Time{4'294'967'296} * kNanosPerSecond, "x"), InputError);
  w.write(c, 5, "ok");
  w.close();
  EXPECT_THROW(w.write(c, 6, "late"), RuntimeError);
  const Played p = playAll(path);  // only what was accepted
  EXPECT_EQ(p.payloads, (std::vector<std::string>{"ok"}));
  EXPECT_TRUE(p.warnings.empty()) << joinedWarnings(p.warnings);
  fs::remove(path);
  EXPECT_THROW(RosbagWriter(fs::temp_directory_path() / "no_such_dir_for_bags" / "x.bag"),
               RuntimeError);
}

// ---------------------------------------------------------------------------------------------
// The reader on a real bag.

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
  EXPECT_EQ(scan.type, kLaserScan);
  EXPECT_EQ(scan.md5sum, kLaserScanMd5);
  EXPECT_EQ(odom.type, kOdometry);
  EXPECT_EQ(odom.md5sum, kOdometryMd5);
  EXPECT_EQ(tf.type, kTfMessage);
  EXPECT_EQ(tf.md5sum, kTfMessageMd5);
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
  double last_progress = 0.0;
  std::uint64_t last_chunk = 0;
  while (reader.next(m)) {
    ++counts[m.connection->topic];
    EXPECT_GE(m.chunk_offset, last_chunk);  // chunk by chunk, in file order
    last_chunk = m.chunk_offset;
    EXPECT_GE(reader.progress(), last_progress);
    last_progress = reader.progress();
  }
  EXPECT_EQ(counts["/scan"], 13631u);
  EXPECT_EQ(counts["/odom"], 26915u);
  EXPECT_EQ(reader.damagedChunks(), 0u);
  EXPECT_DOUBLE_EQ(reader.progress(), 1.0);
  EXPECT_EQ(reader.messagesRead(),
            counts["/scan"] + counts["/odom"] + counts["/tf"] + counts["/tf_static"]);
}

// ---------------------------------------------------------------------------------------------
// Damage: cut, garbage, corrupt chunks, lying lengths.

// Every cut offset of a small bag: never a crash; exactly the complete messages before the
// cut for uncompressed chunks (at least those of complete chunks for compressed ones), always
// a prefix of the full sequence, and a warning naming the file and the offset. (Inside the
// bag header's padding, one cut in 61 bytes.)
TEST(RosbagReader, TruncatedAnywhereKeepsTheMessagesBeforeTheCut) {
  for (const std::string compression : {"none", "bz2", "lz4"}) {
    SCOPED_TRACE(compression);
    const TestBag bag = smallBag(compression);
    const std::string bytes = readBytes(bag.path);
    fs::remove(bag.path);
    const std::uint64_t first_chunk = bag.chunks.front().pos;
    std::size_t cuts = 0;
    for (std::size_t cut = 13; cut < bytes.size(); cut += cut + 64 < first_chunk ? 61 : 1) {
      SCOPED_TRACE("cut at " + std::to_string(cut));
      const fs::path path = writeTemp(bytes.substr(0, cut), "cut");
      Played p;
      try {
        p = playAll(path);
      } catch (const InputError& e) {
        // Only a cut inside the bag header record itself leaves nothing to read.
        EXPECT_LT(cut, first_chunk);
        EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos);
        fs::remove(path);
        continue;
      }
      std::size_t complete = 0, before_cut = 0, started = 0;
      for (std::size_t i = 0; i < bag.messages.size(); ++i) {
        const auto& c = bag.chunks[bag.messages[i].chunk];
        if (c.end <= cut) ++complete;
        if (bag.endInFile(i) <= cut && c.data_pos <= cut) ++before_cut;
        if (c.data_pos < cut) ++started;
      }
      ASSERT_LE(p.payloads.size(), bag.payloads.size());
      for (std::size_t i = 0; i < p.payloads.size(); ++i) {
        ASSERT_EQ(p.payloads[i], bag.payloads[i]) << "message " << i;
      }
      if (compression == "none") {
        EXPECT_EQ(p.payloads.size(), before_cut);
      } else {
        EXPECT_GE(p.payloads.size(), complete);
        EXPECT_LE(p.payloads.size(), started);
      }
      EXPECT_TRUE(anyContains(p.warnings, path.string(), std::to_string(cut)))
          << joinedWarnings(p.warnings);
      // Strict mode turns the damage into an InputError.
      EXPECT_THROW(playAll(path, true), InputError);
      fs::remove(path);
      ++cuts;
    }
    EXPECT_GT(cuts, 500u);
  }
}

TEST(RosbagReader, CutAndGarbageAreErrorsNamingTheFileAndTheOffset) {
  const TestBag bag = smallBag("none");
  const std::string bytes = readBytes(bag.path);
  fs::remove(bag.path);
  // Cut after the second chunk's index data: the index section is gone.
  const std::uint64_t cut = bag.chunks[1].index_end;
  const fs::path path = writeTemp(bytes.substr(0, cut), "cut_index");
  const std::uint64_t index_pos = bag.chunks[2].index_end;
  const std::string expected = path.string() + ": its index position " + std::to_string(index_pos) +
                               " lies beyond the end of the file (" + std::to_string(cut) +
                               " bytes): the bag is truncated (the file has " +
                               std::to_string(cut) + " bytes); playing it by scanning its chunks";
  try {
    RosbagReader::Options strict;
    strict.strict = true;
    RosbagReader reader(path, strict);
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), expected);
  }
  const Played p = playAll(path);  // the two complete chunks still play
  EXPECT_EQ(p.payloads.size(), 10u);
  ASSERT_EQ(p.warnings.size(), 1u) << joinedWarnings(p.warnings);
  EXPECT_EQ(p.warnings[0], expected);
  fs::remove(path);

  // Garbage over the index section: named with the offset where it starts.
  std::string garbled = bytes;
  for (std::size_t i = index_pos; i < garbled.size(); ++i) garbled[i] = '\xa5';
  const fs::path path2 = writeTemp(garbled, "garbage_index");
  const Played p2 = playAll(path2);
  EXPECT_EQ(p2.payloads.size(), 15u);
  EXPECT_TRUE(anyContains(
      p2.warnings,
      path2.string() + ": its index section is damaged at offset " + std::to_string(index_pos)))
      << joinedWarnings(p2.warnings);
  fs::remove(path2);

  // Garbage over the second chunk's record header: without the index that chunk is where
  // the scan stops, and the message names its offset.
  std::string garbled_chunk = bytes;
  for (std::uint64_t i = bag.chunks[1].pos; i < bag.chunks[1].pos + 8; ++i) {
    garbled_chunk[i] = '\xff';
  }
  garbled_chunk.resize(index_pos);  // no index section either
  const fs::path path3 = writeTemp(garbled_chunk, "garbage_chunk");
  const Played p3 = playAll(path3);
  EXPECT_EQ(p3.payloads.size(), 5u);
  EXPECT_TRUE(anyContains(p3.warnings, path3.string() + ": offset " +
                                           std::to_string(bag.chunks[1].pos) + ": damaged record"))
      << joinedWarnings(p3.warnings);
  fs::remove(path3);
}

TEST(RosbagReader, CutInsideAChunkNamesTheChunkAndTheCount) {
  const TestBag bag = smallBag("none");
  const std::string bytes = readBytes(bag.path);
  fs::remove(bag.path);
  // Cut in the middle of the second chunk's third message.
  const auto& second = bag.chunks[1];
  const std::uint64_t cut = bag.endInFile(7) - 10;
  ASSERT_GT(cut, second.data_pos);
  const fs::path path = writeTemp(bytes.substr(0, cut), "midchunk");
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
  const TestBag bag = smallBag("bz2");
  std::string bytes = readBytes(bag.path);
  fs::remove(bag.path);
  const auto& middle = bag.chunks[1];
  // Garble the middle of the compressed data: bzip2's block CRC catches it.
  for (std::uint64_t i = middle.data_pos + 20; i < middle.data_pos + 40; ++i) bytes[i] ^= 0x5a;
  const fs::path path = writeTemp(bytes, "corrupt");
  const Played p = playAll(path);
  ASSERT_EQ(p.payloads.size(), 10u);
  for (std::size_t i = 0; i < 5; ++i) EXPECT_EQ(p.payloads[i], bag.payloads[i]);
  for (std::size_t i = 5; i < 10; ++i) EXPECT_EQ(p.payloads[i], bag.payloads[i + 5]);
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
  const TestBag bag = smallBag("lz4");
  std::string bytes = readBytes(bag.path);
  fs::remove(bag.path);
  const auto& first = bag.chunks[0];
  // Break the frame's magic number.
  bytes[first.data_pos] ^= 0x7f;
  const fs::path path = writeTemp(bytes, "lz4corrupt");
  const Played p = playAll(path);
  EXPECT_EQ(p.payloads.size(), 10u);
  EXPECT_TRUE(anyContains(p.warnings, "offset " + std::to_string(first.pos), "lz4"))
      << joinedWarnings(p.warnings);
  fs::remove(path);
}

TEST(RosbagReader, UnknownCompressionIsAnErrorNamingIt) {
  // The writer refuses to write one: name the chunk's compression "zstd" in the bytes.
  const TestBag bag = smallBag("none", 1);
  std::string bytes = readBytes(bag.path);
  fs::remove(bag.path);
  const std::size_t at = bytes.find("compression=none", bag.chunks[0].pos);
  ASSERT_NE(at, std::string::npos);
  bytes.replace(at, 16, "compression=zstd");
  const fs::path path = writeTemp(bytes, "zstd");
  try {
    RosbagReader reader(path);
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), path.string() + ": offset " +
                                         std::to_string(bag.chunks[0].pos) +
                                         ": chunk compression 'zstd' is not supported (none, "
                                         "bz2, lz4)");
  }
  fs::remove(path);
}

TEST(RosbagReader, NotABagOrAnotherVersionIsAnInputError) {
  const fs::path text = writeTemp("hello world\n", "text");
  try {
    RosbagReader reader(text);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              text.string() + ": not a ROS bag (no \"#ROSBAG V2.0\" line at the start)");
  }
  const fs::path v12 = writeTemp("#ROSBAG V1.2\nxxxxxxxxxxxxxxxxxxx", "v12");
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
    SCOPED_TRACE(compression);
    const TestBag bag = smallBag(compression, 3, false);
    std::vector<std::string> warnings;
    RosbagReader::Options options;
    options.warn = [&](const std::string& s) { warnings.push_back(s); };
    {
      RosbagReader reader(bag.path, options);
      EXPECT_FALSE(reader.indexed());
      EXPECT_EQ(reader.chunkCount(), 3u);
      ASSERT_EQ(reader.connectionsOf("/scan").size(), 1u);
      EXPECT_EQ(reader.connectionsOf("/scan")[0]->type, kLaserScan);
      EXPECT_EQ(reader.connectionsOf("/scan")[0]->messages, 9u);
      EXPECT_EQ(reader.connectionsOf("/odom")[0]->messages, 6u);
      EXPECT_EQ(reader.start(), bag.messages.front().time);
    }
    EXPECT_TRUE(anyContains(warnings, "scanning")) << joinedWarnings(warnings);
    const Played p = playAll(bag.path);
    EXPECT_EQ(p.payloads, bag.payloads);
    fs::remove(bag.path);
  }
}

// A bz2 chunk of zeros inflates thousands of times over: within the limit (16 MiB whatever the
// ratio) it plays; past it, its messages are lost with the limit named and the next chunk
// plays. lz4 cannot pass 1024x (its format tops out near 255x).
TEST(RosbagReader, AChunkInflatingPastTheLimitIsLostNamingIt) {
  for (const std::size_t zeros : {std::size_t{10} << 20, std::size_t{40} << 20}) {
    SCOPED_TRACE(zeros);
    const fs::path path = tempPath("zeros");
    RosbagWriter::Options options;
    options.compression = "bz2";
    options.layout = true;
    std::vector<RosbagWriter::ChunkLayout> chunks;
    {
      RosbagWriter w(path, options);
      const auto c = w.addConnection(header("/odom", kOdometry, kOdometryMd5, "# odometry\n"));
      w.write(c, 1'000'000'000'000, std::string(zeros, '\0'));
      w.closeChunk();
      w.write(c, 1'000'100'000'000, payload(1, 200));
      w.close();
      chunks = w.chunks();
    }
    ASSERT_EQ(chunks.size(), 2u);
    ASSERT_GT(chunks[0].size, kMaxChunkInflation * chunks[0].data_len) << "not a bomb";
    const Played p = playAll(path);
    if (zeros < kChunkInflationFloor) {
      ASSERT_EQ(p.payloads.size(), 2u) << joinedWarnings(p.warnings);
      EXPECT_EQ(p.payloads[0].size(), zeros);
      EXPECT_TRUE(p.warnings.empty()) << joinedWarnings(p.warnings);
    } else {
      ASSERT_EQ(p.payloads.size(), 1u) << joinedWarnings(p.warnings);
      EXPECT_EQ(p.payloads[0], payload(1, 200));
      EXPECT_TRUE(anyContains(p.warnings, "offset " + std::to_string(chunks[0].pos),
                              "inflate past 16777216 bytes, the limit (1024 times"))
          << joinedWarnings(p.warnings);
    }
    fs::remove(path);
  }
}

TEST(RosbagReader, HugeLengthFieldsAllocateNothingAndAreReported) {
  const TestBag bag = smallBag("none", 2);
  std::string bytes = readBytes(bag.path);
  fs::remove(bag.path);
  // The first message record's header_len, inside the first (uncompressed) chunk: set it to
  // 4 GB - 1. The rest of that chunk is lost; the second chunk still plays.
  const auto& first = bag.chunks[0];
  const std::uint32_t huge = 0xffffffffu;
  std::memcpy(&bytes[bag.startInFile(0)], &huge, 4);
  const fs::path path = writeTemp(bytes, "huge");
  const Played p = playAll(path);
  EXPECT_EQ(p.payloads.size(), 5u);
  EXPECT_TRUE(anyContains(p.warnings, "offset " + std::to_string(first.pos), "runs past"))
      << joinedWarnings(p.warnings);

  // A chunk that declares 4 GB - 1 uncompressed bytes for its small bz2 data.
  const TestBag bz = smallBag("bz2", 1);
  std::string bz_bytes = readBytes(bz.path);
  fs::remove(bz.path);
  const auto size_field = bz_bytes.find("size=", bz.chunks[0].pos);
  ASSERT_NE(size_field, std::string::npos);
  std::memcpy(&bz_bytes[size_field + 5], &huge, 4);
  const fs::path path2 = writeTemp(bz_bytes, "hugesize");
  const Played p2 = playAll(path2);
  EXPECT_EQ(p2.payloads.size(), 5u);  // the output buffer grew with the real data only
  fs::remove(path);
  fs::remove(path2);
}

}  // namespace
}  // namespace strata::formats
