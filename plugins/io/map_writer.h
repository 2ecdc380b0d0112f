// io.map_writer: writes an occupancy grid as a ROS map_server map (trinary PGM + YAML) and a
// PNG render in the colours of the map figures of Lin et al. (JISE 2012).
//
// Contract
// - Inputs: `map` (OccupancyGrid2D, required): the map to write; `laser` (OccupancyGrid2D,
//   optional): the laser-only map of the same run, used by the PNG render to tell stereo-only
//   obstacles apart. Only the last message of each is kept; finish() writes them, once.
// - Param `path` (required) is a prefix through ctx.outputPath(): finish() writes PATH.pgm and
//   PATH.yaml with strata::formats::saveMapServerMap() (strata/formats/map_server.h: trinary
//   PGM, the YAML written last so that it always names an image that exists, each atomically),
//   then PATH.png atomically (formats::AtomicFile). Parent directories are made in configure(),
//   where an unusable location is an InputError.
// - PGM and YAML: map_server's trinary map of the grid with this stage's thresholds, negate 0,
//   origin [x, y, yaw] (the grid's lower-left corner); image row 0 is the grid's top row.
//   P > occupied_thresh is occupied, P < free_thresh free, anything else and kUnknown cells
//   unknown; with map_server's thresholds the grey levels are 0, 254 and 205.
//   A PGM has no place for "partial" that map_server keeps, so when ctx.partial() the YAML's
//   first line is "# partial: the run ended early" and the log says so.
// - PNG (param `png`), 8-bit BGR, same orientation as the PGM: the paper's
//   obstacle rule P > 0.5 in white (255, 255, 255), other observed cells dark (40, 40, 40),
//   unknown grey (128, 128, 128); with `laser` wired, an obstacle of `map` whose world position is
//   no obstacle in `laser` (or outside it) is green (0, 255, 0): an obstacle only stereo saw.
// - Params occupied_thresh and free_thresh (schema defaults: map_server's); configure()
//   rejects free_thresh >= occupied_thresh, and thresholds between which no 8-bit grey level
//   lies (formats::mapServerParamsProblem()).
// - No map received: nothing is written and a warning says so. A map with a rotated origin
//   (theta != 0) is written with that yaw in the YAML.
// - Counter "maps_written": 1 after a write.
#pragma once

#include <filesystem>
#include <string>

#include "strata/messages.h"
#include "strata/stage.h"

namespace strata::io {

class MapWriter : public Stage {
 public:
  static constexpr Port<msg::OccupancyGrid2D> kMap{"map"};
  static constexpr Port<msg::OccupancyGrid2D> kLaser{"laser"};

  static StageSpec spec();

  void configure(StageContext& ctx) override;
  void process(const Input& input) override;
  void finish() override;

  // The encoded PNG (exposed for tests; laser may be null).
  static std::string renderPng(const msg::OccupancyGrid2D& map, const msg::OccupancyGrid2D* laser);

 private:
  StageContext* ctx_ = nullptr;
  InputPort<msg::OccupancyGrid2D> map_in_;
  InputPort<msg::OccupancyGrid2D> laser_in_;
  std::filesystem::path prefix_;
  double occupied_thresh_ = 0.0;
  double free_thresh_ = 0.0;
  bool png_ = false;
  Ptr<msg::OccupancyGrid2D> map_;
  Ptr<msg::OccupancyGrid2D> laser_;
};

}  // namespace strata::io
