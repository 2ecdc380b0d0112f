// ROS1 bag files, format version 2.0 (the container: records, chunks, connections, index),
// written from the public format description (ROS wiki, "Bags/Format/2.0"). RosbagReader
// reads bags; RosbagWriter writes them. What the messages hold (their ROS serialization) is
// not this file's business: plugins/drivers/rosbag_decode.h decodes the payloads.
//
// Its own library, strata::formats_rosbag (bzip2 and lz4 linked privately), so that what links
// strata::formats does not need them.
//
// The format, in short
// - The file starts with the line "#ROSBAG V2.0\n", then a sequence of records. A record is
//   header_len (uint32), a header of fields (each: uint32 length, then "name=value", the value
//   binary), data_len (uint32) and data_len bytes of data. All integers are little-endian.
// - The header field "op" (one byte) gives the record kind: 0x03 bag header (index_pos,
//   conn_count, chunk_count; data is padding), 0x05 chunk (compression "none", "bz2" or "lz4",
//   size = uncompressed bytes; data = further records, compressed), 0x07 connection (conn,
//   topic; data = a connection header: topic, type, md5sum, message_definition, ...), 0x02
//   message data (conn, time = uint32 sec + uint32 nsec; data = the serialized message),
//   0x04 index data (after each chunk: ver, conn, count; data = count x (time, uint32 offset)),
//   0x06 chunk info (in the index section at index_pos, after copies of every connection:
//   ver, chunk_pos, start_time, end_time, count; data = count x (uint32 conn, uint32 count)).
// - lz4 chunks hold one LZ4 *frame* (lz4frame.h), bz2 chunks one bzip2 stream.
//
// Reader contract (RosbagReader)
// - The constructor opens the file and reads only what is not compressed: the bag header, the
//   index section (connections and chunk infos) and each chunk's record header (for its
//   compression), plus the index data records after the first and last chunk of each
//   connection (for exact first/last times). So opening and the summary (connections(),
//   start(), end(), per-connection counts) cost no decompression. A file that cannot be
//   opened, is not a bag, is a bag of another version, or whose bag header is damaged throws
//   strata::InputError naming the path. A chunk with a compression other than none, bz2 and
//   lz4 throws InputError naming the compression and the chunk's offset.
// - If the index section is missing or damaged (a truncated bag, or one whose recorder died
//   before writing it), the reader says so through Options::warn and scans the file's records
//   instead, skipping chunk data, so that playing still works; counts then come from the
//   index data records it finds (a chunk cut by the end of the file is not counted), and
//   chunks are decompressed at open only as far as needed to find every connection.
// - next() returns messages in bag order: chunk by chunk in file order, and within a chunk in
//   record order. This is the order the recorder received them, which for some logs (Intel)
//   is the true sequence while the header stamps jitter. Each chunk is decompressed once,
//   into a buffer that is reused; the returned view points into it and stays valid only until
//   the next call to next().
// - Damage never crashes and never allocates more than the file can back: every length field
//   is checked against the bytes that really exist around it, and decompressed buffers grow
//   only as real output arrives. What is lost is reported as "FILE: ... offset N ..." through
//   Options::warn (or, with Options::strict, thrown as InputError):
//     * a file cut anywhere: every complete message before the cut is played (including
//       those of a cut uncompressed or lz4 chunk), then one warning names the byte offset;
//     * a chunk whose compressed data is corrupt: a warning names the chunk's offset and its
//       messages are lost; the other chunks are still read;
//     * a record inside a chunk whose lengths run past the chunk: the rest of that chunk is
//       lost, with a warning;
//     * a compressed chunk that declares more uncompressed bytes than kMaxChunkInflation times
//       its compressed bytes (at least kChunkInflationFloor), or more than kMaxChunkSize: a
//       warning names the limit and its messages are lost, before anything is decompressed
//       (a bzip2 or lz4 "bomb" cannot make the reader hold more than the limit).
//
// Writer contract (RosbagWriter)
// - Writes what `rosbag record` writes: the "#ROSBAG V2.0" line; a bag header record padded
//   to 4096 bytes (so that it is rewritten in place at close()); chunks of message records in
//   write() order, a connection's record in the chunk of its first message, just before it,
//   each chunk followed by one index data record (ver 1) per connection it holds; at
//   close(), the index section: a connection record per connection (in addConnection()
//   order), then a chunk info record (ver 1) per chunk; and the bag header's index_pos,
//   conn_count and chunk_count. A connection record's header holds conn and topic, its data
//   the connection header: topic, type, md5sum, message_definition, and callerid and
//   latching=1 when set.
// - A chunk is written once its uncompressed records reach Options::chunk_size (rosbag's
//   default, 768 KiB), on closeChunk(), and at close(); an empty chunk is never written.
//   Chunks are compressed with Options::compression: "none", "bz2" (one bzip2 stream, block
//   size 900k) or "lz4" (one LZ4 frame, lz4frame.h, as roslz4 writes); any other name is an
//   InputError at construction.
// - With Options::index false, close() writes no index section and leaves the bag header's
//   index_pos, conn_count and chunk_count 0: the bag a recorder leaves when it dies, which
//   RosbagReader plays by scanning (for tests of readers).
// - Connection ids are 0, 1, ... in addConnection() order. A message on an unknown
//   connection, a time before 0 or past the uint32 seconds of a ROS time, or a payload over
//   4 GiB is an InputError, and nothing is written for it.
// - The file is created (or truncated) at construction; an I/O failure, there or later, is a
//   RuntimeError naming the path. close() finishes the bag; the destructor does it when
//   close() was not called, without reporting errors. After close(), chunks() (and, with
//   Options::layout, messages()) say where every chunk and record landed: for tests that cut
//   or damage a bag at a chosen place, and for tools that report on what they wrote.
#pragma once

#include <cstdint>
#include <deque>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <tuple>
#include <unordered_map>
#include <vector>

#include "strata/message.h"

namespace strata::formats {

// Limits on what a compressed chunk may declare (its "size" field), checked before it is
// decompressed. Real bags compress 2-10x (laser scans, images) and rarely 100x (grids of
// zeros); rosbag record's chunks hold 768 KiB.
inline constexpr std::uint64_t kMaxChunkInflation = 1024;             // x its compressed bytes
inline constexpr std::uint64_t kChunkInflationFloor = 16ull << 20;    // 16 MiB whatever the ratio
inline constexpr std::uint64_t kMaxChunkSize = 1ull << 30;            // 1 GiB

namespace rosbag_detail {
struct RecordFields;
}

// One connection of a bag: a topic published with one message type by one publisher.
struct RosbagConnection {
  std::uint32_t id = 0;   // the bag's connection id
  std::size_t index = 0;  // position in RosbagReader::connections()
  std::string topic;
  std::string type;    // "sensor_msgs/LaserScan"
  std::string md5sum;  // of the message definition, as the publisher computed it
  std::string message_definition;
  std::string callerid;  // may be empty
  bool latching = false;
  // From the index: the number of messages and the record times of the first and last
  // (receipt times, what `rosbag info` shows; not header stamps). Zero when unknown.
  std::uint64_t messages = 0;
  Time first = 0;
  Time last = 0;
};

// One message as stored in the bag. `data` points into the reader's chunk buffer.
struct RosbagMessageView {
  const RosbagConnection* connection = nullptr;
  Time time = 0;                       // record (receipt) time, ns
  const std::uint8_t* data = nullptr;  // the serialized message
  std::size_t size = 0;
  std::uint64_t chunk_offset = 0;  // file offset of the chunk record holding it
};

class RosbagReader {
 public:
  struct Options {
    // Turn every warning about damaged data into an InputError. (A bag that was never closed,
    // index_pos = 0, is unindexed rather than damaged: still only a warning.)
    bool strict = false;
    std::function<void(const std::string&)> warn;  // gets "FILE: ... offset N ..."
  };

  RosbagReader(const std::filesystem::path& path, Options options);
  explicit RosbagReader(const std::filesystem::path& path) : RosbagReader(path, Options{}) {}
  ~RosbagReader();
  RosbagReader(const RosbagReader&) = delete;
  RosbagReader& operator=(const RosbagReader&) = delete;

  // The next message in bag order; false at the end (or after the damage that ends a bag).
  bool next(RosbagMessageView& out);

  // Fraction of the file's bytes consumed by next(), in [0, 1].
  double progress() const;

  const std::filesystem::path& path() const { return path_; }
  std::uint64_t fileSize() const { return file_size_; }
  // Connections in the order the bag lists them. References stay valid for the reader's life.
  const std::deque<RosbagConnection>& connections() const { return connections_; }
  const RosbagConnection* connection(std::uint32_t id) const;
  // Sorted, without duplicates.
  std::vector<std::string> topics() const;
  // Connections of one topic (usually one).
  std::vector<const RosbagConnection*> connectionsOf(const std::string& topic) const;

  // True when the summary came from the index section; false when it was rebuilt by scanning.
  bool indexed() const { return indexed_; }
  std::size_t chunkCount() const { return chunks_.size(); }
  // The compressions the chunks use, sorted and joined by ", " ("bz2"; "none" for none).
  std::string compression() const;
  // Record times of the earliest and latest message known to the index (0 when unknown).
  Time start() const { return start_; }
  Time end() const { return end_; }
  // Offset at which the file was found cut, if it was.
  std::optional<std::uint64_t> truncatedAt() const { return truncated_at_; }
  // Chunks whose messages were lost to corrupt data, so far.
  std::size_t damagedChunks() const { return damaged_chunks_; }
  std::uint64_t messagesRead() const { return messages_read_; }

 private:
  struct Chunk {
    std::uint64_t pos = 0;       // offset of the chunk record
    std::string compression;     // empty until its header was read
    std::uint64_t size = 0;      // uncompressed size, from its header
    std::uint64_t data_pos = 0;  // offset of the compressed data
    std::uint64_t data_len = 0;  // bytes of compressed data present in the file
    std::uint64_t end = 0;       // offset just after the record (= next record)
    bool header_ok = false;
    bool cut = false;            // the file ends inside this chunk's data
    std::int64_t messages = -1;  // from its chunk info; -1 unknown
    Time start_time = 0, end_time = 0;
    std::vector<std::pair<std::uint32_t, std::uint32_t>> counts;  // (conn, count)
  };
  void readBagHeader();
  bool readIndexSection();  // false if the index is missing or damaged
  void scanRecords();       // the fallback: rebuild chunks and counts from the records
  void readChunkHeader(Chunk& chunk);
  void readFirstLastTimes();
  void findConnectionsInChunks();
  void addConnection(std::uint32_t id, const std::string& topic, const std::uint8_t* data,
                     std::size_t size, std::uint64_t offset);
  // Reads and decompresses a chunk into chunk_data_; false if it is lost (reported if `report`).
  bool loadChunk(Chunk& chunk, bool report);
  void damage(const std::string& text);  // warn, or throw in strict mode
  std::string where(std::uint64_t offset) const;

  std::size_t readAt(std::uint64_t offset, void* out, std::size_t n) const;

  std::filesystem::path path_;
  Options options_;
  int fd_ = -1;
  std::uint64_t file_size_ = 0;
  std::uint64_t records_pos_ = 0;  // first record after the bag header
  std::uint64_t index_pos_ = 0;
  std::uint32_t conn_count_ = 0;
  std::uint32_t chunk_count_ = 0;
  bool indexed_ = false;
  Time start_ = 0, end_ = 0;
  std::optional<std::uint64_t> truncated_at_;

  std::deque<RosbagConnection> connections_;
  std::unordered_map<std::uint32_t, std::size_t> by_id_;
  std::vector<Chunk> chunks_;
  // Index data counts of the fallback scan, by connection id: (messages, first, last).
  std::map<std::uint32_t, std::tuple<std::uint64_t, Time, Time>> pending_stats_;

  // Playback state.
  std::size_t next_chunk_ = 0;
  std::size_t current_ = 0;                              // the chunk being played
  std::unique_ptr<rosbag_detail::RecordFields> fields_;  // reused by next()
  bool chunk_loaded_ = false;
  bool finished_ = false;
  std::size_t cursor_ = 0;  // next record inside chunk_data_
  std::size_t chunk_messages_ = 0;
  std::vector<std::uint8_t> compressed_;  // reused across chunks
  std::vector<std::uint8_t> chunk_data_;  // reused across chunks
  std::size_t chunk_data_size_ = 0;       // valid bytes of chunk_data_
  std::uint64_t consumed_ = 0;
  std::size_t damaged_chunks_ = 0;
  std::uint64_t messages_read_ = 0;
};

// What a publisher says about a connection: the connection header a writer stores.
struct RosbagConnectionHeader {
  std::string topic;
  std::string type;    // "sensor_msgs/LaserScan"
  std::string md5sum;  // of the message definition
  std::string message_definition;
  std::string callerid;   // written only when not empty
  bool latching = false;  // written as latching=1 only when true
};

class RosbagWriter {
 public:
  struct Options {
    std::string compression = "none";  // "none", "bz2", "lz4"
    std::size_t chunk_size = 768 * 1024;
    bool index = true;
    bool layout = false;  // keep every message's MessageLayout (messages())
  };
  // Where a chunk landed; offsets in the file.
  struct ChunkLayout {
    std::uint64_t pos = 0;        // the chunk record
    std::uint64_t data_pos = 0;   // its (compressed) data
    std::uint64_t data_len = 0;   // bytes of (compressed) data
    std::uint64_t size = 0;       // bytes of uncompressed records
    std::uint64_t end = 0;        // just past the chunk record: its first index data record
    std::uint64_t index_end = 0;  // just past its index data records
    // The earliest and the latest message time.
    Time start_time = 0, end_time = 0;
  };
  // Where a message record landed: offsets in its chunk's uncompressed records (in the file,
  // for an uncompressed chunk, chunks()[chunk].data_pos + offset).
  struct MessageLayout {
    std::uint32_t connection = 0;
    Time time = 0;
    std::size_t chunk = 0;
    std::uint64_t offset = 0;  // the message record
    std::uint64_t end = 0;     // just past it
  };

  RosbagWriter(const std::filesystem::path& path, Options options);
  explicit RosbagWriter(const std::filesystem::path& path) : RosbagWriter(path, Options{}) {}
  ~RosbagWriter();
  RosbagWriter(const RosbagWriter&) = delete;
  RosbagWriter& operator=(const RosbagWriter&) = delete;

  // The new connection's id.
  std::uint32_t addConnection(const RosbagConnectionHeader& header);
  // One message: `time` is its record (receipt) time, `data` its serialized payload.
  void write(std::uint32_t connection, Time time, const void* data, std::size_t size);
  void write(std::uint32_t connection, Time time, std::string_view data) {
    write(connection, time, data.data(), data.size());
  }
  // Writes the chunk being filled now (if any): later messages go into a new chunk.
  void closeChunk();
  // The last chunk, the index section (unless Options::index is false), the bag header's
  // final fields. Further calls do nothing.
  void close();

  const std::filesystem::path& path() const { return path_; }
  const std::vector<ChunkLayout>& chunks() const { return chunks_; }
  const std::vector<MessageLayout>& messages() const { return messages_; }

 private:
  struct Pending {  // the chunk being filled
    std::string records;
    std::map<std::uint32_t, std::vector<std::pair<Time, std::uint32_t>>> index;
    std::vector<MessageLayout> messages;
    Time start = 0, end = 0;
  };
  void put(const std::string& bytes);
  void writeBagHeader(std::uint64_t index_pos, std::uint32_t conns, std::uint32_t chunks);
  std::string connectionRecord(std::uint32_t id) const;

  std::filesystem::path path_;
  Options options_;
  std::ofstream out_;
  bool closed_ = false;
  std::uint64_t pos_ = 0;  // bytes written so far
  std::vector<RosbagConnectionHeader> connections_;
  std::vector<bool> recorded_;  // by connection: its record is in a chunk already
  Pending pending_;
  std::vector<ChunkLayout> chunks_;
  // By chunk: (connection, messages) for its chunk info record.
  std::vector<std::map<std::uint32_t, std::uint32_t>> chunk_counts_;
  std::vector<MessageLayout> messages_;
};

}  // namespace strata::formats
