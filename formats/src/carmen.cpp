#include "strata/formats/carmen.h"

#include <zlib.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <system_error>

#include "strata/error.h"
#include "strata/formats/field_lines.h"
#include "strata/formats/limits.h"
#include "strata/formats/time_text.h"

namespace strata::formats {
namespace {

gzFile asGz(void* p) { return static_cast<gzFile>(p); }

// Counts are written as integers; a huge value cannot be right for one log line and would only
// make us allocate, so cap it well above any scanner's beam count.
constexpr std::size_t kMaxCount = kMaxBeamsPerScan;

bool parseCount(std::string_view s, std::size_t& out) {
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size() && out <= kMaxCount;
}

// Reads the fields of one line in order, remembering the first problem. Field numbers in
// messages are 1-based and count the message name as field 1, as `awk '{print $N}'` does.
class FieldCursor {
 public:
  FieldCursor(const std::vector<std::string_view>& f, const char* kind) : f_(f), kind_(kind) {}

  double number(const char* what) {
    std::optional<double> v;
    if (error_.empty() && !(v = parseNumber(f_[pos_]))) fail(what, "is not a number");
    ++pos_;
    return v.value_or(0.0);
  }
  float value(const char* what) { return static_cast<float>(number(what)); }
  // An integer field (laser type, remission mode): a number with no fraction, within int.
  int integer(const char* what) {
    std::optional<double> v;
    if (error_.empty()) {
      v = parseNumber(f_[pos_]);
      if (!v || !(std::trunc(*v) == *v && *v >= std::numeric_limits<int>::min() &&
                  *v <= std::numeric_limits<int>::max())) {
        fail(what, "is not an integer");
        v.reset();
      }
    }
    ++pos_;
    return v ? static_cast<int>(*v) : 0;
  }
  std::size_t count(const char* what) {
    std::size_t v = 0;
    if (error_.empty() && !parseCount(f_[pos_], v))
      fail(what, "is not a valid count (an integer, at most " + std::to_string(kMaxCount) +
                     ", the limit)");
    ++pos_;
    return v;
  }
  Time stamp() {
    std::optional<Time> t;
    if (error_.empty() && !(t = parseDecimalSeconds(f_[pos_]))) {
      fail("timestamp", "is not a number");
    }
    ++pos_;
    return t.value_or(0);
  }
  std::string_view word() { return f_[pos_++]; }
  Pose2d pose(const char* what) {
    Pose2d p;
    p.x = number(what);
    p.y = number(what);
    p.theta = number(what);
    return p;
  }
  std::size_t pos() const { return pos_; }
  const std::string& error() const { return error_; }

 private:
  void fail(const char* what, const std::string& problem) {
    error_ = std::string("field ") + std::to_string(pos_ + 2) + " of " + kind_ + " (" + what +
             ") '" + std::string(f_[pos_]) + "' " + problem;
  }
  const std::vector<std::string_view>& f_;
  const char* kind_;
  std::size_t pos_ = 0;
  std::string error_;
};

constexpr std::size_t kTrailer = 3;  // ipc_timestamp ipc_hostname logger_timestamp

// Appends " VALUE" in the shortest text that reads back to the same value (std::to_chars
// without a format: the shorter of fixed and scientific, "inf" and "nan" as they are).
template <typename T>
void appendNumber(std::string& line, T value) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, value);
  line += ' ';
  line.append(buf, r.ptr);
}

void appendPose(std::string& line, const Pose2d& p) {
  appendNumber(line, p.x);
  appendNumber(line, p.y);
  appendNumber(line, p.theta);
}

// A float as the reader reads it back: through a double. The float's shortest text nearly
// always survives that double rounding; where it does not (of all 2^32 floats, only
// +-7.038531e-26), the double's shortest text of the same value is written instead.
void appendFloat(std::string& line, float value) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, value);
  double back = 0.0;
  const auto p = std::from_chars(buf, r.ptr, back);
  const float read = static_cast<float>(back);
  if (p.ec == std::errc() && std::memcmp(&read, &value, sizeof value) == 0) {
    line += ' ';
    line.append(buf, r.ptr);
  } else if (std::isnan(value)) {
    appendNumber(line, value);  // any NaN reads back as a NaN
  } else {
    appendNumber(line, static_cast<double>(value));
  }
}

void appendValues(std::string& line, const std::vector<float>& values) {
  appendNumber(line, values.size());
  for (const float v : values) appendFloat(line, v);
}

}  // namespace

const char* carmenLayout(CarmenKind k) {
  switch (k) {
    case CarmenKind::kOdom:
      return "ODOM x y theta tv rv accel ipc_timestamp ipc_hostname logger_timestamp";
    case CarmenKind::kFrontLaser:
      return "FLASER num_readings [range_readings] x y theta odom_x odom_y odom_theta "
             "ipc_timestamp ipc_hostname logger_timestamp";
    case CarmenKind::kRearLaser:
      return "RLASER num_readings [range_readings] x y theta odom_x odom_y odom_theta "
             "ipc_timestamp ipc_hostname logger_timestamp";
    case CarmenKind::kRobotLaser1:
      return "ROBOTLASER1 laser_type start_angle field_of_view angular_resolution "
             "maximum_range accuracy remission_mode num_readings [range_readings] "
             "num_remissions [remissions] laser_pose_x laser_pose_y laser_pose_theta "
             "robot_pose_x robot_pose_y robot_pose_theta laser_tv laser_rv "
             "forward_safety_dist side_safety_dist turn_axis ipc_timestamp ipc_hostname "
             "logger_timestamp";
  }
  return "?";
}

const char* carmenKindName(CarmenKind k) {
  switch (k) {
    case CarmenKind::kOdom:
      return "ODOM";
    case CarmenKind::kFrontLaser:
      return "FLASER";
    case CarmenKind::kRearLaser:
      return "RLASER";
    case CarmenKind::kRobotLaser1:
      return "ROBOTLASER1";
  }
  return "?";
}

CarmenLaserConfig guessFlaserGeometry(std::size_t n) {
  CarmenLaserConfig c;
  c.start_angle = -M_PI / 2.0;
  if (n == 180 || n == 181) {
    c.angular_resolution = M_PI / 180.0;
  } else if (n == 360 || n == 361) {
    c.angular_resolution = M_PI / 360.0;
  } else if (n == 400 || n == 401) {
    c.angular_resolution = M_PI / 720.0;
  } else {
    c.angular_resolution = n > 1 ? M_PI / static_cast<double>(n - 1) : 0.0;
  }
  c.fov = n > 0 ? c.angular_resolution * static_cast<double>(n - 1) : 0.0;
  c.max_range = 80.0;
  c.accuracy = 0.01;
  return c;
}

CarmenReader::CarmenReader(const std::filesystem::path& path, Options options)
    : path_(path), options_(std::move(options)) {
  std::error_code ec;
  const auto status = std::filesystem::status(path_, ec);
  if (ec || !std::filesystem::exists(status)) {
    throw InputError("CARMEN log '" + path_.string() + "' does not exist");
  }
  if (std::filesystem::is_directory(status)) {
    throw InputError("CARMEN log '" + path_.string() + "' is a directory, not a file");
  }
  file_size_ = std::filesystem::file_size(path_, ec);
  if (ec) file_size_ = 0;
  {
    std::ifstream probe(path_, std::ios::binary);
    if (!probe) {
      throw InputError("cannot open CARMEN log '" + path_.string() + "': " + std::strerror(errno));
    }
    unsigned char magic[2] = {0, 0};
    probe.read(reinterpret_cast<char*>(magic), 2);
    gzipped_ = probe.gcount() == 2 && magic[0] == 0x1f && magic[1] == 0x8b;
  }
  gzFile gz = gzopen(path_.c_str(), "rb");
  if (gz == nullptr) {
    throw InputError("cannot open CARMEN log '" + path_.string() +
                     "': " + std::strerror(errno ? errno : ENOMEM));
  }
  gzbuffer(gz, 256 * 1024);  // fewer, larger reads; logs are read front to back once
  gz_ = gz;
}

CarmenReader::~CarmenReader() {
  if (gz_ != nullptr) gzclose(asGz(gz_));
}

std::size_t CarmenReader::unknownTotal() const {
  std::size_t n = 0;
  for (const auto& [name, count] : unknown_) n += count;
  return n;
}

double CarmenReader::progress() const {
  if (eof_ || file_size_ == 0) return eof_ ? 1.0 : 0.0;
  const z_off_t off = gzoffset(asGz(gz_));
  if (off < 0) return -1.0;
  return std::min(1.0, static_cast<double>(off) / static_cast<double>(file_size_));
}

bool CarmenReader::readLine(std::string& line) {
  line.clear();
  if (eof_) return false;
  char chunk[16384];
  for (;;) {
    if (gzgets(asGz(gz_), chunk, sizeof chunk) == nullptr) {
      int err = Z_OK;
      const char* msg = gzerror(asGz(gz_), &err);
      eof_ = true;
      if (err != Z_OK) {
        // A truncated or corrupt gzip stream: report what is left of it like a bad line.
        ++line_;
        reportMalformed(std::string("cannot read further (") + msg + "), the file ends here");
        return false;
      }
      if (line.empty()) return false;
      break;  // last line without a trailing newline
    }
    const std::size_t len = std::strlen(chunk);
    line.append(chunk, len);
    if (len > 0 && chunk[len - 1] == '\n') break;
  }
  ++line_;
  while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.pop_back();
  return true;
}

void CarmenReader::reportMalformed(const std::string& reason) {
  const std::string text = path_.string() + ":" + std::to_string(line_) + ": " + reason;
  if (options_.strict) throw InputError(text);
  ++malformed_;
  if (options_.warn) options_.warn(text);
}

bool CarmenReader::next(CarmenRecord& record) {
  while (readLine(buffer_)) {
    const std::vector<std::string_view> fields = splitFields(buffer_);
    if (fields.empty() || fields.front().front() == '#') continue;
    const std::string_view name = fields.front();
    CarmenKind kind;
    if (name == "ODOM") {
      kind = CarmenKind::kOdom;
    } else if (name == "FLASER") {
      kind = CarmenKind::kFrontLaser;
    } else if (name == "RLASER") {
      kind = CarmenKind::kRearLaser;
    } else if (name == "ROBOTLASER1") {
      kind = CarmenKind::kRobotLaser1;
    } else {
      if (name != "PARAM" && name != "SYNC") ++unknown_[std::string(name)];
      continue;
    }
    const std::vector<std::string_view> rest(fields.begin() + 1, fields.end());
    if (parse(kind, rest, record)) return true;
  }
  return false;
}

bool CarmenReader::parse(CarmenKind kind, const std::vector<std::string_view>& f, CarmenRecord& r) {
  const char* name = carmenKindName(kind);
  const std::size_t n_fields = f.size();
  auto tooFew = [&](std::size_t need) {
    reportMalformed(std::string("too few fields: ") + name + " needs at least " +
                    std::to_string(need) + " after the message name, the line has " +
                    std::to_string(n_fields));
    return false;
  };

  r = CarmenRecord{};
  r.kind = kind;
  r.line = line_;
  FieldCursor c(f, name);

  if (kind == CarmenKind::kOdom) {
    constexpr std::size_t kNeed = 6 + kTrailer;
    if (n_fields < kNeed) return tooFew(kNeed);
    if (n_fields > kNeed) {
      reportMalformed(std::string("too many fields: ODOM has ") + std::to_string(kNeed) +
                      " after the message name, the line has " + std::to_string(n_fields));
      return false;
    }
    r.odom = c.pose("pose");
    r.tv = c.number("tv");
    r.rv = c.number("rv");
    r.accel = c.number("accel");
  } else if (kind == CarmenKind::kFrontLaser || kind == CarmenKind::kRearLaser) {
    constexpr std::size_t kFixed = 1 + 6 + kTrailer;  // count, two poses, trailer
    if (n_fields < kFixed) return tooFew(kFixed);
    const std::size_t n = c.count("range count");
    if (!c.error().empty()) {
      reportMalformed(c.error());
      return false;
    }
    if (n_fields != kFixed + n) {
      reportMalformed(std::string(name) + " declares " + std::to_string(n) +
                      " ranges but the line holds " + std::to_string(n_fields - kFixed) +
                      " values besides its poses and timestamps");
      return false;
    }
    r.ranges.reserve(n);
    for (std::size_t i = 0; i < n; ++i) r.ranges.push_back(c.value("range"));
    r.laser_pose = c.pose("laser pose");
    r.robot_pose = c.pose("odometry pose");
    r.config = guessFlaserGeometry(n);
  } else {
    // 7 config fields, range count, remission count, 11 pose/velocity/safety fields, trailer.
    constexpr std::size_t kConfig = 7;
    constexpr std::size_t kTail = 11 + kTrailer;
    constexpr std::size_t kFixed = kConfig + 2 + kTail;
    if (n_fields < kFixed) return tooFew(kFixed);
    CarmenLaserConfig& cfg = r.config;
    cfg.laser_type = c.integer("laser_type");
    cfg.start_angle = c.number("start_angle");
    cfg.fov = c.number("field_of_view");
    cfg.angular_resolution = c.number("angular_resolution");
    cfg.max_range = c.number("maximum_range");
    cfg.accuracy = c.number("accuracy");
    cfg.remission_mode = c.integer("remission_mode");
    const std::size_t n = c.count("range count");
    if (!c.error().empty()) {
      reportMalformed(c.error());
      return false;
    }
    // The remission count sits right after the ranges; if the range count is wrong, that
    // position is off the line or holds something else, and the totals below disagree.
    if (kConfig + 1 + n + 1 + kTail > n_fields) {
      reportMalformed(std::string(name) + " declares " + std::to_string(n) +
                      " ranges but the line holds at most " + std::to_string(n_fields - kFixed) +
                      " range and remission values");
      return false;
    }
    r.ranges.reserve(n);
    for (std::size_t i = 0; i < n; ++i) r.ranges.push_back(c.value("range"));
    const std::size_t m = c.count("remission count");
    if (!c.error().empty()) {
      reportMalformed(c.error());
      return false;
    }
    if (n_fields != kFixed + n + m) {
      reportMalformed(std::string(name) + " declares " + std::to_string(n) + " ranges and " +
                      std::to_string(m) + " remissions but the line holds " +
                      std::to_string(n_fields - kFixed) + " such values");
      return false;
    }
    r.remissions.reserve(m);
    for (std::size_t i = 0; i < m; ++i) r.remissions.push_back(c.value("remission"));
    r.laser_pose = c.pose("laser pose");
    r.robot_pose = c.pose("robot pose");
    r.tv = c.number("tv");
    r.rv = c.number("rv");
    r.forward_safety = c.number("forward_safety_dist");
    r.side_safety = c.number("side_safety_dist");
    r.turn_axis = c.number("turn_axis");
    r.has_config = true;
  }
  r.stamp = c.stamp();
  r.host = std::string(c.word());
  r.logger_timestamp = c.number("logger timestamp");
  if (!c.error().empty()) {
    reportMalformed(c.error());
    return false;
  }
  if (kind == CarmenKind::kRobotLaser1 &&
      !(std::isfinite(r.config.start_angle) && std::isfinite(r.config.angular_resolution))) {
    // Without a finite geometry no beam has a direction.
    reportMalformed("ROBOTLASER1 start_angle or angular_resolution is not finite");
    return false;
  }
  return true;
}

std::string formatCarmenLine(const CarmenRecord& r) {
  if (r.host.empty() || r.host.find_first_of(" \t\r\n\v\f") != std::string::npos) {
    throw InputError(std::string("a CARMEN ") + carmenKindName(r.kind) + " record's host '" +
                     r.host + "' is not one word: the line would not read back");
  }
  std::string line = carmenKindName(r.kind);
  line.reserve(64 + 10 * (r.ranges.size() + r.remissions.size()));
  switch (r.kind) {
    case CarmenKind::kOdom:
      appendPose(line, r.odom);
      appendNumber(line, r.tv);
      appendNumber(line, r.rv);
      appendNumber(line, r.accel);
      break;
    case CarmenKind::kFrontLaser:
    case CarmenKind::kRearLaser:
      appendValues(line, r.ranges);
      appendPose(line, r.laser_pose);
      appendPose(line, r.robot_pose);
      break;
    case CarmenKind::kRobotLaser1: {
      const CarmenLaserConfig& c = r.config;
      if (!(std::isfinite(c.start_angle) && std::isfinite(c.angular_resolution))) {
        // The reader refuses such a line: no beam would have a direction.
        throw InputError(
            "a CARMEN ROBOTLASER1 record's start_angle or angular_resolution "
            "is not finite: the line would not read back");
      }
      appendNumber(line, c.laser_type);
      appendNumber(line, c.start_angle);
      appendNumber(line, c.fov);
      appendNumber(line, c.angular_resolution);
      appendNumber(line, c.max_range);
      appendNumber(line, c.accuracy);
      appendNumber(line, c.remission_mode);
      appendValues(line, r.ranges);
      appendValues(line, r.remissions);
      appendPose(line, r.laser_pose);
      appendPose(line, r.robot_pose);
      appendNumber(line, r.tv);
      appendNumber(line, r.rv);
      appendNumber(line, r.forward_safety);
      appendNumber(line, r.side_safety);
      appendNumber(line, r.turn_axis);
      break;
    }
  }
  line += ' ';
  line += formatDecimalSeconds(r.stamp);
  line += ' ';
  line += r.host;
  appendNumber(line, r.logger_timestamp);
  return line;
}

CarmenWriter::CarmenWriter(const std::filesystem::path& path) : path_(path) {
  std::FILE* f = std::fopen(path_.c_str(), "wb");
  if (f == nullptr) {
    throw RuntimeError("cannot write CARMEN log '" + path_.string() + "': " + std::strerror(errno));
  }
  file_ = f;
}

CarmenWriter::~CarmenWriter() {
  if (file_ != nullptr) std::fclose(static_cast<std::FILE*>(file_));
}

void CarmenWriter::put(const std::string& line) {
  if (file_ == nullptr) throw RuntimeError("CARMEN log '" + path_.string() + "' is closed");
  std::FILE* f = static_cast<std::FILE*>(file_);
  std::fwrite(line.data(), 1, line.size(), f);
  std::fputc('\n', f);
  ++lines_;
}

void CarmenWriter::comment(std::string_view text) {
  std::size_t start = 0;
  for (;;) {
    const std::size_t end = text.find('\n', start);
    const std::string_view part = text.substr(start, end - start);
    put(part.empty() ? std::string("#") : "# " + std::string(part));
    if (end == std::string_view::npos) break;
    start = end + 1;
  }
}

void CarmenWriter::write(const CarmenRecord& record) { put(formatCarmenLine(record)); }

void CarmenWriter::close() {
  if (file_ == nullptr) return;
  std::FILE* f = static_cast<std::FILE*>(file_);
  file_ = nullptr;
  const bool bad = std::ferror(f) != 0;
  const int rc = std::fclose(f);
  if (bad || rc != 0) {
    throw RuntimeError("error writing CARMEN log '" + path_.string() + "'");
  }
}

}  // namespace strata::formats
