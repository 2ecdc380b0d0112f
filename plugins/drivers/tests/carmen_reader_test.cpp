// Tests of CarmenReader on the real logs in ../shared/data and on small hand-made files.
// The expected counts were taken independently of this code, with
//   grep -c '^FLASER' mit-csail.clf                         -> 1988 (and 0 ODOM lines)
//   zcat intel-corrected.log.gz | grep -c '^FLASER'        -> 910  (ODOM 14541, NEFF 910)
//   zcat orebro-corrected.log.gz | grep -c '^FLASER'       -> 237  (ODOM 255, NEFF 237)
#include "carmen_reader.h"

#include <gtest/gtest.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "strata/error.h"
#include "strata/formats/relations.h"

namespace strata::drivers {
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
  const std::vector<formats::Relation> relations = formats::loadRelations(kMitRelations);
  std::set<Time> distinct;
  Time worst = 0;
  for (const formats::Relation& r : relations) {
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

}  // namespace
}  // namespace strata::drivers
