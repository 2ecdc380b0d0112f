#include "strata/formats/rosbag.h"

#include <bzlib.h>
#include <fcntl.h>
#include <lz4frame.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <limits>
#include <set>

#include "strata/error.h"

namespace strata::formats {
namespace {

constexpr char kMagic[] = "#ROSBAG V2.0\n";
constexpr std::size_t kMagicLen = sizeof(kMagic) - 1;

constexpr std::uint8_t kOpMessageData = 0x02;
constexpr std::uint8_t kOpBagHeader = 0x03;
constexpr std::uint8_t kOpIndexData = 0x04;
constexpr std::uint8_t kOpChunk = 0x05;
constexpr std::uint8_t kOpChunkInfo = 0x06;
constexpr std::uint8_t kOpConnection = 0x07;

// Record headers hold a few short fields (op, conn, topic, compression, ...); anything longer
// than this is a damaged length, not a header.
constexpr std::uint32_t kMaxHeaderLen = 1u << 20;

std::uint32_t le32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 |
         static_cast<std::uint32_t>(p[2]) << 16 | static_cast<std::uint32_t>(p[3]) << 24;
}
std::uint64_t le64(const std::uint8_t* p) {
  return static_cast<std::uint64_t>(le32(p)) | static_cast<std::uint64_t>(le32(p + 4)) << 32;
}
// ROS time: uint32 seconds, uint32 nanoseconds.
Time rosTime(const std::uint8_t* p) {
  return static_cast<Time>(le32(p)) * kNanosPerSecond + static_cast<Time>(le32(p + 4));
}

const char* bz2ErrorName(int rc) {
  switch (rc) {
    case BZ_DATA_ERROR:
      return "BZ_DATA_ERROR";
    case BZ_DATA_ERROR_MAGIC:
      return "BZ_DATA_ERROR_MAGIC (not bzip2 data)";
    case BZ_MEM_ERROR:
      return "BZ_MEM_ERROR";
    case BZ_UNEXPECTED_EOF:
      return "BZ_UNEXPECTED_EOF";
    case BZ_OUTBUFF_FULL:
      return "more data than the chunk's declared size";
    default:
      return "bzip2 error";
  }
}

// Grows `out` towards `limit` as output arrives: a damaged size field must not make us
// allocate what the compressed data cannot produce. Returns false when already at the limit.
bool grow(std::vector<std::uint8_t>& out, std::size_t limit) {
  if (out.size() >= limit) return false;
  out.resize(std::min<std::size_t>(limit, std::max<std::size_t>(out.size() * 2, 1 << 16)));
  return true;
}

// Decompression result: `produced` bytes of output; `error` empty on success. `ended_early` is
// set when the input ran out before the stream's end (a cut chunk), as opposed to bad data.
struct Inflated {
  std::size_t produced = 0;
  std::string error;
  bool ended_early = false;
};

std::size_t initialSize(std::size_t declared, std::size_t input) {
  // One allocation for honest chunks; at most 1 MiB (or 4x the input) up front otherwise.
  return std::min<std::size_t>(declared + 1, std::max<std::size_t>(1 << 20, input * 4));
}

// One bzip2 stream into `out`. The streaming API (rather than BZ2_bzBuffToBuffDecompress)
// lets the output grow with real data and keeps what a cut stream did produce.
Inflated inflateBz2(const std::uint8_t* in, std::size_t n, std::size_t declared,
                    std::vector<std::uint8_t>& out) {
  Inflated r;
  const std::size_t limit = declared + 1;  // one spare byte tells "too long" from "exact"
  if (out.size() < initialSize(declared, n)) out.resize(initialSize(declared, n));
  bz_stream s;
  std::memset(&s, 0, sizeof(s));
  if (BZ2_bzDecompressInit(&s, 0, 0) != BZ_OK) {
    r.error = "cannot initialise bzip2";
    return r;
  }
  s.next_in = const_cast<char*>(reinterpret_cast<const char*>(in));
  s.avail_in =
      static_cast<unsigned>(std::min<std::size_t>(n, std::numeric_limits<unsigned>::max()));
  for (;;) {
    if (r.produced == out.size() && !grow(out, limit)) {
      r.error = bz2ErrorName(BZ_OUTBUFF_FULL);
      break;
    }
    const std::size_t room =
        std::min<std::size_t>(out.size() - r.produced, std::numeric_limits<unsigned>::max());
    s.next_out = reinterpret_cast<char*>(out.data() + r.produced);
    s.avail_out = static_cast<unsigned>(room);
    const unsigned in_before = s.avail_in;
    const int rc = BZ2_bzDecompress(&s);
    const std::size_t made = room - s.avail_out;
    r.produced += made;
    if (rc == BZ_STREAM_END) break;
    if (rc != BZ_OK) {
      r.error = bz2ErrorName(rc);
      break;
    }
    if (s.avail_in == 0 && made == 0 && in_before == 0) {
      r.error = bz2ErrorName(BZ_UNEXPECTED_EOF);
      r.ended_early = true;
      break;
    }
  }
  BZ2_bzDecompressEnd(&s);
  if (r.error.empty() && r.produced > declared) r.error = bz2ErrorName(BZ_OUTBUFF_FULL);
  return r;
}

// One LZ4 frame (the format roslz4 writes) into `out`.
Inflated inflateLz4(const std::uint8_t* in, std::size_t n, std::size_t declared,
                    std::vector<std::uint8_t>& out) {
  Inflated r;
  const std::size_t limit = declared + 1;
  if (out.size() < initialSize(declared, n)) out.resize(initialSize(declared, n));
  LZ4F_dctx* dctx = nullptr;
  if (LZ4F_isError(LZ4F_createDecompressionContext(&dctx, LZ4F_VERSION))) {
    r.error = "cannot initialise lz4";
    return r;
  }
  // stableDst = 0 (the default): lz4 keeps its own copy of the window, so `out` may move
  // when it grows between calls.
  std::size_t in_pos = 0;
  for (;;) {
    if (r.produced == out.size() && !grow(out, limit)) {
      r.error = "more data than the chunk's declared size";
      break;
    }
    std::size_t dst = out.size() - r.produced;
    std::size_t src = n - in_pos;
    const std::size_t hint =
        LZ4F_decompress(dctx, out.data() + r.produced, &dst, in + in_pos, &src, nullptr);
    if (LZ4F_isError(hint)) {
      r.error = std::string("lz4: ") + LZ4F_getErrorName(hint);
      break;
    }
    in_pos += src;
    r.produced += dst;
    if (hint == 0) break;  // end of frame
    if (in_pos == n && dst == 0) {
      r.error = "lz4: the frame ends early";
      r.ended_early = true;
      break;
    }
  }
  LZ4F_freeDecompressionContext(dctx);
  if (r.error.empty() && r.produced > declared)
    r.error = "more data than the chunk's declared size";
  return r;
}

}  // namespace

// The fields of one record header, as views into the bytes they were parsed from.
struct rosbag_detail::RecordFields {
  std::vector<std::pair<std::string_view, std::string_view>> items;

  // False if the fields do not tile the header exactly (a damaged header).
  bool parse(const std::uint8_t* p, std::size_t n) {
    items.clear();
    std::size_t i = 0;
    while (i < n) {
      if (n - i < 4) return false;
      const std::uint32_t len = le32(p + i);
      i += 4;
      if (len > n - i) return false;
      const std::string_view f(reinterpret_cast<const char*>(p + i), len);
      const std::size_t eq = f.find('=');
      if (eq == std::string_view::npos) return false;
      items.emplace_back(f.substr(0, eq), f.substr(eq + 1));
      i += len;
    }
    return true;
  }
  const std::string_view* find(std::string_view name) const {
    for (const auto& [k, v] : items) {
      if (k == name) return &v;
    }
    return nullptr;
  }
  std::optional<std::uint8_t> op() const {
    const auto* v = find("op");
    if (v == nullptr || v->size() != 1) return std::nullopt;
    return static_cast<std::uint8_t>((*v)[0]);
  }
  std::optional<std::uint32_t> u32(std::string_view name) const {
    const auto* v = find(name);
    if (v == nullptr || v->size() != 4) return std::nullopt;
    return le32(reinterpret_cast<const std::uint8_t*>(v->data()));
  }
  std::optional<std::uint64_t> u64(std::string_view name) const {
    const auto* v = find(name);
    if (v == nullptr || v->size() != 8) return std::nullopt;
    return le64(reinterpret_cast<const std::uint8_t*>(v->data()));
  }
  std::optional<Time> time(std::string_view name) const {
    const auto* v = find(name);
    if (v == nullptr || v->size() != 8) return std::nullopt;
    return rosTime(reinterpret_cast<const std::uint8_t*>(v->data()));
  }
  std::string str(std::string_view name) const {
    const auto* v = find(name);
    return v == nullptr ? std::string() : std::string(*v);
  }
};

namespace {

using Fields = rosbag_detail::RecordFields;

// A top-level record whose header has been read from the file.
struct Record {
  enum Status { kOk, kEnd, kCut, kBad } status = kBad;
  std::uint64_t pos = 0;
  std::uint64_t data_pos = 0;
  std::uint64_t data_len = 0;      // as declared
  std::uint64_t data_present = 0;  // bytes of data that exist in the file
  std::uint64_t end = 0;
  std::optional<std::uint8_t> op;
  std::string problem;  // for kBad / kCut: what is wrong
};

std::size_t preadAll(int fd, std::uint64_t offset, void* out, std::size_t n) {
  std::size_t done = 0;
  while (done < n) {
    const ssize_t r =
        ::pread(fd, static_cast<char*>(out) + done, n - done, static_cast<off_t>(offset + done));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) break;
    done += static_cast<std::size_t>(r);
  }
  return done;
}

// Reads the record at `pos`: its header into `buf` and `f`, and where its data lies. Every
// length is checked against the bytes the file really has.
Record readRecordAt(int fd, std::uint64_t pos, std::uint64_t file_size,
                    std::vector<std::uint8_t>& buf, Fields& f) {
  auto read = [fd](std::uint64_t o, void* p, std::size_t n) { return preadAll(fd, o, p, n); };
  Record r;
  r.pos = pos;
  if (pos >= file_size) {
    r.status = Record::kEnd;
    return r;
  }
  std::uint8_t len[4];
  if (file_size - pos < 4) {
    r.status = Record::kCut;
    r.problem = "the file ends inside its header length";
    return r;
  }
  read(pos, len, 4);
  const std::uint32_t header_len = le32(len);
  if (header_len > kMaxHeaderLen) {
    r.problem = "header length " + std::to_string(header_len) + " is implausible";
    return r;
  }
  if (file_size - pos - 4 < header_len) {
    r.status = Record::kCut;
    r.problem = "the file ends inside its header";
    return r;
  }
  buf.resize(header_len);
  if (read(pos + 4, buf.data(), header_len) != header_len) {
    r.problem = "read error";
    return r;
  }
  if (!f.parse(buf.data(), buf.size()) || !f.op()) {
    r.problem = "its header fields are damaged";
    return r;
  }
  r.op = f.op();
  const std::uint64_t after_header = pos + 4 + header_len;
  if (file_size - after_header < 4) {
    r.status = Record::kCut;
    r.problem = "the file ends before its data length";
    return r;
  }
  read(after_header, len, 4);
  r.data_len = le32(len);
  r.data_pos = after_header + 4;
  r.data_present = std::min<std::uint64_t>(r.data_len, file_size - r.data_pos);
  r.end = r.data_pos + r.data_len;
  if (r.data_present < r.data_len) {
    r.status = Record::kCut;
    r.problem = "the file ends inside its data";
    return r;
  }
  r.status = Record::kOk;
  return r;
}

}  // namespace

RosbagReader::RosbagReader(const std::filesystem::path& path, Options options)
    : path_(path), options_(std::move(options)), fields_(std::make_unique<Fields>()) {
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) {
    throw InputError(path.string() + ": cannot open: " + std::strerror(errno));
  }
  struct stat st {};
  if (::fstat(fd_, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd_);
    fd_ = -1;
    throw InputError(path.string() + ": not a regular file");
  }
  file_size_ = static_cast<std::uint64_t>(st.st_size);
  try {
    readBagHeader();
    if (readIndexSection()) {
      indexed_ = true;
      for (Chunk& c : chunks_) readChunkHeader(c);
      readFirstLastTimes();
    } else {
      connections_.clear();
      by_id_.clear();
      chunks_.clear();
      scanRecords();
      findConnectionsInChunks();
    }
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
    throw;
  }
}

RosbagReader::~RosbagReader() {
  if (fd_ >= 0) ::close(fd_);
}

std::size_t RosbagReader::readAt(std::uint64_t offset, void* out, std::size_t n) const {
  return preadAll(fd_, offset, out, n);
}

std::string RosbagReader::where(std::uint64_t offset) const {
  return path_.string() + ": offset " + std::to_string(offset);
}

void RosbagReader::damage(const std::string& text) {
  if (options_.strict) throw InputError(text);
  if (options_.warn) options_.warn(text);
}

void RosbagReader::readBagHeader() {
  char magic[kMagicLen];
  const std::size_t got = readAt(0, magic, kMagicLen);
  if (got < 9 || std::memcmp(magic, "#ROSBAG V", 9) != 0) {
    throw InputError(path_.string() + ": not a ROS bag (no \"#ROSBAG V2.0\" line at the start)");
  }
  if (got < kMagicLen || std::memcmp(magic, kMagic, kMagicLen) != 0) {
    std::string version(magic + 9, std::min<std::size_t>(got - 9, 3));
    throw InputError(path_.string() + ": ROS bag version " + version +
                     " is not supported (only 2.0)");
  }
  // The bag header record: header_len, header, data_len, padding.
  std::uint8_t len[4];
  if (readAt(kMagicLen, len, 4) != 4) {
    throw InputError(path_.string() + ": the file ends inside the bag header record");
  }
  const std::uint32_t header_len = le32(len);
  if (header_len > kMaxHeaderLen || kMagicLen + 4 + std::uint64_t{header_len} + 4 > file_size_) {
    throw InputError(path_.string() + ": the bag header record is damaged or cut (header length " +
                     std::to_string(header_len) + ")");
  }
  std::vector<std::uint8_t> header(header_len);
  readAt(kMagicLen + 4, header.data(), header_len);
  Fields f;
  if (!f.parse(header.data(), header.size()) || f.op() != kOpBagHeader) {
    throw InputError(path_.string() + ": the bag header record is damaged");
  }
  readAt(kMagicLen + 4 + header_len, len, 4);
  const std::uint64_t end = kMagicLen + 8 + std::uint64_t{header_len} + le32(len);
  index_pos_ = f.u64("index_pos").value_or(0);
  conn_count_ = f.u32("conn_count").value_or(0);
  chunk_count_ = f.u32("chunk_count").value_or(0);
  if (end > file_size_) {
    // Only the padding is missing; there is nothing after it to play.
    records_pos_ = file_size_;
    truncated_at_ = file_size_;
    damage(path_.string() + ": the file is cut at byte " + std::to_string(file_size_) +
           ", inside the bag header record: the bag holds no messages");
    return;
  }
  records_pos_ = end;
}

bool RosbagReader::readIndexSection() {
  std::string why;
  if (index_pos_ == 0) {
    why = "the bag header has no index position (the recorder did not close the bag)";
  } else if (index_pos_ < records_pos_ || index_pos_ >= file_size_) {
    why = "its index position " + std::to_string(index_pos_) +
          " lies beyond the end of the file (" + std::to_string(file_size_) +
          " bytes): the bag is truncated";
  }
  std::vector<std::uint8_t> buf, data;
  Fields f;
  std::uint64_t pos = index_pos_;
  while (why.empty()) {
    const Record r = readRecordAt(fd_, pos, file_size_, buf, f);
    if (r.status == Record::kEnd) break;
    if (r.status != Record::kOk) {
      why =
          "its index section is damaged at offset " + std::to_string(pos) + " (" + r.problem + ")";
      break;
    }
    data.resize(r.data_len);
    readAt(r.data_pos, data.data(), data.size());
    if (r.op == kOpConnection) {
      const auto id = f.u32("conn");
      if (!id) {
        why = "the connection record at offset " + std::to_string(pos) + " has no conn field";
        break;
      }
      addConnection(*id, f.str("topic"), data.data(), data.size(), pos);
    } else if (r.op == kOpChunkInfo) {
      Chunk c;
      const auto chunk_pos = f.u64("chunk_pos");
      const auto count = f.u32("count");
      const auto start = f.time("start_time");
      const auto end = f.time("end_time");
      if (f.u32("ver") != 1u || !chunk_pos || !count || !start || !end ||
          std::uint64_t{*count} * 8 != data.size() || *chunk_pos < records_pos_ ||
          *chunk_pos >= index_pos_) {
        why = "the chunk info record at offset " + std::to_string(pos) + " is damaged";
        break;
      }
      c.pos = *chunk_pos;
      c.start_time = *start;
      c.end_time = *end;
      c.messages = 0;
      for (std::uint32_t i = 0; i < *count; ++i) {
        const std::uint32_t conn = le32(data.data() + 8 * i);
        const std::uint32_t n = le32(data.data() + 8 * i + 4);
        c.counts.emplace_back(conn, n);
        c.messages += n;
      }
      chunks_.push_back(std::move(c));
    }
    pos = r.end;
  }
  if (why.empty() && chunk_count_ != 0 && chunks_.size() != chunk_count_) {
    why = "its index lists " + std::to_string(chunks_.size()) + " chunks, the bag header " +
          std::to_string(chunk_count_);
  }
  if (why.empty() && conn_count_ != 0 && connections_.size() != conn_count_) {
    why = "its index lists " + std::to_string(connections_.size()) +
          " connections, the bag header " + std::to_string(conn_count_);
  }
  if (!why.empty()) {
    const std::string text = path_.string() + ": " + why + " (the file has " +
                             std::to_string(file_size_) +
                             " bytes); playing it by scanning its chunks";
    // A bag that was never closed is not damaged, only unindexed; anything else is damage.
    if (index_pos_ == 0) {
      if (options_.warn) options_.warn(text);
    } else {
      damage(text);
    }
    return false;
  }
  std::sort(chunks_.begin(), chunks_.end(),
            [](const Chunk& a, const Chunk& b) { return a.pos < b.pos; });
  chunks_.erase(std::unique(chunks_.begin(), chunks_.end(),
                            [](const Chunk& a, const Chunk& b) { return a.pos == b.pos; }),
                chunks_.end());
  bool any = false;
  for (const Chunk& c : chunks_) {
    for (const auto& [conn, n] : c.counts) {
      const auto it = by_id_.find(conn);
      if (it != by_id_.end()) connections_[it->second].messages += n;
    }
    if (c.counts.empty()) continue;
    start_ = any ? std::min(start_, c.start_time) : c.start_time;
    end_ = any ? std::max(end_, c.end_time) : c.end_time;
    any = true;
  }
  return true;
}

void RosbagReader::addConnection(std::uint32_t id, const std::string& topic,
                                 const std::uint8_t* data, std::size_t size, std::uint64_t offset) {
  if (by_id_.count(id) != 0) return;
  Fields f;
  RosbagConnection c;
  c.id = id;
  c.index = connections_.size();
  c.topic = topic;
  if (f.parse(data, size)) {
    if (c.topic.empty()) c.topic = f.str("topic");
    c.type = f.str("type");
    c.md5sum = f.str("md5sum");
    c.message_definition = f.str("message_definition");
    c.callerid = f.str("callerid");
    c.latching = f.str("latching") == "1";
  } else {
    damage(where(offset) + ": the connection header of connection " + std::to_string(id) +
           " (topic " + topic + ") is damaged; its type is unknown");
  }
  by_id_.emplace(id, c.index);
  connections_.push_back(std::move(c));
}

void RosbagReader::readChunkHeader(Chunk& c) {
  std::vector<std::uint8_t> buf;
  Fields f;
  const Record r = readRecordAt(fd_, c.pos, file_size_, buf, f);
  if (r.status == Record::kBad || r.status == Record::kEnd || r.op != kOpChunk) return;
  c.compression = f.str("compression");
  c.size = f.u32("size").value_or(0);
  c.data_pos = r.data_pos;
  c.data_len = r.data_present;
  c.end = r.end;
  c.cut = r.status == Record::kCut;
  c.header_ok = f.u32("size").has_value();
  if (c.compression != "none" && c.compression != "bz2" && c.compression != "lz4") {
    throw InputError(where(c.pos) + ": chunk compression '" + c.compression +
                     "' is not supported (none, bz2, lz4)");
  }
}

void RosbagReader::readFirstLastTimes() {
  // Per connection, the first and last chunk holding it; the index data records right after
  // those chunks give its exact first and last record times.
  std::map<std::uint32_t, std::pair<std::size_t, std::size_t>> span;
  for (std::size_t i = 0; i < chunks_.size(); ++i) {
    for (const auto& [conn, n] : chunks_[i].counts) {
      if (n == 0) continue;
      auto [it, fresh] = span.emplace(conn, std::make_pair(i, i));
      if (!fresh) it->second.second = i;
    }
  }
  std::set<std::size_t> wanted;
  for (const auto& [conn, s] : span) {
    wanted.insert(s.first);
    wanted.insert(s.second);
  }
  std::vector<std::uint8_t> buf, data;
  Fields f;
  for (const std::size_t i : wanted) {
    const Chunk& c = chunks_[i];
    if (!c.header_ok || c.cut) continue;
    std::uint64_t pos = c.end;
    for (;;) {
      const Record r = readRecordAt(fd_, pos, file_size_, buf, f);
      if (r.status != Record::kOk || r.op != kOpIndexData) break;
      const auto conn = f.u32("conn");
      const auto count = f.u32("count");
      if (conn && count && *count > 0 && std::uint64_t{*count} * 12 == r.data_len) {
        const auto it = by_id_.find(*conn);
        const auto s = span.find(*conn);
        if (it != by_id_.end() && s != span.end()) {
          data.resize(r.data_len);
          readAt(r.data_pos, data.data(), data.size());
          Time lo = rosTime(data.data()), hi = lo;
          for (std::uint32_t k = 1; k < *count; ++k) {
            const Time t = rosTime(data.data() + 12 * k);
            lo = std::min(lo, t);
            hi = std::max(hi, t);
          }
          RosbagConnection& rc = connections_[it->second];
          if (s->second.first == i) rc.first = lo;
          if (s->second.second == i) rc.last = hi;
        }
      }
      pos = r.end;
    }
  }
}

void RosbagReader::scanRecords() {
  std::vector<std::uint8_t> buf, data;
  Fields f;
  struct Stats {
    std::uint64_t n = 0;
    Time first = 0, last = 0;
  };
  std::map<std::uint32_t, Stats> stats;
  std::uint64_t pos = records_pos_;
  while (pos < file_size_) {
    const Record r = readRecordAt(fd_, pos, file_size_, buf, f);
    if (r.status == Record::kEnd) break;
    if (r.status == Record::kBad) {
      damage(where(pos) + ": damaged record (" + r.problem +
             "); without an index, nothing after it can be found");
      break;
    }
    if (r.status == Record::kCut) {
      truncated_at_ = file_size_;
      if (r.op == kOpChunk && r.data_pos != 0) {
        Chunk c;
        c.pos = pos;
        chunks_.push_back(c);
        readChunkHeader(chunks_.back());
      }
      damage(path_.string() + ": the file is cut at byte " + std::to_string(file_size_) +
             ", inside the record at offset " + std::to_string(pos) + " (" + r.problem +
             "): the bag is truncated" +
             (r.op == kOpChunk ? "; the messages after the cut are lost" : ""));
      break;
    }
    if (r.op == kOpChunk) {
      Chunk c;
      c.pos = pos;
      chunks_.push_back(c);
      readChunkHeader(chunks_.back());
    } else if (r.op == kOpIndexData) {
      const auto conn = f.u32("conn");
      const auto count = f.u32("count");
      if (f.u32("ver") == 1u && conn && count && std::uint64_t{*count} * 12 == r.data_len &&
          !chunks_.empty()) {
        data.resize(r.data_len);
        readAt(r.data_pos, data.data(), data.size());
        Chunk& c = chunks_.back();
        c.counts.emplace_back(*conn, *count);
        c.messages = (c.messages < 0 ? 0 : c.messages) + *count;
        Stats& s = stats[*conn];
        for (std::uint32_t k = 0; k < *count; ++k) {
          const Time t = rosTime(data.data() + 12 * k);
          if (s.n == 0 || t < s.first) s.first = t;
          if (s.n == 0 || t > s.last) s.last = t;
          ++s.n;
        }
      }
    } else if (r.op == kOpConnection) {
      const auto id = f.u32("conn");
      if (id) {
        const std::string topic = f.str("topic");
        data.resize(r.data_len);
        readAt(r.data_pos, data.data(), data.size());
        addConnection(*id, topic, data.data(), data.size(), pos);
      }
    }
    // Chunk infos of a partial index section, stray message records and unknown ops carry
    // nothing that the chunks and index data do not: skipped.
    pos = r.end;
  }
  bool any = false;
  for (const auto& [id, s] : stats) {
    if (s.n == 0) continue;
    start_ = any ? std::min(start_, s.first) : s.first;
    end_ = any ? std::max(end_, s.last) : s.last;
    any = true;
  }
  pending_stats_.clear();
  for (const auto& [id, s] : stats) pending_stats_[id] = {s.n, s.first, s.last};
  for (RosbagConnection& c : connections_) {
    const auto it = pending_stats_.find(c.id);
    if (it != pending_stats_.end()) {
      c.messages = std::get<0>(it->second);
      c.first = std::get<1>(it->second);
      c.last = std::get<2>(it->second);
    }
  }
}

void RosbagReader::findConnectionsInChunks() {
  // Without the index section, connection records live only inside the chunks: decompress
  // them in order until every connection the bag header announces has been seen (all of
  // them if the header does not say, as in a bag whose recorder died).
  Fields f;
  for (Chunk& c : chunks_) {
    if (conn_count_ != 0 && connections_.size() >= conn_count_) break;
    if (!loadChunk(c, false)) continue;
    std::size_t p = 0;
    while (chunk_data_size_ - p >= 4) {
      const std::uint32_t hl = le32(chunk_data_.data() + p);
      if (hl > chunk_data_size_ - p - 4) break;
      const std::uint8_t* h = chunk_data_.data() + p + 4;
      const std::size_t after = p + 4 + hl;
      if (chunk_data_size_ - after < 4) break;
      const std::uint32_t dl = le32(chunk_data_.data() + after);
      if (dl > chunk_data_size_ - after - 4) break;
      if (f.parse(h, hl) && f.op() == kOpConnection && f.u32("conn")) {
        const std::uint32_t id = *f.u32("conn");
        if (by_id_.count(id) == 0) {
          addConnection(id, f.str("topic"), chunk_data_.data() + after + 4, dl, c.pos);
          const auto it = pending_stats_.find(id);
          if (it != pending_stats_.end()) {
            RosbagConnection& rc = connections_.back();
            rc.messages = std::get<0>(it->second);
            rc.first = std::get<1>(it->second);
            rc.last = std::get<2>(it->second);
          }
        }
      }
      p = after + 4 + dl;
    }
  }
  chunk_data_size_ = 0;
}

bool RosbagReader::loadChunk(Chunk& c, bool report) {
  const std::string lost = c.messages >= 0
                               ? "its " + std::to_string(c.messages) + " messages are lost"
                               : "its messages are lost";
  if (!c.header_ok) {
    if (report) {
      ++damaged_chunks_;
      damage(where(c.pos) + ": the chunk record's header is damaged; " + lost);
    }
    return false;
  }
  const std::size_t n = static_cast<std::size_t>(c.data_len);
  if (c.compression == "none") {
    if (chunk_data_.size() < n) chunk_data_.resize(n);
    chunk_data_size_ = readAt(c.data_pos, chunk_data_.data(), n);
    return true;
  }
  // Inflate no further than the limit: a damaged size field with good data still plays (the
  // output stops where the data does); data that would inflate past the limit is a bomb.
  const std::uint64_t allowed = std::min<std::uint64_t>(
      kMaxChunkSize, std::max<std::uint64_t>(kChunkInflationFloor, kMaxChunkInflation * n));
  const std::size_t cap = static_cast<std::size_t>(std::min<std::uint64_t>(c.size, allowed));
  if (compressed_.size() < n) compressed_.resize(n);
  const std::size_t got = readAt(c.data_pos, compressed_.data(), n);
  const Inflated r = c.compression == "bz2"
                         ? inflateBz2(compressed_.data(), got, cap, chunk_data_)
                         : inflateLz4(compressed_.data(), got, cap, chunk_data_);
  chunk_data_size_ = r.produced;
  if (!r.error.empty() && !c.cut) {
    chunk_data_size_ = 0;
    if (report) {
      ++damaged_chunks_;
      if (cap < c.size && r.produced >= cap) {
        damage(where(c.pos) + ": the chunk's " + std::to_string(n) + " bytes of " +
               c.compression + " data inflate past " + std::to_string(cap) +
               " bytes, the limit (1024 times its compressed size, at least 16 MiB, at most "
               "1 GiB; it declares " + std::to_string(c.size) + "); " + lost);
      } else {
        damage(where(c.pos) + ": the chunk's " + c.compression + " data is corrupt (" +
               r.error + "); " + lost);
      }
    }
    return false;
  }
  // A cut chunk keeps whatever its compressed prefix produced (lz4 blocks come out one by
  // one; a bzip2 block only whole).
  return true;
}

bool RosbagReader::next(RosbagMessageView& out) {
  if (!fields_) fields_ = std::make_unique<Fields>();
  Fields& f = *fields_;
  while (!finished_) {
    if (!chunk_loaded_) {
      if (next_chunk_ >= chunks_.size()) {
        finished_ = true;
        consumed_ = file_size_;
        break;
      }
      current_ = next_chunk_++;
      consumed_ = chunks_[current_].pos;
      if (!loadChunk(chunks_[current_], true)) continue;
      chunk_loaded_ = true;
      cursor_ = 0;
      chunk_messages_ = 0;
    }
    const Chunk& c = chunks_[current_];
    const std::size_t size = chunk_data_size_;
    std::string problem;
    if (cursor_ == size) {
      chunk_loaded_ = false;
      if (c.cut) {
        problem = "end";
      } else {
        continue;
      }
    } else if (size - cursor_ < 4) {
      problem = "a record header length";
    } else {
      const std::uint32_t hl = le32(chunk_data_.data() + cursor_);
      const std::size_t after = cursor_ + 4 + hl;
      if (hl > size - cursor_ - 4) {
        problem = "a record header";
      } else if (size - after < 4) {
        problem = "a record data length";
      } else {
        const std::uint32_t dl = le32(chunk_data_.data() + after);
        if (dl > size - after - 4) {
          problem = "a record's data";
        } else if (!f.parse(chunk_data_.data() + cursor_ + 4, hl)) {
          problem = "a record header's fields";
        } else {
          const std::size_t record = cursor_;
          cursor_ = after + 4 + dl;
          const auto op = f.op();
          if (op == kOpMessageData) {
            const auto conn = f.u32("conn");
            const auto t = f.time("time");
            const RosbagConnection* rc = conn ? connection(*conn) : nullptr;
            if (rc == nullptr || !t) {
              damage(where(c.pos) + ": chunk byte " + std::to_string(record) +
                     ": message record on an unknown connection or without a time; skipped");
              continue;
            }
            out.connection = rc;
            out.time = *t;
            out.data = chunk_data_.data() + after + 4;
            out.size = dl;
            out.chunk_offset = c.pos;
            ++chunk_messages_;
            ++messages_read_;
            return true;
          }
          if (op == kOpConnection && f.u32("conn")) {
            addConnection(*f.u32("conn"), f.str("topic"), chunk_data_.data() + after + 4, dl,
                          c.pos);
          }
          continue;
        }
      }
    }
    // The chunk's records end early: a cut file, or damage inside the chunk.
    chunk_loaded_ = false;
    if (c.cut) {
      finished_ = true;
      consumed_ = file_size_;
      damage(path_.string() + ": the file is cut at byte " + std::to_string(file_size_) +
             ", inside the chunk at offset " + std::to_string(c.pos) + ": " +
             std::to_string(chunk_messages_) +
             " complete messages of that chunk were read, the rest of the bag is lost");
      break;
    }
    ++damaged_chunks_;
    damage(where(c.pos) + ": at byte " + std::to_string(cursor_) +
           " of the chunk's uncompressed data, " + problem +
           " runs past the end of the chunk; the rest of the chunk is lost (" +
           std::to_string(chunk_messages_) + " messages of it were read)");
  }
  return false;
}

double RosbagReader::progress() const {
  if (file_size_ == 0 || finished_) return 1.0;
  double at = static_cast<double>(consumed_);
  if (chunk_loaded_ && chunk_data_size_ > 0) {
    const Chunk& c = chunks_[current_];
    const double len = static_cast<double>(c.end > c.pos ? c.end - c.pos : 0);
    at = static_cast<double>(c.pos) +
         len * static_cast<double>(cursor_) / static_cast<double>(chunk_data_size_);
  }
  return std::min(1.0, at / static_cast<double>(file_size_));
}

const RosbagConnection* RosbagReader::connection(std::uint32_t id) const {
  const auto it = by_id_.find(id);
  return it == by_id_.end() ? nullptr : &connections_[it->second];
}

std::vector<std::string> RosbagReader::topics() const {
  std::set<std::string> s;
  for (const auto& c : connections_) s.insert(c.topic);
  return {s.begin(), s.end()};
}

std::vector<const RosbagConnection*> RosbagReader::connectionsOf(const std::string& topic) const {
  std::vector<const RosbagConnection*> out;
  for (const auto& c : connections_) {
    if (c.topic == topic) out.push_back(&c);
  }
  return out;
}

std::string RosbagReader::compression() const {
  std::set<std::string> s;
  for (const auto& c : chunks_) {
    if (!c.compression.empty()) s.insert(c.compression);
  }
  std::string out;
  for (const auto& name : s) out += (out.empty() ? "" : ", ") + name;
  return out.empty() ? "none" : out;
}

// ---------------------------------------------------------------------------------------------
// RosbagWriter

namespace {

// The bag header record's size on disk, padding included: rosbag's, so that tools that
// rewrite the header in place find the room they expect.
constexpr std::size_t kBagHeaderRecordLen = 4096;

// Little-endian integers and the pieces of records.
void putLe32(std::string& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out += static_cast<char>((v >> (8 * i)) & 0xff);
}
void putLe64(std::string& out, std::uint64_t v) {
  putLe32(out, static_cast<std::uint32_t>(v));
  putLe32(out, static_cast<std::uint32_t>(v >> 32));
}
void putRosTime(std::string& out, Time t) {
  putLe32(out, static_cast<std::uint32_t>(t / kNanosPerSecond));
  putLe32(out, static_cast<std::uint32_t>(t % kNanosPerSecond));
}
// A header field "name=value", with its length.
void putField(std::string& out, std::string_view name, std::string_view value) {
  putLe32(out, static_cast<std::uint32_t>(name.size() + 1 + value.size()));
  out.append(name);
  out += '=';
  out.append(value);
}
void putFieldU32(std::string& out, std::string_view name, std::uint32_t v) {
  std::string b;
  putLe32(b, v);
  putField(out, name, b);
}
void putFieldU64(std::string& out, std::string_view name, std::uint64_t v) {
  std::string b;
  putLe64(b, v);
  putField(out, name, b);
}
void putFieldTime(std::string& out, std::string_view name, Time t) {
  std::string b;
  putRosTime(b, t);
  putField(out, name, b);
}
void putFieldOp(std::string& out, std::uint8_t op) {
  putField(out, "op", std::string_view(reinterpret_cast<const char*>(&op), 1));
}
void putRecord(std::string& out, const std::string& header, std::string_view data) {
  putLe32(out, static_cast<std::uint32_t>(header.size()));
  out += header;
  putLe32(out, static_cast<std::uint32_t>(data.size()));
  out.append(data);
}

std::string deflateBz2(const std::string& in) {
  // bzip2's documented bound for its output: 1% more than the input plus 600 bytes.
  std::string out(in.size() + in.size() / 100 + 601, '\0');
  unsigned n = static_cast<unsigned>(out.size());
  const int rc = BZ2_bzBuffToBuffCompress(out.data(), &n, const_cast<char*>(in.data()),
                                          static_cast<unsigned>(in.size()), 9, 0, 0);
  if (rc != BZ_OK) throw RuntimeError("bzip2 compression failed (" + std::to_string(rc) + ")");
  out.resize(n);
  return out;
}

std::string deflateLz4(const std::string& in) {
  std::string out(LZ4F_compressFrameBound(in.size(), nullptr), '\0');
  const std::size_t n = LZ4F_compressFrame(out.data(), out.size(), in.data(), in.size(), nullptr);
  if (LZ4F_isError(n)) {
    throw RuntimeError(std::string("lz4 compression failed (") + LZ4F_getErrorName(n) + ")");
  }
  out.resize(n);
  return out;
}

}  // namespace

RosbagWriter::RosbagWriter(const std::filesystem::path& path, Options options)
    : path_(path), options_(std::move(options)) {
  const std::string& c = options_.compression;
  if (c != "none" && c != "bz2" && c != "lz4") {
    throw InputError("ROS bag '" + path_.string() + "': chunk compression '" + c +
                     "' is not supported (none, bz2, lz4)");
  }
  out_.open(path_, std::ios::binary | std::ios::trunc);
  if (!out_) {
    throw RuntimeError("cannot write ROS bag '" + path_.string() + "': " + std::strerror(errno));
  }
  put(std::string(kMagic, kMagicLen));
  writeBagHeader(0, 0, 0);
}

RosbagWriter::~RosbagWriter() {
  try {
    close();
  } catch (...) {
    // Reported only by an explicit close().
  }
}

void RosbagWriter::put(const std::string& bytes) {
  out_.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out_) throw RuntimeError("error writing ROS bag '" + path_.string() + "'");
  pos_ += bytes.size();
}

void RosbagWriter::writeBagHeader(std::uint64_t index_pos, std::uint32_t conns,
                                  std::uint32_t chunks) {
  std::string header;
  putFieldU64(header, "index_pos", index_pos);
  putFieldU32(header, "conn_count", conns);
  putFieldU32(header, "chunk_count", chunks);
  putFieldOp(header, kOpBagHeader);
  std::string record;
  putRecord(record, header, std::string(kBagHeaderRecordLen - 8 - header.size(), ' '));
  put(record);
}

std::string RosbagWriter::connectionRecord(std::uint32_t id) const {
  const RosbagConnectionHeader& c = connections_[id];
  std::string header, data;
  putFieldOp(header, kOpConnection);
  putFieldU32(header, "conn", id);
  putField(header, "topic", c.topic);
  putField(data, "topic", c.topic);
  putField(data, "type", c.type);
  putField(data, "md5sum", c.md5sum);
  putField(data, "message_definition", c.message_definition);
  if (!c.callerid.empty()) putField(data, "callerid", c.callerid);
  if (c.latching) putField(data, "latching", "1");
  std::string record;
  putRecord(record, header, data);
  return record;
}

std::uint32_t RosbagWriter::addConnection(const RosbagConnectionHeader& header) {
  if (closed_) throw RuntimeError("ROS bag '" + path_.string() + "' is closed");
  if (header.topic.empty()) {
    throw InputError("ROS bag '" + path_.string() + "': a connection needs a topic");
  }
  connections_.push_back(header);
  recorded_.push_back(false);
  return static_cast<std::uint32_t>(connections_.size() - 1);
}

void RosbagWriter::write(std::uint32_t connection, Time time, const void* data, std::size_t size) {
  if (closed_) throw RuntimeError("ROS bag '" + path_.string() + "' is closed");
  if (connection >= connections_.size()) {
    throw InputError("ROS bag '" + path_.string() + "': no connection " +
                     std::to_string(connection) + " (" + std::to_string(connections_.size()) +
                     " added)");
  }
  if (time < 0 || time / kNanosPerSecond > std::numeric_limits<std::uint32_t>::max()) {
    throw InputError("ROS bag '" + path_.string() + "': time " + std::to_string(time) +
                     " ns is not a ROS time (uint32 seconds since 1970)");
  }
  if (size > std::numeric_limits<std::uint32_t>::max()) {
    throw InputError("ROS bag '" + path_.string() + "': a " + std::to_string(size) +
                     "-byte message does not fit in a record (4 GiB at most)");
  }
  Pending& p = pending_;
  if (!recorded_[connection]) {
    p.records += connectionRecord(connection);
    recorded_[connection] = true;
  }
  const std::uint64_t offset = p.records.size();
  if (offset > std::numeric_limits<std::uint32_t>::max()) {
    throw InputError("ROS bag '" + path_.string() + "': a chunk over 4 GiB (chunk_size " +
                     std::to_string(options_.chunk_size) + ")");
  }
  std::string header;
  putFieldOp(header, kOpMessageData);
  putFieldU32(header, "conn", connection);
  putFieldTime(header, "time", time);
  putRecord(p.records, header, std::string_view(static_cast<const char*>(data), size));
  p.start = p.index.empty() ? time : std::min(p.start, time);
  p.end = p.index.empty() ? time : std::max(p.end, time);
  p.index[connection].emplace_back(time, static_cast<std::uint32_t>(offset));
  if (options_.layout) {
    p.messages.push_back({connection, time, chunks_.size(), offset, p.records.size()});
  }
  if (p.records.size() >= options_.chunk_size) closeChunk();
}

void RosbagWriter::closeChunk() {
  if (closed_) throw RuntimeError("ROS bag '" + path_.string() + "' is closed");
  Pending& p = pending_;
  if (p.index.empty()) return;  // nothing written since the last chunk
  if (p.records.size() > std::numeric_limits<std::uint32_t>::max()) {
    throw InputError("ROS bag '" + path_.string() + "': a chunk over 4 GiB");
  }
  const std::string& c = options_.compression;
  const std::string data = c == "bz2"   ? deflateBz2(p.records)
                           : c == "lz4" ? deflateLz4(p.records)
                                        : std::string();
  const std::string_view stored = c == "none" ? std::string_view(p.records) : data;
  ChunkLayout chunk;
  chunk.pos = pos_;
  chunk.size = p.records.size();
  chunk.data_len = stored.size();
  chunk.start_time = p.start;
  chunk.end_time = p.end;
  std::string header;
  putField(header, "compression", c);
  putFieldOp(header, kOpChunk);
  putFieldU32(header, "size", static_cast<std::uint32_t>(p.records.size()));
  chunk.data_pos = chunk.pos + 4 + header.size() + 4;
  std::string record;
  putRecord(record, header, stored);
  put(record);
  chunk.end = pos_;
  std::map<std::uint32_t, std::uint32_t> counts;
  for (const auto& [conn, entries] : p.index) {
    std::string index_header, index_data;
    putFieldOp(index_header, kOpIndexData);
    putFieldU32(index_header, "ver", 1);
    putFieldU32(index_header, "conn", conn);
    putFieldU32(index_header, "count", static_cast<std::uint32_t>(entries.size()));
    for (const auto& [t, offset] : entries) {
      putRosTime(index_data, t);
      putLe32(index_data, offset);
    }
    std::string index_record;
    putRecord(index_record, index_header, index_data);
    put(index_record);
    counts[conn] = static_cast<std::uint32_t>(entries.size());
  }
  chunk.index_end = pos_;
  chunks_.push_back(chunk);
  chunk_counts_.push_back(std::move(counts));
  messages_.insert(messages_.end(), p.messages.begin(), p.messages.end());
  pending_ = Pending{};
}

void RosbagWriter::close() {
  if (closed_) return;
  closeChunk();
  closed_ = true;
  if (options_.index) {
    const std::uint64_t index_pos = pos_;
    for (std::uint32_t id = 0; id < connections_.size(); ++id) put(connectionRecord(id));
    for (std::size_t k = 0; k < chunks_.size(); ++k) {
      std::string header, data;
      putFieldOp(header, kOpChunkInfo);
      putFieldU32(header, "ver", 1);
      putFieldU64(header, "chunk_pos", chunks_[k].pos);
      putFieldTime(header, "start_time", chunks_[k].start_time);
      putFieldTime(header, "end_time", chunks_[k].end_time);
      putFieldU32(header, "count", static_cast<std::uint32_t>(chunk_counts_[k].size()));
      for (const auto& [conn, n] : chunk_counts_[k]) {
        putLe32(data, conn);
        putLe32(data, n);
      }
      std::string record;
      putRecord(record, header, data);
      put(record);
    }
    // The bag header, now that the index position is known: same size, same place.
    const std::uint64_t end = pos_;
    out_.seekp(static_cast<std::streamoff>(kMagicLen));
    pos_ = kMagicLen;
    writeBagHeader(index_pos, static_cast<std::uint32_t>(connections_.size()),
                   static_cast<std::uint32_t>(chunks_.size()));
    pos_ = end;
  }
  out_.close();
  if (out_.fail()) throw RuntimeError("error writing ROS bag '" + path_.string() + "'");
}

}  // namespace strata::formats
