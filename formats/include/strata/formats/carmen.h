// CARMEN robot logs (.clf, .log; Thrun, Montemerlo et al., CARMEN, the Carnegie Mellon Robot
// Navigation Toolkit): one message per text line, the message name first, every line ending
// with `ipc_timestamp ipc_hostname logger_timestamp`. CarmenReader parses them line by line
// (plain or gzip); CarmenWriter and formatCarmenLine() write the same lines.
//
// Reader contract (CarmenReader)
// - The constructor opens the file (plain text or gzip, told apart by the gzip magic bytes
//   1f 8b; both are read through zlib, which passes plain files through). A file that cannot
//   be opened throws strata::InputError naming the path.
// - next() returns the next record of a supported kind, in file order, or false at the end.
//   Supported kinds (fields after the message name; every line ends with
//   `ipc_timestamp ipc_hostname logger_timestamp`):
//     ODOM        x y theta tv rv accel
//     FLASER      n r1..rn x y theta odom_x odom_y odom_theta       (front laser, old format)
//     RLASER      same as FLASER                                    (rear laser, old format)
//     ROBOTLASER1 laser_type start_angle fov angular_res max_range accuracy remission_mode
//                 n r1..rn m rem1..remm laser_x laser_y laser_theta robot_x robot_y robot_theta
//                 tv rv forward_safety side_safety turn_axis
//   In FLASER/RLASER, (x, y, theta) is the laser's pose and (odom_x, odom_y, odom_theta) the
//   robot's odometry pose; the line carries no beam geometry (see guessFlaserGeometry()).
// - Skipped silently: blank lines, comments (#), PARAM and SYNC. Any other message name
//   (NEFF, TRUEPOS, RAWLASER*, ROBOTLASER0/2, LASER3/4, ...) is skipped and counted per name
//   in unknownKinds(): those kinds are not parsed by this reader.
// - A malformed line of a supported kind (too few fields, a range/remission count that
//   disagrees with the number of values, a field that is not a number) is "FILE:LINE: reason".
//   With Options::strict it throws strata::InputError with that text; otherwise it is handed
//   to Options::warn (if set), counted in malformed(), and skipped.
// - The stamp of a record is the IPC timestamp (third field from the end), converted from its
//   decimal text to integer nanoseconds by strata/formats/time_text.h (exact decimals, so that
//   a relations file's "1134864645.90321" equals the log's "1134864645.903210" to the
//   nanosecond; exponents such as GMapping-corrected logs' "4.4e-38" through a double).
//   Numbers are read by parseNumber (field_lines.h: a leading '+' accepted; "inf", "nan" and
//   exponents are numbers).
//
// Writer contract (formatCarmenLine, CarmenWriter)
// - formatCarmenLine() writes one record as the line of its kind (layouts above, and
//   carmenLayout()), without the newline; what the reader reads from that line is the record:
//     ODOM        odom, tv, rv, accel
//     FLASER      ranges, laser_pose, robot_pose (the reader adds guessFlaserGeometry(n))
//     RLASER      the same
//     ROBOTLASER1 config, ranges, remissions, laser_pose, robot_pose, tv, rv, forward_safety,
//                 side_safety, turn_axis
//   plus, for every kind, stamp, host and logger_timestamp. Fields the kind does not carry
//   (and `line`, `has_config`) are not written.
// - Lossless: the stamp goes through formatDecimalSeconds() (nine decimals: the same ns back);
//   every other number is written in the shortest text that reads back to the same value
//   (std::to_chars: doubles as doubles, ranges and remissions as floats, except the two
//   floats, +-7.038531e-26, whose shortest text the reader's double would round elsewhere;
//   "inf", "-inf", "nan" included; exponents where shorter, "1e-07"); laser_type and
//   remission_mode as integers. Quantising (a sensor's resolution) is the caller's choice,
//   made on the values.
// - A record the reader would not read back is refused with strata::InputError before
//   anything is written: a host that is empty or holds whitespace, a ROBOTLASER1 whose
//   start_angle or angular_resolution is not finite.
// - CarmenWriter writes a plain-text file (created or truncated; "cannot write PATH: why" as
//   strata::RuntimeError): comment() writes "# TEXT" lines (one per line of TEXT), write() one
//   record's line. close() flushes and reports a write error as RuntimeError naming the path;
//   the destructor closes without reporting. linesWritten() counts every line, comments
//   included, so a record's line number is known for the reader's "FILE:LINE" messages.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "strata/geometry.h"
#include "strata/message.h"

namespace strata::formats {

enum class CarmenKind { kOdom, kFrontLaser, kRearLaser, kRobotLaser1 };

// Beam geometry of a laser record. Angles in radians, ranges in metres.
struct CarmenLaserConfig {
  int laser_type = 0;
  double start_angle = 0.0;
  double fov = 0.0;
  double angular_resolution = 0.0;
  double max_range = 0.0;
  double accuracy = 0.0;
  int remission_mode = 0;
};

// One parsed line. Fields not carried by a kind keep their defaults.
struct CarmenRecord {
  CarmenKind kind = CarmenKind::kOdom;
  std::size_t line = 0;  // 1-based line number in the file
  Time stamp = 0;        // IPC timestamp, ns
  std::string host;
  double logger_timestamp = 0.0;  // seconds, as written

  // ODOM: odometry pose and velocities (m/s, rad/s, m/s^2).
  Pose2d odom;
  double tv = 0.0, rv = 0.0, accel = 0.0;

  // Lasers.
  bool has_config = false;  // true for ROBOTLASER1: geometry comes from the line
  CarmenLaserConfig config;
  std::vector<float> ranges;
  std::vector<float> remissions;
  Pose2d laser_pose;  // laser in the odometry frame
  Pose2d robot_pose;  // robot's odometry pose at the scan (FLASER odom_*, ROBOTLASER1 robot_*)
  double forward_safety = 0.0, side_safety = 0.0, turn_axis = 0.0;  // ROBOTLASER1 only
};

// Beam geometry of an old-format FLASER/RLASER line, which does not carry any. This follows
// what CARMEN's own log reader assumes for SICK LMS scanners: the first beam at -90 deg, an
// increment of 1 deg for 180/181 beams, 0.5 deg for 360/361 and 0.25 deg for 400/401, and
// otherwise 180 deg spread over n - 1 gaps. So 181 and 361 beams span exactly -90..+90 deg,
// and 180 beams span -90..+89 deg (the scanner's last beam was dropped, not the spacing
// stretched). Maximum range 80 m: SICK "no return" readings (81.83, 81.91) lie above it.
CarmenLaserConfig guessFlaserGeometry(std::size_t num_readings);

// The message name of a kind: "ODOM", "FLASER", "RLASER", "ROBOTLASER1".
const char* carmenKindName(CarmenKind kind);

// The field layout of a kind's line, as a CARMEN log's header comments list it
// ("ODOM x y theta tv rv accel ipc_timestamp ipc_hostname logger_timestamp").
const char* carmenLayout(CarmenKind kind);

class CarmenReader {
 public:
  struct Options {
    bool strict = false;
    std::function<void(const std::string&)> warn;  // gets "FILE:LINE: reason"
  };

  CarmenReader(const std::filesystem::path& path, Options options);
  explicit CarmenReader(const std::filesystem::path& path) : CarmenReader(path, Options{}) {}
  ~CarmenReader();
  CarmenReader(const CarmenReader&) = delete;
  CarmenReader& operator=(const CarmenReader&) = delete;

  // Reads up to the next supported record. Returns false at the end of the file.
  bool next(CarmenRecord& record);

  // Fraction of the file's bytes consumed, in [0, 1] (compressed bytes for gzip).
  double progress() const;

  const std::filesystem::path& path() const { return path_; }
  bool gzipped() const { return gzipped_; }
  std::size_t linesRead() const { return line_; }
  std::size_t malformed() const { return malformed_; }
  std::size_t unknownTotal() const;
  const std::map<std::string, std::size_t>& unknownKinds() const { return unknown_; }

 private:
  bool readLine(std::string& line);
  // Parses a line of a supported kind; returns false (after reporting) if malformed.
  bool parse(CarmenKind kind, const std::vector<std::string_view>& fields, CarmenRecord& out);
  void reportMalformed(const std::string& reason);

  std::filesystem::path path_;
  Options options_;
  void* gz_ = nullptr;  // gzFile; kept opaque so users need not include zlib.h
  bool gzipped_ = false;
  bool eof_ = false;
  std::uintmax_t file_size_ = 0;
  std::size_t line_ = 0;
  std::size_t malformed_ = 0;
  std::map<std::string, std::size_t> unknown_;
  std::string buffer_;
};

// The line of `record` (see the writer contract), without the newline.
std::string formatCarmenLine(const CarmenRecord& record);

class CarmenWriter {
 public:
  explicit CarmenWriter(const std::filesystem::path& path);
  ~CarmenWriter();
  CarmenWriter(const CarmenWriter&) = delete;
  CarmenWriter& operator=(const CarmenWriter&) = delete;

  // "# TEXT", one such line per line of `text`.
  void comment(std::string_view text);
  void write(const CarmenRecord& record);
  // Flushes and closes; a write error is a RuntimeError naming the path.
  void close();

  const std::filesystem::path& path() const { return path_; }
  std::size_t linesWritten() const { return lines_; }

 private:
  void put(const std::string& line);

  std::filesystem::path path_;
  void* file_ = nullptr;  // std::FILE*
  std::size_t lines_ = 0;
};

}  // namespace strata::formats
