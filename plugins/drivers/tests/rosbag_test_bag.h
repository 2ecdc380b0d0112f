// Test-only helpers for driver.rosbag: a tiny ROS1 bag 2.0 writer (chunks uncompressed, bz2 or
// lz4; with or without the index section) and serializers of the message types the driver
// decodes. Written from the format description (ROS wiki "Bags/Format/2.0"), so that the tests
// can build exactly the bags, and the damage, they need.
#pragma once

#include <bzlib.h>
#include <lz4frame.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "rosbag_decode.h"
#include "strata/message.h"

namespace strata::drivers::testbag {

// Little-endian serialization into a byte string.
class Bytes {
 public:
  Bytes& u8(std::uint8_t v) { return raw(&v, 1); }
  Bytes& u32(std::uint32_t v) { return raw(&v, 4); }
  Bytes& u64(std::uint64_t v) { return raw(&v, 8); }
  Bytes& f32(float v) { return raw(&v, 4); }
  Bytes& f64(double v) { return raw(&v, 8); }
  Bytes& time(Time t) {
    return u32(static_cast<std::uint32_t>(t / kNanosPerSecond))
        .u32(static_cast<std::uint32_t>(t % kNanosPerSecond));
  }
  Bytes& str(const std::string& s) {
    u32(static_cast<std::uint32_t>(s.size()));
    s_ += s;
    return *this;
  }
  Bytes& header(std::uint32_t seq, Time stamp, const std::string& frame) {
    return u32(seq).time(stamp).str(frame);
  }
  Bytes& raw(const void* p, std::size_t n) {
    s_.append(static_cast<const char*>(p), n);
    return *this;
  }
  Bytes& append(const std::string& s) {
    s_ += s;
    return *this;
  }
  const std::string& str() const { return s_; }

 private:
  std::string s_;
};

// A record header field "name=value".
inline std::string field(const std::string& name, const std::string& value) {
  return Bytes().str(name + "=" + value).str();
}
inline std::string fieldU32(const std::string& name, std::uint32_t v) {
  return field(name, std::string(reinterpret_cast<const char*>(&v), 4));
}
inline std::string fieldU64(const std::string& name, std::uint64_t v) {
  return field(name, std::string(reinterpret_cast<const char*>(&v), 8));
}
inline std::string fieldTime(const std::string& name, Time t) {
  return field(name, Bytes().time(t).str());
}
inline std::string fieldOp(std::uint8_t op) { return field("op", std::string(1, char(op))); }
inline std::string record(const std::string& header, const std::string& data) {
  return Bytes().str(header).str(data).str();
}

inline std::string compress(const std::string& compression, const std::string& in) {
  if (compression == "none") return in;
  if (compression == "bz2") {
    std::vector<char> out(in.size() + in.size() / 100 + 1024);
    unsigned n = static_cast<unsigned>(out.size());
    if (BZ2_bzBuffToBuffCompress(out.data(), &n, const_cast<char*>(in.data()),
                                 static_cast<unsigned>(in.size()), 9, 0, 0) != BZ_OK) {
      throw std::runtime_error("bz2 compression failed");
    }
    return std::string(out.data(), n);
  }
  if (compression == "lz4") {
    std::vector<char> out(LZ4F_compressFrameBound(in.size(), nullptr));
    const std::size_t n = LZ4F_compressFrame(out.data(), out.size(), in.data(), in.size(), nullptr);
    if (LZ4F_isError(n)) throw std::runtime_error("lz4 compression failed");
    return std::string(out.data(), n);
  }
  return in;  // an unknown compression name: stored as is, for tests of the error
}

class BagWriter {
 public:
  struct Message {
    std::uint32_t conn;
    Time time;
    std::string payload;
    std::size_t chunk;                // index of its chunk
    std::uint64_t start_in_file = 0;  // for uncompressed chunks: offset of its record
    std::uint64_t end_in_file = 0;    // for uncompressed chunks: offset just past its record
  };
  struct ChunkInfo {
    std::uint64_t pos = 0;          // chunk record offset
    std::uint64_t data_pos = 0;     // compressed data offset
    std::uint64_t end = 0;          // just past the chunk record
    std::uint64_t after_index = 0;  // just past its index data records
  };

  explicit BagWriter(std::string compression = "none") : compression_(std::move(compression)) {}

  std::uint32_t connection(const std::string& topic, const std::string& type,
                           const std::string& md5) {
    conns_.push_back({topic, type, md5});
    return static_cast<std::uint32_t>(conns_.size() - 1);
  }
  void message(std::uint32_t conn, Time time, const std::string& payload) {
    messages_.push_back({conn, time, payload, chunk_, 0});
  }
  // Later messages go into a new chunk.
  void closeChunk() { ++chunk_; }

  // The whole bag. Without the index section, the bag header says index_pos = 0 and no
  // counts, as a recorder that died leaves it.
  std::string write(bool with_index = true) {
    std::string out = "#ROSBAG V2.0\n";
    const std::size_t header_at = out.size();
    out += bagHeader(0, 0, 0);
    chunks_.clear();
    std::vector<bool> conn_written(conns_.size(), false);
    struct Span {
      Time start, end;
      std::map<std::uint32_t, std::uint32_t> counts;
    };
    std::vector<Span> spans;
    for (std::size_t c = 0; c <= chunk_; ++c) {
      std::string inner;
      std::map<std::uint32_t, std::vector<std::pair<Time, std::uint32_t>>> index;
      std::vector<std::tuple<std::size_t, std::size_t, std::size_t>>
          spans_in;  // message, start, end
      Span span{0, 0, {}};
      bool any = false;
      for (std::size_t m = 0; m < messages_.size(); ++m) {
        const Message& msg = messages_[m];
        if (msg.chunk != c) continue;
        if (!conn_written[msg.conn]) {
          inner += connectionRecord(msg.conn);
          conn_written[msg.conn] = true;
        }
        const std::size_t start = inner.size();
        index[msg.conn].emplace_back(msg.time, static_cast<std::uint32_t>(start));
        inner += record(fieldOp(0x02) + fieldU32("conn", msg.conn) + fieldTime("time", msg.time),
                        msg.payload);
        spans_in.emplace_back(m, start, inner.size());
        span.start = any ? std::min(span.start, msg.time) : msg.time;
        span.end = any ? std::max(span.end, msg.time) : msg.time;
        span.counts[msg.conn]++;
        any = true;
      }
      if (!any) continue;
      ChunkInfo info;
      info.pos = out.size();
      const std::string data = compress(compression_, inner);
      const std::string header = field("compression", compression_) + fieldOp(0x05) +
                                 fieldU32("size", static_cast<std::uint32_t>(inner.size()));
      info.data_pos = info.pos + 4 + header.size() + 4;
      out += record(header, data);
      info.end = out.size();
      for (const auto& [m, s, e] : spans_in) {
        messages_[m].start_in_file = info.data_pos + s;
        messages_[m].end_in_file = info.data_pos + e;
      }
      for (const auto& [conn, entries] : index) {
        Bytes d;
        for (const auto& [t, off] : entries) d.time(t).u32(off);
        out += record(fieldOp(0x04) + fieldU32("ver", 1) + fieldU32("conn", conn) +
                          fieldU32("count", static_cast<std::uint32_t>(entries.size())),
                      d.str());
      }
      info.after_index = out.size();
      chunks_.push_back(info);
      spans.push_back(span);
    }
    if (!with_index) return out;
    const std::uint64_t index_pos = out.size();
    for (std::uint32_t i = 0; i < conns_.size(); ++i) out += connectionRecord(i);
    for (std::size_t k = 0; k < chunks_.size(); ++k) {
      Bytes d;
      for (const auto& [conn, n] : spans[k].counts) d.u32(conn).u32(n);
      out +=
          record(fieldOp(0x06) + fieldU32("ver", 1) + fieldU64("chunk_pos", chunks_[k].pos) +
                     fieldTime("start_time", spans[k].start) + fieldTime("end_time", spans[k].end) +
                     fieldU32("count", static_cast<std::uint32_t>(spans[k].counts.size())),
                 d.str());
    }
    const std::string h = bagHeader(index_pos, static_cast<std::uint32_t>(conns_.size()),
                                    static_cast<std::uint32_t>(chunks_.size()));
    out.replace(header_at, h.size(), h);
    return out;
  }

  const std::vector<Message>& messages() const { return messages_; }
  const std::vector<ChunkInfo>& chunks() const { return chunks_; }

 private:
  struct Conn {
    std::string topic, type, md5;
  };
  std::string connectionRecord(std::uint32_t id) const {
    const Conn& c = conns_[id];
    return record(fieldOp(0x07) + fieldU32("conn", id) + field("topic", c.topic),
                  field("topic", c.topic) + field("type", c.type) + field("md5sum", c.md5) +
                      field("message_definition", "# test\n"));
  }
  // Fixed size (padded), so that rewriting it with the index position keeps every offset.
  static std::string bagHeader(std::uint64_t index_pos, std::uint32_t conns, std::uint32_t chunks) {
    const std::string h = fieldU64("index_pos", index_pos) + fieldU32("conn_count", conns) +
                          fieldU32("chunk_count", chunks) + fieldOp(0x03);
    return record(h, std::string(64, ' '));
  }

  std::string compression_;
  std::vector<Conn> conns_;
  std::vector<Message> messages_;
  std::size_t chunk_ = 0;
  std::vector<ChunkInfo> chunks_;
};

// ROS1 payloads of the decoded types.
inline std::string laserScan(std::uint32_t seq, Time stamp, const std::vector<float>& ranges,
                             const std::string& frame = "laser") {
  Bytes b;
  b.header(seq, stamp, frame)
      .f32(-1.5f)
      .f32(1.5f)
      .f32(ranges.size() > 1 ? 3.0f / (ranges.size() - 1) : 0.f);
  b.f32(0.001f).f32(0.1f).f32(0.05f).f32(30.f);
  b.u32(static_cast<std::uint32_t>(ranges.size()));
  for (float r : ranges) b.f32(r);
  b.u32(0);  // no intensities
  return b.str();
}
inline std::string odometry(std::uint32_t seq, Time stamp, double x, double y, double yaw,
                            double vx = 0.0, double wz = 0.0) {
  Bytes b;
  b.header(seq, stamp, "odom").str("base_link");
  b.f64(x).f64(y).f64(0.0);
  b.f64(0.0).f64(0.0).f64(std::sin(yaw / 2)).f64(std::cos(yaw / 2));
  for (int i = 0; i < 36; ++i) b.f64(0.0);
  b.f64(vx).f64(0.0).f64(0.0).f64(0.0).f64(0.0).f64(wz);
  for (int i = 0; i < 36; ++i) b.f64(0.0);
  return b.str();
}
inline std::string tfMessage(Time stamp, const std::string& parent, const std::string& child,
                             double x, double y, double yaw) {
  Bytes b;
  b.u32(1).header(0, stamp, parent).str(child);
  b.f64(x).f64(y).f64(0.0);
  b.f64(0.0).f64(0.0).f64(std::sin(yaw / 2)).f64(std::cos(yaw / 2));
  return b.str();
}
inline std::string image(Time stamp, std::uint32_t w, std::uint32_t h, const std::string& enc,
                         std::uint32_t channels, const std::string& frame = "camera") {
  Bytes b;
  b.header(0, stamp, frame).u32(h).u32(w).str(enc).u8(0).u32(w * channels);
  std::string data(static_cast<std::size_t>(w) * h * channels, '\0');
  for (std::size_t i = 0; i < data.size(); ++i) data[i] = static_cast<char>(i % 251);
  b.str(data);
  return b.str();
}
inline std::string compressedImage(Time stamp, const std::string& format,
                                   const std::string& encoded,
                                   const std::string& frame = "camera") {
  return Bytes().header(0, stamp, frame).str(format).str(encoded).str();
}

inline std::filesystem::path writeTemp(const std::string& bytes, const std::string& tag) {
  static int n = 0;
  const auto p =
      std::filesystem::temp_directory_path() /
      ("rosbag_" + tag + "_" + std::to_string(getpid()) + "_" + std::to_string(n++) + ".bag");
  std::ofstream(p, std::ios::binary) << bytes;
  return p;
}

}  // namespace strata::drivers::testbag
