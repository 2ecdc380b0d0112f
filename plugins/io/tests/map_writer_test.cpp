// io.map_writer: writes a map and reads it back the way map_server does (YAML through yaml-cpp,
// the P5 header, row 0 of the image = the top of the map), and the PNG render's colours.
#include "map_writer.h"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "strata/testing.h"
#include "test_dir.h"

namespace strata::io {
namespace {

namespace fs = std::filesystem;
using strata::testing::StageRunner;
using testing::slurp;
using testing::TestDir;

constexpr float kU = msg::OccupancyGrid2D::kUnknown;

// A 4 x 3 map, 0.1 m cells, lower-left corner at (-1.0, 2.0). Grid row 0 is the lowest y.
std::shared_ptr<msg::OccupancyGrid2D> makeMap() {
  auto m = std::make_shared<msg::OccupancyGrid2D>();
  m->header.frame_id = "map";
  m->resolution = 0.1;
  m->origin = {-1.0, 2.0, 0.0};
  m->width = 4;
  m->height = 3;
  m->probability = {
      0.2f, 0.9f, 0.5f,  0.1f,  // row 0 (y in [2.0, 2.1)): (1, 0) occupied
      0.3f, 0.6f, 0.7f,  kU,    // row 1: (3, 1) never observed
      0.0f, 0.4f, 0.05f, 1.f,   // row 2 (top): (2, 2) free
  };
  return m;
}

// A writer on `params`, its laser input wired when asked, output under `out_dir`.
StageRunner makeRunner(nlohmann::json params, bool laser = false, fs::path out_dir = {},
                       bool partial = false) {
  StageRunner::Options options;
  if (!laser) options.unconnected.insert(MapWriter::kLaser.name);
  options.out_dir = std::move(out_dir);
  options.partial = partial;
  return StageRunner::of<MapWriter>(std::move(params), std::move(options));
}

// A PGM as map_server's loader sees it: P5 header (whitespace and '#' comments between
// tokens), then width * height bytes, row 0 at the top.
struct Pgm {
  int width = 0, height = 0, maxval = 0;
  std::vector<unsigned char> pixels;
  unsigned char at(int x, int y) const { return pixels[static_cast<std::size_t>(y) * width + x]; }
};

Pgm readPgm(const fs::path& path) {
  const std::string bytes = slurp(path);
  std::size_t pos = 0;
  auto token = [&]() {
    while (pos < bytes.size()) {
      if (bytes[pos] == '#') {
        while (pos < bytes.size() && bytes[pos] != '\n') ++pos;
      } else if (std::isspace(static_cast<unsigned char>(bytes[pos]))) {
        ++pos;
      } else {
        break;
      }
    }
    const std::size_t start = pos;
    while (pos < bytes.size() && !std::isspace(static_cast<unsigned char>(bytes[pos]))) ++pos;
    return bytes.substr(start, pos - start);
  };
  Pgm pgm;
  EXPECT_EQ(token(), "P5");
  pgm.width = std::stoi(token());
  pgm.height = std::stoi(token());
  pgm.maxval = std::stoi(token());
  ++pos;  // the single whitespace after maxval
  pgm.pixels.assign(bytes.begin() + static_cast<std::ptrdiff_t>(pos), bytes.end());
  return pgm;
}

// map_server's trinary interpretation of a pixel (negate 0): 100 occupied, 0 free, -1 unknown.
int mapServerValue(unsigned char v, double occupied_thresh, double free_thresh) {
  const double p = (255.0 - v) / 255.0;
  if (p > occupied_thresh) return 100;
  if (p < free_thresh) return 0;
  return -1;
}

TEST(MapWriterSchema, PathRequiredAndMapServerDefaults) {
  std::ifstream in(STRATA_MAP_WRITER_SCHEMA);
  const nlohmann::json schema = nlohmann::json::parse(in);
  EXPECT_EQ(schema["additionalProperties"], false);
  EXPECT_EQ(schema["required"], nlohmann::json::array({"path"}));
  EXPECT_DOUBLE_EQ(schema["properties"]["occupied_thresh"]["default"].get<double>(), 0.65);
  EXPECT_DOUBLE_EQ(schema["properties"]["free_thresh"]["default"].get<double>(), 0.196);
}

TEST(MapWriter, WritesAMapThatMapServerReadsBack) {
  TestDir dir;
  auto runner = makeRunner({{"path", "maps/run1"}}, false, dir.path());
  auto older = makeMap();
  older->probability.assign(12, 0.9f);
  runner.push(MapWriter::kMap, older);
  runner.push(MapWriter::kMap, makeMap());  // the last map received is the one written
  runner.finish();
  EXPECT_EQ(runner.counter("maps_written"), 1);
  const fs::path maps = dir.path() / "maps";
  EXPECT_EQ(TestDir::entries(maps), 3u);  // pgm, yaml, png; no temporaries

  const YAML::Node yaml = YAML::LoadFile((maps / "run1.yaml").string());
  EXPECT_EQ(yaml["image"].as<std::string>(), "run1.pgm");
  EXPECT_EQ(yaml["mode"].as<std::string>(), "trinary");
  EXPECT_DOUBLE_EQ(yaml["resolution"].as<double>(), 0.1);
  ASSERT_EQ(yaml["origin"].size(), 3u);
  EXPECT_DOUBLE_EQ(yaml["origin"][0].as<double>(), -1.0);
  EXPECT_DOUBLE_EQ(yaml["origin"][1].as<double>(), 2.0);
  EXPECT_DOUBLE_EQ(yaml["origin"][2].as<double>(), 0.0);
  EXPECT_EQ(yaml["negate"].as<int>(), 0);
  const double occ = yaml["occupied_thresh"].as<double>(), fr = yaml["free_thresh"].as<double>();
  EXPECT_DOUBLE_EQ(occ, 0.65);
  EXPECT_DOUBLE_EQ(fr, 0.196);
  EXPECT_EQ(slurp(maps / "run1.yaml").find("partial"), std::string::npos);

  const Pgm pgm = readPgm(maps / yaml["image"].as<std::string>());
  EXPECT_EQ(pgm.width, 4);
  EXPECT_EQ(pgm.height, 3);
  EXPECT_EQ(pgm.maxval, 255);
  ASSERT_EQ(pgm.pixels.size(), 12u);
  // Grid cell (col, row) is image pixel (col, height - 1 - row).
  EXPECT_EQ(pgm.at(1, 2), 0);    // grid (1, 0), P = 0.9: occupied, in the bottom image row
  EXPECT_EQ(pgm.at(2, 0), 254);  // grid (2, 2), P = 0.05: free, in the top image row
  EXPECT_EQ(pgm.at(3, 1), 205);  // grid (3, 1): never observed
  EXPECT_EQ(pgm.at(2, 2), 205);  // P = 0.5: between the thresholds
  EXPECT_EQ(pgm.at(1, 1), 205);  // P = 0.6 < 0.65

  // map_server: cell (i, j) of its grid (row 0 = lowest y) is pixel (i, height - 1 - j); every
  // cell must come back with the class the writer meant.
  const auto original = makeMap();
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i < 4; ++i) {
      const float p = original->at(i, j);
      const int expected = p < 0 ? -1 : p > 0.65 ? 100 : p < 0.196 ? 0 : -1;
      EXPECT_EQ(mapServerValue(pgm.at(i, 2 - j), occ, fr), expected) << i << "," << j;
    }
  }
  // The world point of the occupied cell's centre lands on it through the YAML's origin.
  const double wx = -1.0 + 1.5 * 0.1, wy = 2.0 + 0.5 * 0.1;
  const int ci = static_cast<int>(
      std::floor((wx - yaml["origin"][0].as<double>()) / yaml["resolution"].as<double>()));
  const int cj = static_cast<int>(
      std::floor((wy - yaml["origin"][1].as<double>()) / yaml["resolution"].as<double>()));
  EXPECT_EQ(mapServerValue(pgm.at(ci, pgm.height - 1 - cj), occ, fr), 100);
}

TEST(MapWriter, PngUsesThePapersColoursAndMarksStereoOnlyObstaclesGreen) {
  TestDir dir;
  auto runner = makeRunner({{"path", (dir.path() / "fused").string()}}, true);
  runner.push(MapWriter::kMap, makeMap());
  // The laser map sees only the obstacle at grid (1, 0); it has another origin and size.
  auto laser = std::make_shared<msg::OccupancyGrid2D>();
  laser->resolution = 0.1;
  laser->origin = {-1.1, 1.9, 0.0};
  laser->width = 3;
  laser->height = 2;
  laser->probability = {0.1f, 0.1f, 0.1f, 0.1f, 0.1f, 0.9f};  // (2, 1) = world (-0.85, 2.05)
  runner.push(MapWriter::kLaser, laser);
  runner.finish();
  const cv::Mat png = cv::imread((dir.path() / "fused.png").string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(png.empty());
  EXPECT_EQ(png.cols, 4);
  EXPECT_EQ(png.rows, 3);
  auto px = [&](int col, int row) { return png.at<cv::Vec3b>(2 - row, col); };  // grid coords
  EXPECT_EQ(px(1, 0), cv::Vec3b(255, 255, 255));  // obstacle the laser saw too: white
  EXPECT_EQ(px(1, 1), cv::Vec3b(0, 255, 0));      // P = 0.6, not in the laser map: green
  EXPECT_EQ(px(3, 2), cv::Vec3b(0, 255, 0));      // outside the laser map: green
  EXPECT_EQ(px(0, 0), cv::Vec3b(40, 40, 40));     // free: dark
  EXPECT_EQ(px(2, 0), cv::Vec3b(40, 40, 40));     // P = 0.5 is no obstacle
  EXPECT_EQ(px(3, 1), cv::Vec3b(128, 128, 128));  // unknown: grey
}

TEST(MapWriter, PngWithoutLaserHasNoGreen) {
  const std::string bytes = MapWriter::renderPng(*makeMap(), nullptr);
  const cv::Mat png = cv::imdecode(
      cv::Mat(1, static_cast<int>(bytes.size()), CV_8U, (void*)bytes.data()), cv::IMREAD_COLOR);
  ASSERT_EQ(png.rows, 3);
  EXPECT_EQ(png.at<cv::Vec3b>(1, 1), cv::Vec3b(255, 255, 255));  // grid (1, 1), P = 0.6
  EXPECT_EQ(png.at<cv::Vec3b>(0, 3), cv::Vec3b(255, 255, 255));  // grid (3, 2), P = 1
}

TEST(MapWriter, PartialRunIsMarkedInTheYaml) {
  TestDir dir;
  auto runner =
      makeRunner({{"path", (dir.path() / "m").string()}, {"png", false}}, false, {}, true);
  runner.push(MapWriter::kMap, makeMap());
  runner.finish();
  const std::string text = slurp(dir.path() / "m.yaml");
  EXPECT_EQ(text.rfind("# partial: the run ended early\n", 0), 0u) << text;
  EXPECT_EQ(YAML::Load(text)["image"].as<std::string>(), "m.pgm");
  EXPECT_FALSE(fs::exists(dir.path() / "m.png"));
  EXPECT_NE(runner.log().find("partial"), std::string::npos);
}

TEST(MapWriter, NoMapWritesNothing) {
  TestDir dir;
  auto runner = makeRunner({{"path", (dir.path() / "m").string()}});
  runner.finish();
  EXPECT_EQ(TestDir::entries(dir.path()), 0u);
  EXPECT_NE(runner.log().find("no map received"), std::string::npos);
}

TEST(MapWriter, RejectsBadParams) {
  TestDir dir;
  EXPECT_THROW(
      makeRunner(
          {{"path", (dir.path() / "m").string()}, {"occupied_thresh", 0.3}, {"free_thresh", 0.4}}),
      InputError);
  std::ofstream(dir.path() / "file") << "x";
  EXPECT_THROW(makeRunner({{"path", (dir.path() / "file" / "m").string()}}), InputError);
  EXPECT_THROW(makeRunner({{"path", (dir.path() / "maps/").string()}}), InputError);
}

}  // namespace
}  // namespace strata::io
