// io.cloud_writer: files written through PCL read back through PCL (pcl::io::loadPCDFile,
// loadPLYFile) with the same floats and sensor origin, in both formats and both encodings;
// `every`; names; no temporaries left; unusable folders fail at configure naming the folder.
#include "cloud_writer.h"

#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/pcl_config.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "cloud_test_util.h"
#include "strata/testing.h"

namespace strata::cloud {
namespace {

namespace fs = std::filesystem;
using strata::testing::StageRunner;
using testing::makeCloud;
using testing::TestDir;

StageRunner runWriter(nlohmann::json params, const fs::path& out_dir) {
  StageRunner::Options options;
  options.out_dir = out_dir;
  return StageRunner::of<CloudWriterStage>(std::move(params), std::move(options));
}

std::unique_ptr<StageRunner> makeWriter(nlohmann::json params, const fs::path& out_dir) {
  return std::make_unique<StageRunner>(runWriter(std::move(params), out_dir));
}

void feed(StageRunner& w, const std::vector<std::shared_ptr<msg::PointCloud>>& clouds) {
  for (const auto& c : clouds) w.push(CloudWriterStage::kCloud, c);
  w.finish();
}

// Random floats of every magnitude a cloud holds (none with a short decimal form).
std::shared_ptr<msg::PointCloud> randomCloud(std::size_t n, unsigned seed) {
  return makeCloud(testing::uniformCube(n, Eigen::Vector3f(3.3f, -1.7f, 0.45f), 2.5f, seed));
}

std::vector<std::string> entries(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

bool bitwiseEqual(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void expectSamePoints(const pcl::PointCloud<pcl::PointXYZ>& read, const msg::PointCloud& want) {
  ASSERT_EQ(read.size(), want.points.size());
  for (std::size_t i = 0; i < read.size(); ++i) {
    const pcl::PointXYZ& p = read[i];
    const Eigen::Vector3f& q = want.points[i];
    ASSERT_TRUE(bitwiseEqual(p.x, q.x()) && bitwiseEqual(p.y, q.y()) && bitwiseEqual(p.z, q.z()))
        << "point " << i << ": read " << p << ", wrote " << q.transpose();
  }
}

void expectSameOrigin(const pcl::PointCloud<pcl::PointXYZ>& read, const msg::PointCloud& want) {
  EXPECT_EQ(read.sensor_origin_.head<3>(), want.sensor_origin) << read.sensor_origin_.transpose();
}

// view_px, view_py, view_pz of the camera element of a PLY file written by PCL (ASCII or binary
// little endian, fixed-size properties); empty if there is none.
std::vector<float> plyCameraViewpoint(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string end = "end_header\n";
  const auto header_end = text.find(end);
  if (header_end == std::string::npos) return {};
  struct Element {
    std::string name;
    std::size_t count = 0;
    std::vector<std::pair<std::string, std::string>> properties;  // type, name
  };
  std::vector<Element> elements;
  bool binary = false;
  std::istringstream header(text.substr(0, header_end));
  for (std::string line; std::getline(header, line);) {
    std::istringstream words(line);
    std::string key;
    words >> key;
    if (key == "format") {
      std::string f;
      words >> f;
      binary = f == "binary_little_endian";
    } else if (key == "element") {
      Element e;
      words >> e.name >> e.count;
      elements.push_back(e);
    } else if (key == "property" && !elements.empty()) {
      std::string type, name;
      words >> type >> name;
      elements.back().properties.emplace_back(type, name);
    }
  }
  const auto size = [](const std::string& t) -> std::size_t {
    if (t == "float32" || t == "float" || t == "int32" || t == "int" || t == "uint32") return 4;
    if (t == "float64" || t == "double") return 8;
    if (t == "int16" || t == "uint16") return 2;
    return 1;
  };
  std::size_t offset = header_end + end.size();
  std::istringstream ascii(text.substr(offset));
  for (const Element& e : elements) {
    std::size_t row = 0;
    for (const auto& p : e.properties) row += size(p.first);
    if (e.name != "camera") {
      if (binary) {
        offset += row * e.count;
      } else {
        for (std::size_t i = 0; i < e.count; ++i) {
          std::string skipped;
          std::getline(ascii, skipped);
        }
      }
      continue;
    }
    std::vector<float> view;
    for (std::size_t i = 0; i < 3; ++i) {
      float v = 0.f;
      if (binary) {
        std::memcpy(&v, text.data() + offset + 4 * i, 4);
      } else {
        ascii >> v;
      }
      view.push_back(v);
    }
    if (e.properties.size() < 3 || e.properties[0].second != "view_px") return {};
    return view;
  }
  return {};
}

TEST(CloudWriter, BinaryPcdReadsBackBitwiseWithItsSensorOrigin) {
  TestDir dir;
  const auto cloud = randomCloud(1000, 1);
  auto w = makeWriter({{"path", "clouds"}}, dir.path());  // defaults: pcd, binary, every 1
  feed(*w, {cloud});
  EXPECT_EQ(w->as<CloudWriterStage>().folder(), dir.path() / "clouds");
  EXPECT_EQ(entries(dir.path() / "clouds"), std::vector<std::string>{"000000.pcd"});
  pcl::PointCloud<pcl::PointXYZ> read;
  ASSERT_EQ(pcl::io::loadPCDFile((dir.path() / "clouds/000000.pcd").string(), read), 0);
  expectSamePoints(read, *cloud);
  expectSameOrigin(read, *cloud);
  EXPECT_EQ(read.width, 1000u);
  EXPECT_EQ(read.height, 1u);
  // Binary it is: the header says so, and 1000 points of 3 floats follow it.
  std::ifstream in(dir.path() / "clouds/000000.pcd", std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto data = text.find("DATA binary\n");
  ASSERT_NE(data, std::string::npos);
  EXPECT_EQ(text.size() - (data + 12), 1000u * 12u);
  EXPECT_EQ(w->counter("clouds_written"), 1);
  EXPECT_EQ(w->counter("points_written"), 1000);
}

TEST(CloudWriter, AsciiPcdReadsBackTheSameFloats) {
  TestDir dir;
  const auto cloud = randomCloud(500, 2);
  auto w = makeWriter({{"path", dir.path().string()}, {"binary", false}}, "/nonexistent");
  feed(*w, {cloud});
  const fs::path file = dir.path() / "000000.pcd";
  std::ifstream in(file);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("DATA ascii\n"), std::string::npos);
  pcl::PointCloud<pcl::PointXYZ> read;
  ASSERT_EQ(pcl::io::loadPCDFile(file.string(), read), 0);
  expectSamePoints(read, *cloud);
  expectSameOrigin(read, *cloud);
}

TEST(CloudWriter, PlyReadsBackTheSamePoints) {
  for (bool binary : {true, false}) {
    SCOPED_TRACE(binary ? "binary" : "ascii");
    TestDir dir;
    const auto cloud = randomCloud(700, 3);
    auto w = makeWriter({{"path", "ply"}, {"format", "ply"}, {"binary", binary}}, dir.path());
    feed(*w, {cloud});
    EXPECT_EQ(entries(dir.path() / "ply"), std::vector<std::string>{"000000.ply"});
    const fs::path file = dir.path() / "ply/000000.ply";
    std::ifstream in(file, std::ios::binary);
    std::string head(200, '\0');
    in.read(&head[0], static_cast<std::streamsize>(head.size()));
    EXPECT_NE(head.find(binary ? "format binary_little_endian" : "format ascii"), std::string::npos)
        << head;
    pcl::PointCloud<pcl::PointXYZ> read;
    ASSERT_EQ(pcl::io::loadPLYFile(file.string(), read), 0);
    expectSamePoints(read, *cloud);
    // The sensor origin is the camera element's view point. PCL's PLY reader before 1.14 parses
    // it and then returns (0, 0, 0) (PCL issue #5761), so read it from the file here.
    const std::vector<float> view = plyCameraViewpoint(file);
    ASSERT_EQ(view.size(), 3u);
    EXPECT_EQ(Eigen::Vector3f(view[0], view[1], view[2]), cloud->sensor_origin);
#if PCL_MAJOR_VERSION > 1 || PCL_MINOR_VERSION >= 14
    expectSameOrigin(read, *cloud);
#endif
  }
}

TEST(CloudWriter, EveryNthCloudIsWrittenUnderConsecutiveNames) {
  TestDir dir;
  std::vector<std::shared_ptr<msg::PointCloud>> clouds;
  for (unsigned i = 0; i < 6; ++i) clouds.push_back(randomCloud(10 + i, 10 + i));
  auto w = makeWriter({{"path", "every2"}, {"every", 2}}, dir.path());
  feed(*w, clouds);
  // Clouds 0, 2 and 4 (10, 12 and 14 points) as 000000..000002; nothing else in the folder.
  EXPECT_EQ(entries(dir.path() / "every2"),
            (std::vector<std::string>{"000000.pcd", "000001.pcd", "000002.pcd"}));
  for (int i = 0; i < 3; ++i) {
    pcl::PointCloud<pcl::PointXYZ> read;
    ASSERT_EQ(pcl::io::loadPCDFile(
                  (dir.path() / "every2" / cloudFileName(i, CloudFormat::kPcd)).string(), read),
              0);
    expectSamePoints(read, *clouds[2 * i]);
  }
  EXPECT_EQ(w->counter("clouds_written"), 3);
  EXPECT_EQ(w->counter("points_written"), 10 + 12 + 14);
  EXPECT_NE(w->log().find("wrote 3 of 6 clouds"), std::string::npos) << w->log();

  auto all = makeWriter({{"path", "every1"}}, dir.path());
  feed(*all, clouds);
  EXPECT_EQ(entries(dir.path() / "every1").size(), 6u);
}

TEST(CloudWriter, FileNamesAreTheWrittenIndexOnSixDigits) {
  EXPECT_EQ(cloudFileName(0, CloudFormat::kPcd), "000000.pcd");
  EXPECT_EQ(cloudFileName(42, CloudFormat::kPly), "000042.ply");
  EXPECT_EQ(cloudFileName(1234567, CloudFormat::kPcd), "1234567.pcd");
}

TEST(CloudWriter, EmptyAndNonFiniteCloudsAreWrittenToo) {
  TestDir dir;
  const auto empty = makeCloud({});
  const auto with_nan =
      makeCloud({{1.f, 2.f, 3.f}, {std::numeric_limits<float>::quiet_NaN(), 0.f, 0.f}});
  auto w = makeWriter({{"path", "x"}}, dir.path());
  feed(*w, {empty, with_nan});
  EXPECT_EQ(entries(dir.path() / "x"), (std::vector<std::string>{"000000.pcd", "000001.pcd"}));
  pcl::PointCloud<pcl::PointXYZ> read;
  pcl::io::loadPCDFile((dir.path() / "x/000000.pcd").string(), read);
  EXPECT_EQ(read.size(), 0u);
  ASSERT_EQ(pcl::io::loadPCDFile((dir.path() / "x/000001.pcd").string(), read), 0);
  ASSERT_EQ(read.size(), 2u);
  EXPECT_FALSE(read.is_dense);
  EXPECT_EQ(read[0].x, 1.f);
  EXPECT_TRUE(std::isnan(read[1].x));
}

TEST(CloudWriter, UnusableFolderIsAnInputErrorNamingIt) {
  TestDir dir;
  { std::ofstream(dir.path() / "a_file") << "x"; }
  for (const std::string path : {"a_file", "a_file/sub"}) {
    try {
      runWriter({{"path", path}}, dir.path());
      ADD_FAILURE() << "no error for " << path;
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("'path'"), std::string::npos) << what;
      EXPECT_NE(what.find((dir.path() / path).string()), std::string::npos) << what;
    }
  }
}

TEST(CloudWriter, ConfigureCreatesTheFolderAndWarnsAboutOldFiles) {
  TestDir dir;
  auto first = makeWriter({{"path", "deep/er/clouds"}}, dir.path());
  EXPECT_TRUE(fs::is_directory(dir.path() / "deep/er/clouds"));
  EXPECT_TRUE(entries(dir.path() / "deep/er/clouds").empty()) << "no probe left behind";
  feed(*first, {randomCloud(5, 1), randomCloud(5, 2)});
  auto second = makeWriter({{"path", "deep/er/clouds"}}, dir.path());
  EXPECT_NE(second->log().find("already holds 2 .pcd files"), std::string::npos) << second->log();
}

TEST(CloudWriter, WriteFailureIsARuntimeErrorNamingTheFile) {
  TestDir dir;
  std::ofstream(dir.path() / "plain") << "x";
  const fs::path target = dir.path() / "plain" / "000000.pcd";  // its folder is a file
  try {
    writeCloudFile(*randomCloud(3, 1), target, {});
    ADD_FAILURE() << "no error";
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find(target.string()), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(target));
  // The rename fails (the target is a folder): the error names it and no temporary is left.
  const fs::path folder = dir.path() / "000001.pcd";
  fs::create_directories(folder / "inner");
  try {
    writeCloudFile(*randomCloud(3, 1), folder, {});
    ADD_FAILURE() << "no error";
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find(folder.string()), std::string::npos) << e.what();
  }
  EXPECT_EQ(entries(dir.path()), (std::vector<std::string>{"000001.pcd", "plain"}));
  EXPECT_EQ(entries(folder), std::vector<std::string>{"inner"});
}

}  // namespace
}  // namespace strata::cloud
