// ROS map_server maps: a YAML that names an image (here a binary PGM) and says how to read it.
// Written by io.map_writer (the maps of a run) and `strata sim` (ground_truth.{pgm,yaml}); read
// by `strata eval map`, eval.detection and the tests.
//
//   image: run1.pgm            # relative to the YAML's folder (or absolute)
//   mode: trinary              # trinary | scale (raw is not read)
//   resolution: 0.05           # metres per pixel
//   origin: [-1.5, 2.25, 0]    # x, y, yaw of the lower-left pixel's lower-left corner
//   negate: 0                  # 1: white is occupied
//   occupied_thresh: 0.65
//   free_thresh: 0.196
//
// In memory a map is an msg::OccupancyGrid2D (resolution, origin with its yaw, width x height
// cells, row 0 the lowest y, kUnknown for unknown) plus what the YAML holds besides
// (MapServerParams, the image's name). The grid is the type every map stage and metric takes;
// the thresholds, negate and mode say how its cells were classified into pixels and are kept
// beside it, not in the message.
//
// Contract (reader, loadMapServerMap())
// - YAML keys image, resolution (positive), origin [x, y, yaw] (3 finite numbers) are
//   required; negate (0 or 1, also false / true; default 0), occupied_thresh (0.65),
//   free_thresh (0.196), mode (trinary) are optional, as map_server has them. The thresholds
//   must lie in [0, 1] with free_thresh < occupied_thresh. Other keys are ignored, as
//   map_server ignores them.
// - Image: binary PGM (P5), maxval 1..255 (16-bit PGMs refused), '#' comments in the header;
//   width x height pixels must follow. Other image formats are refused.
// - Pixel v (0..maxval) gives p = (maxval - v) / maxval, or v / maxval with negate:
//   p > occupied_thresh is occupied (probability 1), p < free_thresh free (0). Between them:
//   trinary unknown (kUnknown); scale map_server's scaled value
//   floor(1 + 98 (p - free_thresh) / (occupied_thresh - free_thresh)) / 100 (a PGM has no
//   alpha channel, so a scale map has no unknown cells).
// - Image row 0 is the map's top row (largest y): rows are flipped into the grid's bottom-up
//   order. The grid's header.frame_id is "map", its stamp 0.
// - Every problem is a strata::InputError naming the file: "YAML:LINE: key 'origin': reason"
//   for the YAML (LINE 1-based, of the value, or of the enclosing map when a key is missing),
//   "PGM: reason (the image of YAML)" for the image.
//
// Contract (writer, formatMapServerPgm(), formatMapServerYaml(), saveMapServerMap())
// - Trinary only (the mode map_server's map_saver writes; a PGM cannot mark a scale map's
//   unknown cells). A cell with P > occupied_thresh is occupied, P < free_thresh free, anything
//   else (kUnknown and NaN included) unknown.
// - PGM: P5, maxval 255, an optional comment after the magic ("# line" for each line of
//   `comment`), width x height bytes, image row 0 = the grid's top row. Pixels are map_saver's:
//   occupied 0, free 254, unknown 205 (negate: 255, 1, 50); where `params`' thresholds would
//   classify one of these grey levels otherwise, the nearest level that reads back as its class
//   is written instead. Thresholds for which no grey level reads back as some class are refused.
// - YAML: an optional comment ("# line" each), then image (double-quoted when it holds other
//   characters than letters, digits and "._-/+"), mode, resolution, origin, negate,
//   occupied_thresh, free_thresh. Numbers are written in the shortest form that reads back to
//   the same double (std::to_chars), so the reader gets every value exactly.
// - So loadMapServerMap() of a written map gives the grid's width, height, resolution, origin
//   and params exactly, and each cell's class (1, 0 or kUnknown).
// - The writer refuses (strata::RuntimeError) a grid whose cell count is not width x height or
//   that has no cells, a resolution that is not positive and finite, an origin that is not
//   finite, thresholds outside 0 < free_thresh < occupied_thresh < 1, mode scale.
// - saveMapServerMap(prefix, ...) writes PREFIX.pgm, then PREFIX.yaml naming it (the names are
//   the prefix with the extension appended: "maps/run.1" gives "maps/run.1.pgm"), each
//   atomically (atomic_file.h), so a YAML always names a complete image.
#pragma once

#include <filesystem>
#include <string>

#include "strata/messages.h"

namespace strata::formats {

enum class MapServerMode { kTrinary, kScale };

// The YAML's keys besides image, resolution and origin, with map_server's defaults.
struct MapServerParams {
  MapServerMode mode = MapServerMode::kTrinary;
  bool negate = false;
  double occupied_thresh = 0.65;
  double free_thresh = 0.196;
};

struct MapServerMap {
  msg::OccupancyGrid2D grid;
  MapServerParams params;
  std::string image;                 // the YAML's image entry, as written
  std::filesystem::path image_path;  // that entry resolved against the YAML's folder
};

MapServerMap loadMapServerMap(const std::filesystem::path& yaml_path);

// Why the writer would refuse `params` ("" when it would not): thresholds outside
// 0 < free_thresh < occupied_thresh < 1, mode scale, or a class no grey level reads back as.
// For a stage to check its params before the run.
std::string mapServerParamsProblem(const MapServerParams& params);

std::string formatMapServerPgm(const msg::OccupancyGrid2D& grid, const MapServerParams& params,
                               const std::string& comment = "");
std::string formatMapServerYaml(const msg::OccupancyGrid2D& grid, const std::string& image,
                                const MapServerParams& params, const std::string& comment = "");

// The comments at the top of each file (see formatMapServerPgm / formatMapServerYaml).
struct MapServerComments {
  std::string pgm;
  std::string yaml;
};

void saveMapServerMap(const std::filesystem::path& prefix, const msg::OccupancyGrid2D& grid,
                      const MapServerParams& params, const MapServerComments& comments = {});

}  // namespace strata::formats
