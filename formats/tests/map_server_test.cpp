// ROS map_server maps: written maps read back field for field and cell class for cell class,
// the reader on hand-made files (PGM header comments, negate, thresholds, row flip, scale mode),
// and every malformed file refused with a message naming it (and the YAML's line and key).
#include "strata/formats/map_server.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "strata/error.h"
#include "test_support.h"

namespace strata::formats {
namespace {

namespace fs = std::filesystem;
using strata::testing::readFile;
using strata::testing::TempDir;

constexpr float kU = msg::OccupancyGrid2D::kUnknown;

msg::OccupancyGrid2D grid(double ox, double oy, double yaw, double res, std::uint32_t w,
                          std::uint32_t h, std::vector<float> rows_bottom_up) {
  msg::OccupancyGrid2D g;
  g.resolution = res;
  g.origin = {ox, oy, yaw};
  g.width = w;
  g.height = h;
  g.probability = std::move(rows_bottom_up);
  return g;
}

MapServerParams params(double occupied, double free, bool negate = false) {
  MapServerParams p;
  p.occupied_thresh = occupied;
  p.free_thresh = free;
  p.negate = negate;
  return p;
}

// The class the writer gives a probability: 1 occupied, 0 free, kUnknown.
float classOf(float p, const MapServerParams& params) {
  if (!(p >= 0.f)) return kU;
  if (p > params.occupied_thresh) return 1.f;
  if (p < params.free_thresh) return 0.f;
  return kU;
}

std::size_t entries(const fs::path& dir) {
  std::size_t n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++n;
  return n;
}

// The message of the InputError that loading `yaml` throws ("(no error)" if it loads).
std::string loadError(const fs::path& yaml) {
  try {
    loadMapServerMap(yaml);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(MapServerFormat, RoundTripKeepsEveryFieldAndEachCellsClass) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  // 5 x 3, every class, values on and next to the thresholds, an origin that is no short
  // decimal and a yaw.
  const msg::OccupancyGrid2D g = grid(-12.350000000000001, 3.1, 0.25, 0.05, 5, 3,
                                      {0.9f, 0.1f, kU, 0.5f, 0.97f,       // row 0 (lowest y)
                                       0.65f, 0.196f, 0.66f, 0.19f, nan,  // row 1
                                       0.0f, 1.0f, 0.3f, 0.89f, 0.31f});  // row 2 (top)
  // map_server's defaults, negate, thresholds at which 205 would read back free, and a narrow
  // unknown band with negate.
  const std::vector<MapServerParams> variants = {params(0.65, 0.196), params(0.65, 0.196, true),
                                                 params(0.9, 0.3), params(0.51, 0.49, true)};
  for (const MapServerParams& p : variants) {
    SCOPED_TRACE("occupied_thresh " + std::to_string(p.occupied_thresh) + ", free_thresh " +
                 std::to_string(p.free_thresh) + ", negate " + std::to_string(p.negate));
    TempDir dir("strata_map_server");
    saveMapServerMap(dir / "maps" / "run.1", g, p, {"a PGM comment", "partial: a YAML comment"});
    EXPECT_EQ(entries(dir / "maps"), 2u);  // run.1.pgm, run.1.yaml; no temporaries
    const MapServerMap m = loadMapServerMap(dir / "maps" / "run.1.yaml");
    EXPECT_EQ(m.image, "run.1.pgm");
    EXPECT_EQ(m.image_path, dir / "maps" / "run.1.pgm");
    EXPECT_EQ(m.params.mode, MapServerMode::kTrinary);
    EXPECT_EQ(m.params.negate, p.negate);
    EXPECT_EQ(m.params.occupied_thresh, p.occupied_thresh);
    EXPECT_EQ(m.params.free_thresh, p.free_thresh);
    EXPECT_EQ(m.grid.header.frame_id, "map");
    EXPECT_EQ(m.grid.width, 5u);
    EXPECT_EQ(m.grid.height, 3u);
    EXPECT_EQ(m.grid.resolution, 0.05);  // exactly: the shortest text that reads back
    EXPECT_EQ(m.grid.origin.x, -12.350000000000001);
    EXPECT_EQ(m.grid.origin.y, 3.1);
    EXPECT_EQ(m.grid.origin.theta, 0.25);
    ASSERT_EQ(m.grid.probability.size(), 15u);
    for (std::uint32_t row = 0; row < 3; ++row) {
      for (std::uint32_t col = 0; col < 5; ++col) {
        EXPECT_EQ(m.grid.at(col, row), classOf(g.at(col, row), p))
            << "cell (" << col << ", " << row << "), P = " << g.at(col, row);
      }
    }
    const std::string yaml = readFile(dir / "maps" / "run.1.yaml");
    EXPECT_EQ(yaml.rfind("# partial: a YAML comment\nimage: run.1.pgm\n", 0), 0u) << yaml;
    EXPECT_EQ(readFile(dir / "maps" / "run.1.pgm").rfind("P5\n# a PGM comment\n5 3\n255\n", 0), 0u);
  }
}

TEST(MapServerFormat, WriterUsesMapSaversGreyLevelsAndText) {
  const msg::OccupancyGrid2D g = grid(-1.5, 2.25, 0.0, 0.05, 3, 2,
                                      {0.9f, 0.1f, kU,     // bottom row: image row 1
                                       0.5f, 0.0f, 1.f});  // top row: image row 0
  EXPECT_EQ(formatMapServerPgm(g, {}), std::string("P5\n3 2\n255\n\xcd\xfe\x00\x00\xfe\xcd", 17));
  EXPECT_EQ(formatMapServerPgm(g, params(0.65, 0.196, true), "one\ntwo"),
            std::string("P5\n# one\n# two\n3 2\n255\n\x32\x01\xff\xff\x01\x32", 29));
  EXPECT_EQ(formatMapServerYaml(g, "m.pgm", {}),
            "image: m.pgm\nmode: trinary\nresolution: 0.05\norigin: [-1.5, 2.25, 0]\n"
            "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n");
  // Where 205 would read back free (free_thresh 0.3), the nearest unknown grey level is used.
  const std::string pgm = formatMapServerPgm(g, params(0.9, 0.3));
  EXPECT_EQ(static_cast<unsigned char>(pgm.back()), 178);  // p = 77 / 255 = 0.302
  // A name YAML would misread is quoted, and read back.
  TempDir dir("strata_map_server");
  saveMapServerMap(dir / "#1: map", g, {});
  EXPECT_NE(readFile(dir / "#1: map.yaml").find("image: \"#1: map.pgm\"\n"), std::string::npos);
  EXPECT_EQ(loadMapServerMap(dir / "#1: map.yaml").image, "#1: map.pgm");
}

TEST(MapServerFormat, WriterRefusesWhatItCannotWrite) {
  const msg::OccupancyGrid2D g = grid(0, 0, 0, 0.05, 2, 1, {0.9f, 0.1f});
  auto error = [&](const msg::OccupancyGrid2D& grid, const MapServerParams& p) {
    try {
      formatMapServerPgm(grid, p);
    } catch (const RuntimeError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  MapServerParams scale;
  scale.mode = MapServerMode::kScale;
  EXPECT_NE(error(g, scale).find("only mode trinary"), std::string::npos);
  EXPECT_NE(error(g, params(1.0, 0.196)).find("0 < free_thresh"), std::string::npos);
  EXPECT_NE(error(g, params(0.65, 0.0)).find("0 < free_thresh"), std::string::npos);
  EXPECT_NE(error(g, params(0.4, 0.5)).find("0 < free_thresh"), std::string::npos);
  // No grey level k / 255 lies in [0.5, 0.501]: unknown cells could not be written.
  EXPECT_NE(error(g, params(0.501, 0.5)).find("no 8-bit grey level reads back unknown"),
            std::string::npos);
  EXPECT_NE(mapServerParamsProblem(params(0.501, 0.5)).find("unknown"), std::string::npos);
  EXPECT_EQ(mapServerParamsProblem({}), "");
  EXPECT_NE(error(grid(0, 0, 0, 0.05, 2, 2, {0.9f, 0.1f}), {}).find("the grid has 2 cells"),
            std::string::npos);
  EXPECT_NE(error(grid(0, 0, 0, 0.05, 0, 0, {}), {}).find("no cells"), std::string::npos);
  EXPECT_NE(error(grid(0, 0, 0, 0.0, 2, 1, {0.9f, 0.1f}), {}).find("resolution"),
            std::string::npos);
  EXPECT_NE(error(grid(std::nan(""), 0, 0, 0.05, 2, 1, {0.9f, 0.1f}), {}).find("origin"),
            std::string::npos);
  // saveMapServerMap() names the map and writes nothing.
  TempDir dir("strata_map_server");
  try {
    saveMapServerMap(dir / "m", g, scale);
    FAIL() << "a scale map was written";
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find((dir / "m.yaml").string()), std::string::npos);
  }
  EXPECT_EQ(entries(dir.path()), 0u);
}

TEST(MapServerFormat, ReadsHeaderCommentsThresholdsAndFlipsRows) {
  TempDir dir("strata_map_server");
  // 3 x 2 image; top row: occupied, free, unknown; bottom row: free, free, occupied.
  dir.write("m.pgm", "P5\n# written by hand\n3 2\n# maxval next\n255\n" +
                         std::string("\x00\xfe\xcd\xfe\xfe\x00", 6));
  dir.write("m.yaml",
            "image: m.pgm\nresolution: 0.1\norigin: [1.0, -2.0, 0.0]\nnegate: 0\n"
            "occupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n");
  const MapServerMap m = loadMapServerMap(dir / "m.yaml");
  const msg::OccupancyGrid2D& g = m.grid;
  EXPECT_EQ(g.width, 3u);
  EXPECT_EQ(g.height, 2u);
  EXPECT_DOUBLE_EQ(g.resolution, 0.1);
  EXPECT_DOUBLE_EQ(g.origin.x, 1.0);
  EXPECT_DOUBLE_EQ(g.origin.y, -2.0);
  // Grid row 0 is the image's bottom row.
  EXPECT_FLOAT_EQ(g.at(0, 0), 0.f);
  EXPECT_FLOAT_EQ(g.at(2, 0), 1.f);
  EXPECT_FLOAT_EQ(g.at(0, 1), 1.f);
  EXPECT_FLOAT_EQ(g.at(1, 1), 0.f);
  EXPECT_FLOAT_EQ(g.at(2, 1), kU);
  // negate: 1 reads white as occupied; the optional keys take map_server's defaults.
  dir.write("n.yaml", "image: m.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nnegate: 1\n");
  const MapServerMap n = loadMapServerMap(dir / "n.yaml");
  EXPECT_TRUE(n.params.negate);
  EXPECT_EQ(n.params.occupied_thresh, 0.65);
  EXPECT_EQ(n.params.free_thresh, 0.196);
  EXPECT_EQ(n.params.mode, MapServerMode::kTrinary);
  EXPECT_FLOAT_EQ(n.grid.at(0, 1), 0.f);
  EXPECT_FLOAT_EQ(n.grid.at(1, 1), 1.f);
  // Thresholds are honoured: with occupied_thresh 0.1, the unknown grey (p = 0.196) is occupied.
  dir.write("t.yaml",
            "image: m.pgm\nresolution: 0.1\norigin: [0, 0, 0]\noccupied_thresh: 0.1\n"
            "free_thresh: 0.05\n");
  EXPECT_FLOAT_EQ(loadMapServerMap(dir / "t.yaml").grid.at(2, 1), 1.f);
  // maxval below 255 scales the grey levels: 3 of 3 is white.
  dir.write("small.pgm", "P5 2 1 3 " + std::string("\x00\x03", 2));
  dir.write("small.yaml", "image: small.pgm\nresolution: 1\norigin: [0, 0, 0]\n");
  const MapServerMap s = loadMapServerMap(dir / "small.yaml");
  EXPECT_FLOAT_EQ(s.grid.at(0, 0), 1.f);
  EXPECT_FLOAT_EQ(s.grid.at(1, 0), 0.f);
}

TEST(MapServerFormat, ScaleModeReadsMapServersScaledValues) {
  TempDir dir("strata_map_server");
  // Grey 0 (p = 1), 254 (p = 0.004), 128 (p = 0.498), 205 (p = 0.196, just above free_thresh).
  dir.write("s.pgm", "P5\n4 1\n255\n" + std::string("\x00\xfe\x80\xcd", 4));
  dir.write("s.yaml", "image: s.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nmode: scale\n");
  const MapServerMap m = loadMapServerMap(dir / "s.yaml");
  EXPECT_EQ(m.params.mode, MapServerMode::kScale);
  EXPECT_FLOAT_EQ(m.grid.at(0, 0), 1.f);
  EXPECT_FLOAT_EQ(m.grid.at(1, 0), 0.f);
  // floor(1 + 98 (p - 0.196) / (0.65 - 0.196)) / 100: 66 and 1.
  EXPECT_FLOAT_EQ(m.grid.at(2, 0), 0.66f);
  EXPECT_FLOAT_EQ(m.grid.at(3, 0), 0.01f);
}

TEST(MapServerFormat, MalformedFilesAreRejectedNamingTheFileAndKey) {
  TempDir dir("strata_map_server");
  dir.write("ok.pgm", "P5\n1 1\n255\n" + std::string(1, '\0'));
  auto yaml = [&](const std::string& name, const std::string& text) {
    return dir.write(name, text).string();
  };
  const std::string none = (dir / "none.yaml").string();
  EXPECT_EQ(loadError(none), "map_server YAML '" + none + "' does not exist");
  std::string f = yaml("syntax.yaml", "image: ok.pgm\nresolution: [0.1\n");
  EXPECT_EQ(loadError(f).rfind(f + ":", 0), 0u) << loadError(f);
  EXPECT_NE(loadError(f).find("not valid YAML"), std::string::npos) << loadError(f);
  f = yaml("list.yaml", "- 1\n- 2\n");
  EXPECT_EQ(loadError(f).rfind(f + ":1: a map_server YAML is a map", 0), 0u) << loadError(f);
  f = yaml("noorigin.yaml", "image: ok.pgm\nresolution: 0.1\n");
  EXPECT_EQ(loadError(f), f + ":1: key 'origin': missing");
  f = yaml("origin2.yaml", "image: ok.pgm\nresolution: 0.1\norigin: [0, 0]\n");
  EXPECT_EQ(loadError(f), f + ":3: key 'origin': expected a list of 3 numbers, got a list of 2");
  f = yaml("originx.yaml", "image: ok.pgm\nresolution: 0.1\norigin: [0, x, 0]\n");
  EXPECT_EQ(loadError(f), f + ":3: key 'origin[1]': expected a number, got 'x'");
  f = yaml("res.yaml", "image: ok.pgm\nresolution: -0.1\norigin: [0, 0, 0]\n");
  EXPECT_EQ(loadError(f), f + ":2: key 'resolution': the resolution must be positive, got -0.1");
  f = yaml("image.yaml", "image: [a, b]\nresolution: 0.1\norigin: [0, 0, 0]\n");
  EXPECT_EQ(loadError(f), f + ":1: key 'image': expected a text, got a list");
  f = yaml("negate.yaml", "image: ok.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nnegate: 2\n");
  EXPECT_EQ(loadError(f), f + ":4: key 'negate': expected 0 or 1, got '2'");
  f = yaml("occ.yaml", "image: ok.pgm\nresolution: 0.1\norigin: [0, 0, 0]\noccupied_thresh: 1.5\n");
  EXPECT_EQ(loadError(f), f + ":4: key 'occupied_thresh': must be in [0, 1], got 1.5");
  f = yaml("free.yaml",
           "image: ok.pgm\nresolution: 0.1\norigin: [0, 0, 0]\noccupied_thresh: 0.3\n"
           "free_thresh: 0.4\n");
  EXPECT_EQ(loadError(f), f + ":5: key 'free_thresh': must be below occupied_thresh (0.4 >= 0.3)");
  f = yaml("raw.yaml", "image: ok.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nmode: raw\n");
  EXPECT_EQ(loadError(f), f + ":4: key 'mode': 'raw' is not read (trinary or scale)");

  // The image: named, with the YAML it belongs to.
  auto image = [&](const std::string& name, const std::string& bytes) {
    dir.write(name + ".pgm", bytes);
    return yaml(name + ".yaml", "image: " + name + ".pgm\nresolution: 0.1\norigin: [0, 0, 0]\n");
  };
  f = yaml("gone.yaml", "image: gone.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n");
  EXPECT_EQ(loadError(f),
            "'" + (dir / "gone.pgm").string() + "': cannot open (the image of '" + f + "')");
  f = image("p2", "P2\n1 1\n255\n0\n");
  const std::string p2 = (dir / "p2.pgm").string();
  EXPECT_EQ(loadError(f), "'" + p2 + "': not a binary PGM (P5); other image formats are not read" +
                              " (the image of '" + f + "')");
  f = image("short", "P5\n4 4\n255\nab");
  EXPECT_NE(loadError(f).find("short.pgm': 16 pixels expected, 2 present"), std::string::npos)
      << loadError(f);
  f = image("wide", "P5\n1 1\n65535\n" + std::string(2, '\0'));
  EXPECT_NE(loadError(f).find("wide.pgm': maxval 65535 (only 8-bit PGMs are read)"),
            std::string::npos)
      << loadError(f);
  f = image("early", "P5\n4");
  EXPECT_NE(loadError(f).find("early.pgm': PGM header ends early"), std::string::npos)
      << loadError(f);
  f = image("nan", "P5\nx 1\n255\n");
  EXPECT_NE(loadError(f).find("nan.pgm': PGM width 'x' is not a number"), std::string::npos)
      << loadError(f);
  f = image("empty", "P5\n0 1\n255\n");
  EXPECT_NE(loadError(f).find("empty.pgm': empty image"), std::string::npos) << loadError(f);
}

}  // namespace
}  // namespace strata::formats
