// Tests of the CARMEN log format (carmen.h): CarmenReader on the real logs in ../shared/data and
// on small hand-made files, and CarmenWriter's lines read back field by field.
// The expected counts were taken independently of this code, with
//   grep -c '^FLASER' mit-csail.clf                         -> 1988 (and 0 ODOM lines)
//   zcat intel-corrected.log.gz | grep -c '^FLASER'        -> 910  (ODOM 14541, NEFF 910)
//   zcat orebro-corrected.log.gz | grep -c '^FLASER'       -> 237  (ODOM 255, NEFF 237)
#include "strata/formats/carmen.h"

#include <gtest/gtest.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "strata/error.h"
#include "strata/formats/relations.h"

namespace strata::formats {
namespace {

namespace fs = std::filesystem;

const fs::path kMitClf = STRATA_MIT_CSAIL_CLF;
const fs::path kMitRelations = STRATA_MIT_CSAIL_RELATIONS;
const fs::path kVariants = STRATA_CARMEN_VARIANTS_DIR;

#define SKIP_WITHOUT(path) \
  if (!fs::exists(path)) GTEST_SKIP() << "data not found: " << (path)

// A temporary file that removes itself.
class TempFile {
 public:
  explicit TempFile(const std::string& contents, const std::string& suffix = ".clf") {
    path_ = fs::temp_directory_path() / ("carmen_test_" + std::to_string(::getpid()) + "_" +
                                         std::to_string(counter_++) + suffix);
    std::ofstream(path_, std::ios::binary) << contents;
  }
  ~TempFile() {
    std::error_code ec;
    fs::remove(path_, ec);
  }
  const fs::path& path() const { return path_; }

 private:
  static inline int counter_ = 0;
  fs::path path_;
};

struct Tally {
  std::size_t odom = 0, front = 0, rear = 0, robot = 0;
  std::vector<CarmenRecord> front_records;
};

Tally readAll(CarmenReader& reader, bool keep = false) {
  Tally t;
  CarmenRecord r;
  while (reader.next(r)) {
    switch (r.kind) {
      case CarmenKind::kOdom:
        ++t.odom;
        break;
      case CarmenKind::kFrontLaser:
        ++t.front;
        if (keep) t.front_records.push_back(r);
        break;
      case CarmenKind::kRearLaser:
        ++t.rear;
        break;
      case CarmenKind::kRobotLaser1:
        ++t.robot;
        break;
    }
  }
  return t;
}

TEST(CarmenGeometry, FollowsCarmensSickConvention) {
  const double deg = M_PI / 180.0;
  const CarmenLaserConfig g180 = guessFlaserGeometry(180);
  EXPECT_DOUBLE_EQ(g180.start_angle, -M_PI / 2);
  EXPECT_DOUBLE_EQ(g180.angular_resolution, deg);
  EXPECT_DOUBLE_EQ(g180.fov, 179 * deg);  // last beam at +89 deg
  const CarmenLaserConfig g181 = guessFlaserGeometry(181);
  EXPECT_DOUBLE_EQ(g181.angular_resolution, deg);
  EXPECT_DOUBLE_EQ(g181.fov, M_PI);
  const CarmenLaserConfig g361 = guessFlaserGeometry(361);
  EXPECT_DOUBLE_EQ(g361.angular_resolution, 0.5 * deg);
  EXPECT_DOUBLE_EQ(g361.fov, M_PI);
  EXPECT_DOUBLE_EQ(guessFlaserGeometry(401).angular_resolution, 0.25 * deg);
  EXPECT_DOUBLE_EQ(guessFlaserGeometry(100).angular_resolution, M_PI / 99);
  EXPECT_DOUBLE_EQ(g181.max_range, 80.0);
}

TEST(CarmenReader, MitCsailHasAllFlaserScansAndNoOdom) {
  SKIP_WITHOUT(kMitClf);
  CarmenReader reader(kMitClf);
  EXPECT_FALSE(reader.gzipped());
  const Tally t = readAll(reader, true);
  EXPECT_EQ(t.front, 1988u);
  EXPECT_EQ(t.odom, 0u);  // this log has only FLASER lines (and 3 comment lines)
  EXPECT_EQ(t.rear + t.robot, 0u);
  EXPECT_EQ(reader.malformed(), 0u);
  EXPECT_EQ(reader.unknownTotal(), 0u);
  EXPECT_EQ(reader.linesRead(), 1991u);
  EXPECT_DOUBLE_EQ(reader.progress(), 1.0);

  const CarmenRecord& first = t.front_records.front();
  EXPECT_EQ(first.line, 4u);
  EXPECT_EQ(first.stamp, 1134864629895182000);  // IPC stamp, not the logger's 0.086295
  EXPECT_EQ(first.host, "b21");
  EXPECT_DOUBLE_EQ(first.logger_timestamp, 0.086295);
  ASSERT_EQ(first.ranges.size(), 361u);
  EXPECT_FLOAT_EQ(first.ranges[0], 1.40f);
  EXPECT_FLOAT_EQ(first.ranges[24], 81.91f);
  EXPECT_DOUBLE_EQ(first.laser_pose.x, 576.536523);
  EXPECT_DOUBLE_EQ(first.robot_pose.theta, -2.255213);
  EXPECT_FALSE(first.has_config);
  EXPECT_DOUBLE_EQ(first.config.angular_resolution, M_PI / 360);
}

TEST(CarmenReader, EveryMitCsailRelationStampIsAScanStamp) {
  SKIP_WITHOUT(kMitClf);
  SKIP_WITHOUT(kMitRelations);
  CarmenReader reader(kMitClf);
  const Tally t = readAll(reader, true);
  std::vector<Time> stamps;
  for (const auto& r : t.front_records) stamps.push_back(r.stamp);
  ASSERT_TRUE(std::is_sorted(stamps.begin(), stamps.end()));

  // The relations file read as `strata eval traj` reads it: the same stamp rule as the log's.
  const std::vector<Relation> relations = loadRelations(kMitRelations);
  std::set<Time> distinct;
  Time worst = 0;
  for (const Relation& r : relations) {
    for (const Time t : {r.t1, r.t2}) {
      distinct.insert(t);
      const auto it = std::lower_bound(stamps.begin(), stamps.end(), t);
      Time best = INT64_MAX;
      if (it != stamps.end()) best = *it - t;
      if (it != stamps.begin()) best = std::min(best, t - *std::prev(it));
      ASSERT_LE(best, 1'000'000) << "relation stamp on line " << r.line
                                 << " matches no scan to 1 ms";
      worst = std::max(worst, best);
    }
  }
  EXPECT_EQ(relations.size(), 1172u);
  EXPECT_EQ(distinct.size(), 1045u);
  // The relations round to 10 us; the match is far tighter than the 1 ms asked for.
  EXPECT_LE(worst, 5'000);
}

TEST(CarmenReader, ReadsGzipIntelCorrected) {
  const fs::path p = kVariants / "intel-corrected.log.gz";
  SKIP_WITHOUT(p);
  CarmenReader reader(p);
  EXPECT_TRUE(reader.gzipped());
  EXPECT_LT(reader.progress(), 0.5);
  const Tally t = readAll(reader, true);
  EXPECT_EQ(t.front, 910u);
  EXPECT_EQ(t.odom, 14541u);
  EXPECT_EQ(reader.malformed(), 0u);
  EXPECT_EQ(reader.unknownKinds().at("NEFF"), 910u);
  EXPECT_EQ(reader.unknownTotal(), 910u);
  EXPECT_DOUBLE_EQ(reader.progress(), 1.0);
  ASSERT_EQ(t.front_records.front().ranges.size(), 180u);
  EXPECT_EQ(t.front_records.front().stamp, 32906800000);  // "32.9068"
}

TEST(CarmenReader, ReadsGzipOrebroCorrected) {
  const fs::path p = kVariants / "orebro-corrected.log.gz";
  SKIP_WITHOUT(p);
  CarmenReader reader(p);
  EXPECT_TRUE(reader.gzipped());
  const Tally t = readAll(reader, true);
  EXPECT_EQ(t.front, 237u);
  EXPECT_EQ(t.odom, 255u);
  EXPECT_EQ(reader.malformed(), 0u);  // exponent stamps such as 3.44361e-86 are numbers
  EXPECT_EQ(reader.unknownKinds().at("NEFF"), 237u);
  ASSERT_EQ(t.front_records.front().ranges.size(), 181u);
}

TEST(CarmenReader, GzipAndPlainGiveTheSameRecords) {
  const std::string text =
      "ODOM 1 2 0.5 0.1 0.2 0 10.25 h 10.25\n"
      "FLASER 2 1.5 2.5 1 2 0.5 1 2 0.5 10.5 h 10.5\r\n"  // CRLF line ending
      "ODOM 3 4 0.5 0 0 0 11 h 11";                       // no final newline
  TempFile plain(text);
  const fs::path gz_path = plain.path().string() + ".gz";
  gzFile gz = gzopen(gz_path.c_str(), "wb");
  ASSERT_NE(gz, nullptr);
  gzwrite(gz, text.data(), static_cast<unsigned>(text.size()));
  gzclose(gz);

  for (const fs::path& p : {plain.path(), gz_path}) {
    CarmenReader reader(p);
    EXPECT_EQ(reader.gzipped(), p == gz_path);
    CarmenRecord r;
    ASSERT_TRUE(reader.next(r));
    EXPECT_EQ(r.kind, CarmenKind::kOdom);
    EXPECT_EQ(r.stamp, 10250000000);
    EXPECT_DOUBLE_EQ(r.odom.theta, 0.5);
    EXPECT_DOUBLE_EQ(r.tv, 0.1);
    EXPECT_DOUBLE_EQ(r.rv, 0.2);
    ASSERT_TRUE(reader.next(r));
    EXPECT_EQ(r.kind, CarmenKind::kFrontLaser);
    EXPECT_EQ(r.ranges, (std::vector<float>{1.5f, 2.5f}));
    EXPECT_DOUBLE_EQ(r.logger_timestamp, 10.5);
    ASSERT_TRUE(reader.next(r));
    EXPECT_EQ(r.line, 3u);
    EXPECT_DOUBLE_EQ(r.odom.x, 3.0);
    EXPECT_FALSE(reader.next(r));
    EXPECT_EQ(reader.malformed(), 0u);
  }
  fs::remove(gz_path);
}

const char* kMalformedLog =
    "# CARMEN log with bad lines\n"                     // 1
    "PARAM robot_frontlaser_offset 0.0 nohost 0\n"      // 2
    "ODOM 1 2 3 0 0 0 100.5 host 100.5\n"               // 3 good
    "ODOM 1 2 3 0 0 0 100.5\n"                          // 4 too few fields
    "FLASER 3 1.0 2.0 0 0 0 0 0 0 101.0 host 101.0\n"   // 5 count disagrees
    "FLASER 2 1.0 abc 0 0 0 0 0 0 102.0 host 102.0\n"   // 6 non-numeric
    "SYNC tag\n"                                        // 7
    "FLASER 2 1.0 2.0 0 0 0 0 0 0 103.0 host 103.0\n"   // 8 good
    "NEFF 12\n"                                         // 9 unknown kind
    "FLASER 2 1.0 2.0 0 0 0 0 0 0 10x4.0 host 104.0\n"  // 10 bad stamp
    "RLASER 1 7.0 0 0 0 0 0 0 105.0 host 105.0\n";      // 11 good

TEST(CarmenReader, MalformedLinesAreWarnedWithLineNumbersAndSkipped) {
  TempFile file(kMalformedLog);
  std::vector<std::string> warnings;
  CarmenReader::Options options;
  options.warn = [&](const std::string& w) { warnings.push_back(w); };
  CarmenReader reader(file.path(), options);

  std::vector<std::size_t> good_lines;
  CarmenRecord r;
  while (reader.next(r)) good_lines.push_back(r.line);
  EXPECT_EQ(good_lines, (std::vector<std::size_t>{3, 8, 11}));
  EXPECT_EQ(reader.malformed(), 4u);
  EXPECT_EQ(reader.unknownTotal(), 1u);
  EXPECT_EQ(reader.unknownKinds().at("NEFF"), 1u);

  const std::string f = file.path().string();
  ASSERT_EQ(warnings.size(), 4u);
  EXPECT_EQ(warnings[0], f + ":4: too few fields: ODOM needs at least 9 after the message "
                             "name, the line has 7");
  EXPECT_EQ(warnings[1], f + ":5: FLASER declares 3 ranges but the line holds 2 values "
                             "besides its poses and timestamps");
  EXPECT_EQ(warnings[2], f + ":6: field 4 of FLASER (range) 'abc' is not a number");
  EXPECT_EQ(warnings[3], f + ":10: field 11 of FLASER (timestamp) '10x4.0' is not a number");
}

// The integer fields of a ROBOTLASER1 line (laser type, remission mode): a value past int, or
// with a fraction, is an error at its field, not a cast (scripts/fuzz carmen found 2664629978 as
// a remission mode: undefined behaviour; regression input formats/fuzz/carmen/regressions).
TEST(CarmenReader, IntegerFieldsPastIntOrWithAFractionAreRefusedAtTheirField) {
  TempFile file(
      "ROBOTLASER1 0 -1 4 1 0 50 2664629978 2 1.0 1.0 0 0 0 0 0 0 0 0 0 0 0 0 7 host 7\n"
      "ROBOTLASER1 1.5 -1 4 1 0 50 0 2 1.0 1.0 0 0 0 0 0 0 0 0 0 0 0 0 8 host 8\n"
      "ROBOTLASER1 0 -1 4 1 0 50 0 2 1.0 1.0 0 0 0 0 0 0 0 0 0 0 0 0 9 host 9\n");
  std::vector<std::string> warnings;
  CarmenReader::Options options;
  options.warn = [&](const std::string& w) { warnings.push_back(w); };
  CarmenReader reader(file.path(), options);
  std::vector<std::size_t> good_lines;
  CarmenRecord r;
  while (reader.next(r)) good_lines.push_back(r.line);
  EXPECT_EQ(good_lines, (std::vector<std::size_t>{3}));
  const std::string f = file.path().string();
  ASSERT_EQ(warnings.size(), 2u);
  EXPECT_EQ(warnings[0],
            f + ":1: field 8 of ROBOTLASER1 (remission_mode) '2664629978' is not an integer");
  EXPECT_EQ(warnings[1], f + ":2: field 2 of ROBOTLASER1 (laser_type) '1.5' is not an integer");
}

TEST(CarmenReader, StrictModeThrowsInputErrorWithFileAndLine) {
  TempFile file(kMalformedLog);
  CarmenReader::Options options;
  options.strict = true;
  CarmenReader reader(file.path(), options);
  CarmenRecord r;
  ASSERT_TRUE(reader.next(r));  // line 3 is fine
  try {
    reader.next(r);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(file.path().string() + ":4: too few fields", 0), 0u)
        << e.what();
  }
}

TEST(CarmenReader, RobotLaser1CarriesItsOwnGeometry) {
  // type start fov res max_range accuracy mode | n ranges | m remissions | laser pose |
  // robot pose | tv rv forward side turn | ts host logger_ts
  TempFile file(
      "ROBOTLASER1 0 -2.0943951 4.1887902 0.0174533 30.0 0.01 1 "
      "3 1.0 2.0 30.0 3 10 20 30 "
      "1.1 2.2 0.3 1.0 2.0 0.25 0.5 -0.1 0.4 0.2 0.0 "
      "1234.5678905 host 1.0\n"
      // remission count says 2 but 3 values follow
      "ROBOTLASER1 0 -1.57 3.14 0.0174533 30.0 0.01 1 "
      "3 1.0 2.0 3.0 2 10 20 30 "
      "1.1 2.2 0.3 1.0 2.0 0.25 0.5 -0.1 0.4 0.2 0.0 1235 host 2.0\n"
      // range count says 40: the line ends before its remission count
      "ROBOTLASER1 0 -1.57 3.14 0.0174533 30.0 0.01 0 "
      "40 1.0 2.0 3.0 0 "
      "1.1 2.2 0.3 1.0 2.0 0.25 0.5 -0.1 0.4 0.2 0.0 1236 host 3.0\n");
  std::vector<std::string> warnings;
  CarmenReader::Options options;
  options.warn = [&](const std::string& w) { warnings.push_back(w); };
  CarmenReader reader(file.path(), options);
  CarmenRecord r;
  ASSERT_TRUE(reader.next(r));
  EXPECT_EQ(r.kind, CarmenKind::kRobotLaser1);
  EXPECT_TRUE(r.has_config);
  EXPECT_DOUBLE_EQ(r.config.start_angle, -2.0943951);
  EXPECT_DOUBLE_EQ(r.config.fov, 4.1887902);
  EXPECT_DOUBLE_EQ(r.config.angular_resolution, 0.0174533);
  EXPECT_DOUBLE_EQ(r.config.max_range, 30.0);
  EXPECT_EQ(r.config.remission_mode, 1);
  EXPECT_EQ(r.ranges, (std::vector<float>{1.0f, 2.0f, 30.0f}));
  EXPECT_EQ(r.remissions, (std::vector<float>{10.f, 20.f, 30.f}));
  EXPECT_DOUBLE_EQ(r.laser_pose.x, 1.1);
  EXPECT_DOUBLE_EQ(r.robot_pose.theta, 0.25);
  EXPECT_DOUBLE_EQ(r.tv, 0.5);
  EXPECT_DOUBLE_EQ(r.rv, -0.1);
  EXPECT_DOUBLE_EQ(r.turn_axis, 0.0);
  EXPECT_EQ(r.stamp, 1234567890500);  // 1234.5678905 rounds up at the ninth decimal
  EXPECT_FALSE(reader.next(r));
  ASSERT_EQ(warnings.size(), 2u);
  EXPECT_NE(warnings[0].find(":2: ROBOTLASER1 declares 3 ranges and 2 remissions"),
            std::string::npos)
      << warnings[0];
  EXPECT_NE(warnings[1].find(":3: ROBOTLASER1 declares 40 ranges"), std::string::npos)
      << warnings[1];
}

TEST(CarmenReader, MissingFileIsAnInputErrorNamingThePath) {
  const fs::path p = fs::temp_directory_path() / "no_such_dir_for_carmen" / "log.clf";
  try {
    CarmenReader reader(p);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(p.string()), std::string::npos) << e.what();
  }
  EXPECT_THROW(CarmenReader(fs::temp_directory_path()), InputError);
}

TEST(CarmenReader, TruncatedGzipEndsWithAWarningNotACrash) {
  std::string text;
  for (int i = 0; i < 2000; ++i) {
    text += "ODOM " + std::to_string(i) + " 0 0 0 0 0 " + std::to_string(i) + ".5 h 0\n";
  }
  const fs::path p = fs::temp_directory_path() / ("carmen_trunc_" + std::to_string(getpid()));
  gzFile gz = gzopen(p.c_str(), "wb");
  gzwrite(gz, text.data(), static_cast<unsigned>(text.size()));
  gzclose(gz);
  fs::resize_file(p, fs::file_size(p) / 2);

  std::vector<std::string> warnings;
  CarmenReader::Options options;
  options.warn = [&](const std::string& w) { warnings.push_back(w); };
  CarmenReader reader(p, options);
  CarmenRecord r;
  std::size_t n = 0;
  while (reader.next(r)) ++n;
  EXPECT_GT(n, 0u);
  EXPECT_LT(n, 2000u);
  // The cut line is either too short to parse or the stream error itself: both are reported.
  EXPECT_GE(warnings.size(), 1u);
  EXPECT_NE(warnings.back().find("the file ends here"), std::string::npos) << warnings.back();
  fs::remove(p);
}

// ---------------------------------------------------------------------------------------------
// CarmenWriter: its lines read back by CarmenReader, field by field.

// Bitwise equality: NaN equals NaN, -0 differs from 0.
template <typename T>
bool same(T a, T b) {
  return std::memcmp(&a, &b, sizeof(T)) == 0;
}

void expectSamePose(const Pose2d& a, const Pose2d& b, const char* what) {
  EXPECT_TRUE(same(a.x, b.x) && same(a.y, b.y) && same(a.theta, b.theta))
      << what << ": (" << a.x << ", " << a.y << ", " << a.theta << ") read back as (" << b.x << ", "
      << b.y << ", " << b.theta << ")";
}

void expectSameValues(const std::vector<float>& a, const std::vector<float>& b, const char* what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_TRUE(same(a[i], b[i])) << what << "[" << i << "]: " << a[i] << " read back as " << b[i];
  }
}

// What the reader gives back for a written record: the fields its kind carries.
void expectReadBack(const CarmenRecord& w, const CarmenRecord& r) {
  EXPECT_EQ(r.kind, w.kind);
  EXPECT_EQ(r.stamp, w.stamp);
  EXPECT_EQ(r.host, w.host);
  EXPECT_TRUE(same(r.logger_timestamp, w.logger_timestamp))
      << w.logger_timestamp << " read back as " << r.logger_timestamp;
  switch (w.kind) {
    case CarmenKind::kOdom:
      expectSamePose(w.odom, r.odom, "odom");
      EXPECT_TRUE(same(r.tv, w.tv) && same(r.rv, w.rv) && same(r.accel, w.accel));
      break;
    case CarmenKind::kFrontLaser:
    case CarmenKind::kRearLaser: {
      expectSameValues(w.ranges, r.ranges, "ranges");
      expectSamePose(w.laser_pose, r.laser_pose, "laser pose");
      expectSamePose(w.robot_pose, r.robot_pose, "robot pose");
      EXPECT_FALSE(r.has_config);
      const CarmenLaserConfig g = guessFlaserGeometry(w.ranges.size());
      EXPECT_EQ(r.config.angular_resolution, g.angular_resolution);
      EXPECT_EQ(r.config.fov, g.fov);
      break;
    }
    case CarmenKind::kRobotLaser1:
      EXPECT_TRUE(r.has_config);
      EXPECT_EQ(r.config.laser_type, w.config.laser_type);
      EXPECT_TRUE(same(r.config.start_angle, w.config.start_angle));
      EXPECT_TRUE(same(r.config.fov, w.config.fov));
      EXPECT_TRUE(same(r.config.angular_resolution, w.config.angular_resolution));
      EXPECT_TRUE(same(r.config.max_range, w.config.max_range));
      EXPECT_TRUE(same(r.config.accuracy, w.config.accuracy));
      EXPECT_EQ(r.config.remission_mode, w.config.remission_mode);
      expectSameValues(w.ranges, r.ranges, "ranges");
      expectSameValues(w.remissions, r.remissions, "remissions");
      expectSamePose(w.laser_pose, r.laser_pose, "laser pose");
      expectSamePose(w.robot_pose, r.robot_pose, "robot pose");
      EXPECT_TRUE(same(r.tv, w.tv) && same(r.rv, w.rv));
      EXPECT_TRUE(same(r.forward_safety, w.forward_safety));
      EXPECT_TRUE(same(r.side_safety, w.side_safety));
      EXPECT_TRUE(same(r.turn_axis, w.turn_axis));
      break;
  }
}

CarmenRecord odomRecord(Time stamp, double x, double y, double theta) {
  CarmenRecord r;
  r.kind = CarmenKind::kOdom;
  r.stamp = stamp;
  r.host = "b21";
  r.logger_timestamp = toSeconds(stamp);
  r.odom = {x, y, theta};
  return r;
}

// Records of every kind with the values a text format gets wrong: stamps to the nanosecond
// (the extremes of int64 ns included), thirds, tiny and huge magnitudes, -0, infinities, NaN,
// a 0.25-degree scan of random float ranges.
std::vector<CarmenRecord> awkwardRecords() {
  std::vector<CarmenRecord> out;
  CarmenRecord odom = odomRecord(1134864629895182001, 1.0 / 3.0, -2.5e-7, M_PI);
  odom.tv = 0.1;
  odom.rv = -1e300;
  odom.accel = -0.0;
  odom.logger_timestamp = 4.4e-38;
  out.push_back(odom);

  CarmenRecord front;
  front.kind = CarmenKind::kFrontLaser;
  front.stamp = 1134864629981243999;
  front.host = "nohost";
  front.logger_timestamp = 0.086295;
  const float inf = std::numeric_limits<float>::infinity();
  // 0x1.5c87fap-84 (7.038531e-26) is the float whose shortest text, read as a double,
  // rounds to the next float.
  front.ranges = {1.40f,  81.91f,  0.0f,    inf,        -inf,        std::nanf(""),
                  1e-30f, FLT_MAX, FLT_MIN, 3.0000002f, 1.0f / 3.0f, -0x1.5c87fap-84f};
  front.laser_pose = {576.536523, -1e-9, -2.255213};
  front.robot_pose = {576.4, 0.0, -0.0};
  out.push_back(front);

  CarmenRecord rear = front;
  rear.kind = CarmenKind::kRearLaser;
  rear.ranges.clear();  // no beams at all
  rear.stamp = -1;      // before 1970 by 1 ns
  out.push_back(rear);

  CarmenRecord robot;
  robot.kind = CarmenKind::kRobotLaser1;
  robot.stamp = std::numeric_limits<Time>::max();
  robot.host = "sim-robot_1";
  robot.logger_timestamp = 1e22;
  robot.config.laser_type = 4;
  robot.config.start_angle = -2.0943951023931953;
  robot.config.angular_resolution = M_PI / 720.0;
  robot.config.fov = 960 * robot.config.angular_resolution;
  robot.config.max_range = 30.0;
  robot.config.accuracy = 0.01;
  robot.config.remission_mode = 1;
  std::mt19937 rng(12);
  std::uniform_real_distribution<float> range(0.0f, 30.0f);
  for (int i = 0; i < 961; ++i) robot.ranges.push_back(range(rng));
  robot.remissions = {0.0f, 0.5f, 1e6f};
  robot.laser_pose = {1.1, 2.2, 0.3};
  robot.robot_pose = {1.0, 2.0, 0.25};
  robot.tv = 0.5;
  robot.rv = -0.1;
  robot.forward_safety = 0.4;
  robot.side_safety = 0.2;
  robot.turn_axis = 1e6;
  out.push_back(robot);

  out.push_back(odomRecord(std::numeric_limits<Time>::min(), -1e-320, 5e-324, -M_PI));
  return out;
}

TEST(CarmenWriter, EveryKindReadsBackFieldByField) {
  const fs::path p = fs::temp_directory_path() / ("carmen_roundtrip_" + std::to_string(getpid()));
  const std::vector<CarmenRecord> records = awkwardRecords();
  std::vector<std::size_t> lines;
  {
    CarmenWriter w(p);
    w.comment("CARMEN log written by a test\n\nof every kind");  // three comment lines
    for (const CarmenKind k : {CarmenKind::kOdom, CarmenKind::kFrontLaser, CarmenKind::kRearLaser,
                               CarmenKind::kRobotLaser1}) {
      w.comment(carmenLayout(k));
    }
    EXPECT_EQ(w.linesWritten(), 7u);
    for (const CarmenRecord& r : records) {
      w.write(r);
      lines.push_back(w.linesWritten());
    }
    w.close();
  }
  CarmenReader::Options strict;
  strict.strict = true;
  CarmenReader reader(p, strict);
  CarmenRecord r;
  for (std::size_t i = 0; i < records.size(); ++i) {
    SCOPED_TRACE("record " + std::to_string(i) + " (" + carmenKindName(records[i].kind) + ")");
    ASSERT_TRUE(reader.next(r));
    EXPECT_EQ(r.line, lines[i]);
    expectReadBack(records[i], r);
  }
  EXPECT_FALSE(reader.next(r));
  EXPECT_EQ(reader.linesRead(), lines.back());
  EXPECT_EQ(reader.malformed(), 0u);
  EXPECT_EQ(reader.unknownTotal(), 0u);
  fs::remove(p);
}

TEST(CarmenWriter, WritesTheLinesOfEachKind) {
  CarmenRecord odom = odomRecord(10'250'000'000, 1.0, 2.0, 0.5);
  odom.tv = 0.1;
  odom.rv = 0.2;
  odom.host = "h";
  EXPECT_EQ(formatCarmenLine(odom), "ODOM 1 2 0.5 0.1 0.2 0 10.250000000 h 10.25");

  CarmenRecord front;
  front.kind = CarmenKind::kFrontLaser;
  front.ranges = {1.5f, 2.5f};
  front.laser_pose = {1.0, 2.0, 0.5};
  front.robot_pose = {1.0, 2.0, 0.5};
  front.stamp = 10'500'000'000;
  front.host = "h";
  front.logger_timestamp = 10.5;
  EXPECT_EQ(formatCarmenLine(front), "FLASER 2 1.5 2.5 1 2 0.5 1 2 0.5 10.500000000 h 10.5");
  front.kind = CarmenKind::kRearLaser;
  EXPECT_EQ(formatCarmenLine(front), "RLASER 2 1.5 2.5 1 2 0.5 1 2 0.5 10.500000000 h 10.5");

  CarmenRecord robot;
  robot.kind = CarmenKind::kRobotLaser1;
  robot.config = {0, -1.5, 3.0, 1.5, 30.0, 0.01, 1};
  robot.ranges = {1.0f, 2.0f, 30.0f};
  robot.remissions = {10.0f};
  robot.laser_pose = {1.1, 2.2, 0.3};
  robot.robot_pose = {1.0, 2.0, 0.25};
  robot.tv = 0.5;
  robot.rv = -0.1;
  robot.forward_safety = 0.4;
  robot.stamp = 1234'567'890'500;
  robot.host = "h";
  robot.logger_timestamp = 1.0;
  EXPECT_EQ(
      formatCarmenLine(robot),
      "ROBOTLASER1 0 -1.5 3 1.5 30 0.01 1 3 1 2 30 1 10 1.1 2.2 0.3 1 2 0.25 0.5 -0.1 0.4 0 0 "
      "1234.567890500 h 1");
}

TEST(CarmenWriter, RefusesRecordsItsReaderWouldNotReadBack) {
  CarmenRecord r = odomRecord(1, 0.0, 0.0, 0.0);
  r.host = "";
  EXPECT_THROW(formatCarmenLine(r), InputError);
  r.host = "two words";
  try {
    formatCarmenLine(r);
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'two words' is not one word"), std::string::npos)
        << e.what();
  }
  r.host = "tab\there";
  EXPECT_THROW(formatCarmenLine(r), InputError);
  CarmenRecord robot = awkwardRecords()[3];
  robot.config.angular_resolution = std::nan("");
  EXPECT_THROW(formatCarmenLine(robot), InputError);
  robot.config.angular_resolution = 0.01;
  robot.config.start_angle = -std::numeric_limits<double>::infinity();
  EXPECT_THROW(formatCarmenLine(robot), InputError);

  // Nothing reaches the file for a refused record.
  const fs::path p = fs::temp_directory_path() / ("carmen_refused_" + std::to_string(getpid()));
  {
    CarmenWriter w(p);
    EXPECT_THROW(w.write(robot), InputError);
    EXPECT_EQ(w.linesWritten(), 0u);
    w.close();
  }
  EXPECT_EQ(fs::file_size(p), 0u);
  fs::remove(p);

  const fs::path missing = fs::temp_directory_path() / "no_such_dir_for_carmen" / "out.clf";
  try {
    CarmenWriter w(missing);
    ADD_FAILURE() << "expected RuntimeError";
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find(missing.string()), std::string::npos) << e.what();
  }
}

// A written log cut in the middle of its last line, and one with a garbage line: the reader
// names the file and the line.
TEST(CarmenWriter, CutOrGarbledLogsAreErrorsNamingFileAndLine) {
  const fs::path p = fs::temp_directory_path() / ("carmen_cut_" + std::to_string(getpid()));
  const std::vector<CarmenRecord> records = awkwardRecords();
  {
    CarmenWriter w(p);
    w.comment("cut below");
    for (const CarmenRecord& r : records) w.write(r);
    w.close();
  }
  // Keep "ODOM -1e-320 5e-324" of the last line, without its newline.
  std::string text;
  {
    std::ifstream in(p, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    text = s.str();
  }
  const std::size_t last = text.rfind("ODOM ");
  ASSERT_NE(last, std::string::npos);
  const std::size_t cut = text.find(' ', text.find(' ', last + 5) + 1);
  fs::resize_file(p, cut);
  {
    CarmenReader::Options strict;
    strict.strict = true;
    CarmenReader reader(p, strict);
    CarmenRecord r;
    for (std::size_t i = 0; i + 1 < records.size(); ++i) ASSERT_TRUE(reader.next(r));
    try {
      reader.next(r);
      ADD_FAILURE() << "expected InputError";
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()), p.string() +
                                           ":6: too few fields: ODOM needs at least 9 after the "
                                           "message name, the line has 2");
    }
  }
  // Garbage where a number belongs: warned (not strict), skipped, the rest still read.
  {
    std::ofstream out(p, std::ios::binary | std::ios::app);
    out << "\nODOM \xff\xfe 0 0 0 0 0 1.0 h 1.0\n" << formatCarmenLine(records[0]) << "\n";
  }
  std::vector<std::string> warnings;
  CarmenReader::Options options;
  options.warn = [&](const std::string& w) { warnings.push_back(w); };
  CarmenReader reader(p, options);
  CarmenRecord r;
  std::size_t n = 0;
  while (reader.next(r)) ++n;
  EXPECT_EQ(n, records.size());  // all but the cut one, and the one after the garbage
  ASSERT_EQ(warnings.size(), 2u);
  EXPECT_EQ(warnings[0], p.string() +
                             ":6: too few fields: ODOM needs at least 9 after the message name, "
                             "the line has 2");
  EXPECT_EQ(warnings[1], p.string() + ":7: field 2 of ODOM (pose) '\xff\xfe' is not a number");
  expectReadBack(records[0], r);
  fs::remove(p);
}

}  // namespace
}  // namespace strata::formats
