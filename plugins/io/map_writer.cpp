#include "map_writer.h"

#include <spdlog/spdlog.h>

#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <system_error>
#include <vector>

#include "strata/formats/atomic_file.h"
#include "strata/formats/map_server.h"
#include "strata_io_schemas.h"

namespace strata::io {
namespace {

// The paper's obstacle rule (section 2.2): P > 0.5.
bool obstacle(float p) { return p > 0.5f; }

// Whether `laser` has an obstacle at the world point (x, y).
bool laserObstacleAt(const msg::OccupancyGrid2D& laser, double x, double y) {
  const double col = std::floor((x - laser.origin.x) / laser.resolution);
  const double row = std::floor((y - laser.origin.y) / laser.resolution);
  if (col < 0 || row < 0 || col >= laser.width || row >= laser.height) return false;
  return obstacle(laser.at(static_cast<std::uint32_t>(col), static_cast<std::uint32_t>(row)));
}

std::filesystem::path withExtension(const std::filesystem::path& prefix, const char* ext) {
  // Appended, not replaced: a prefix "maps/run.1" must give "maps/run.1.png", as
  // formats::saveMapServerMap() names the PGM and the YAML.
  return prefix.parent_path() / (prefix.filename().string() + ext);
}

formats::MapServerParams mapServerParams(double occupied_thresh, double free_thresh) {
  formats::MapServerParams params;
  params.occupied_thresh = occupied_thresh;
  params.free_thresh = free_thresh;
  return params;
}

}  // namespace

StageSpec MapWriter::spec() {
  StageSpec s;
  s.type = "io.map_writer";
  s.summary = "Writes an occupancy grid as a map_server map (PGM + YAML) and a PNG render";
  s.inputs = {
      portSpec(kMap, true, "the map to write (the last one received)"),
      portSpec(kLaser, false, "laser-only map: obstacles of `map` not in it are green in the PNG"),
  };
  s.params_schema = strata_schemas::io_map_writer;
  return s;
}

void MapWriter::configure(StageContext& ctx) {
  ctx_ = &ctx;
  map_in_ = ctx.input(kMap);
  laser_in_ = ctx.input(kLaser);
  const Params& p = ctx.params();
  occupied_thresh_ = p.get<double>("occupied_thresh");
  free_thresh_ = p.get<double>("free_thresh");
  png_ = p.get<bool>("png");
  if (free_thresh_ >= occupied_thresh_) {
    throw InputError("param 'free_thresh' (" + std::to_string(free_thresh_) +
                     ") must be below 'occupied_thresh' (" + std::to_string(occupied_thresh_) +
                     ")");
  }
  const std::string problem =
      formats::mapServerParamsProblem(mapServerParams(occupied_thresh_, free_thresh_));
  if (!problem.empty()) throw InputError("params 'occupied_thresh', 'free_thresh': " + problem);
  const std::string path = p.get<std::string>("path");
  prefix_ = ctx.outputPath(path);
  if (!prefix_.has_filename() || path.back() == '/') {
    throw InputError("param 'path': '" + path +
                     "' names a directory; give a file prefix such as 'maps/laser'");
  }
  const std::filesystem::path dir = prefix_.parent_path();
  if (!dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) {
      throw InputError("param 'path': cannot create directory '" + dir.string() + "' for '" +
                       prefix_.string() + "': " + ec.message());
    }
  }
}

void MapWriter::process(const Input& input) {
  if (Ptr<msg::OccupancyGrid2D> m = input.get(map_in_)) {
    map_ = std::move(m);
  } else if (Ptr<msg::OccupancyGrid2D> l = input.get(laser_in_)) {
    laser_ = std::move(l);
  }
}

std::string MapWriter::renderPng(const msg::OccupancyGrid2D& map,
                                 const msg::OccupancyGrid2D* laser) {
  cv::Mat image(static_cast<int>(map.height), static_cast<int>(map.width), CV_8UC3);
  const cv::Vec3b white(255, 255, 255), dark(40, 40, 40), grey(128, 128, 128), green(0, 255, 0);
  const double c = std::cos(map.origin.theta), s = std::sin(map.origin.theta);
  for (std::uint32_t row = 0; row < map.height; ++row) {
    cv::Vec3b* line = image.ptr<cv::Vec3b>(static_cast<int>(map.height - 1 - row));
    for (std::uint32_t col = 0; col < map.width; ++col) {
      const float p = map.at(col, row);
      cv::Vec3b colour = grey;
      if (p >= 0.f) colour = obstacle(p) ? white : dark;
      if (laser != nullptr && p >= 0.f && obstacle(p)) {
        // Cell centre in the world, so grids of other origins and sizes line up.
        const double u = (col + 0.5) * map.resolution, v = (row + 0.5) * map.resolution;
        const double x = map.origin.x + c * u - s * v, y = map.origin.y + s * u + c * v;
        if (!laserObstacleAt(*laser, x, y)) colour = green;
      }
      line[col] = colour;
    }
  }
  std::vector<unsigned char> bytes;
  if (!cv::imencode(".png", image, bytes)) throw RuntimeError("cannot encode the map as PNG");
  return std::string(bytes.begin(), bytes.end());
}

void MapWriter::finish() {
  if (ctx_ == nullptr) return;
  if (!map_) {
    ctx_->log().warn("no map received: nothing written to {}.*", prefix_.string());
    return;
  }
  if (map_->width == 0 || map_->height == 0) {
    ctx_->log().warn("the map received has no cells ({} x {}): nothing written to {}.*",
                     map_->width, map_->height, prefix_.string());
    return;
  }
  if (laser_ &&
      laser_->probability.size() != static_cast<std::size_t>(laser_->width) * laser_->height) {
    throw RuntimeError("laser map's cell count does not match its width * height");
  }
  const bool partial = ctx_->partial();
  formats::MapServerComments comments;
  if (partial) comments.yaml = "partial: the run ended early";
  // Checks the map's cell count before the PNG render reads its cells.
  formats::saveMapServerMap(prefix_, *map_, mapServerParams(occupied_thresh_, free_thresh_),
                            comments);
  if (png_) {
    formats::writeFileAtomically(withExtension(prefix_, ".png"), renderPng(*map_, laser_.get()));
  }
  ctx_->counter("maps_written").add();
  ctx_->log().info("wrote {} x {} map ({:.2f} x {:.2f} m) to {}.{{pgm,yaml{}}}{}", map_->width,
                   map_->height, map_->width * map_->resolution, map_->height * map_->resolution,
                   prefix_.string(), png_ ? ",png" : "",
                   partial ? " (partial: the run ended early; marked in the YAML)" : "");
}

}  // namespace strata::io
