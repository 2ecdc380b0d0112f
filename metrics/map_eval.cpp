#include "map_eval.h"

#include <yaml-cpp/yaml.h>

#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <utility>

#include "strata/error.h"

namespace strata::eval {
namespace {

namespace fs = std::filesystem;

bool obstacle(float p) { return p > 0.5f; }

// The value of g at the world point (x, y), honouring its yaw: kUnknown outside.
float sampleAt(const msg::OccupancyGrid2D& g, double x, double y) {
  const double dx = x - g.origin.x, dy = y - g.origin.y;
  const double c = std::cos(g.origin.theta), s = std::sin(g.origin.theta);
  const double u = c * dx + s * dy, v = -s * dx + c * dy;  // in the grid's own axes
  const double col = std::floor(u / g.resolution), row = std::floor(v / g.resolution);
  if (!(col >= 0) || !(row >= 0) || col >= g.width || row >= g.height) {
    return msg::OccupancyGrid2D::kUnknown;
  }
  return g.at(static_cast<std::uint32_t>(col), static_cast<std::uint32_t>(row));
}

double ratio(std::size_t num, std::size_t den) {
  return den == 0 ? std::numeric_limits<double>::quiet_NaN()
                  : static_cast<double>(num) / static_cast<double>(den);
}

void checkGrid(const msg::OccupancyGrid2D& g, const char* what) {
  if (!(g.resolution > 0.0)) throw InputError(std::string(what) + " has a non-positive resolution");
  if (g.probability.size() != static_cast<std::size_t>(g.width) * g.height) {
    throw InputError(std::string(what) + " holds a cell count other than width * height");
  }
}

// PGM header tokens: whitespace-separated, '#' to the end of the line is a comment.
class PgmHeader {
 public:
  PgmHeader(const std::string& bytes, const std::string& path) : bytes_(bytes), path_(path) {}
  std::string token() {
    skipSpaceAndComments();
    std::string t;
    while (pos_ < bytes_.size() && !std::isspace(static_cast<unsigned char>(bytes_[pos_]))) {
      t += bytes_[pos_++];
    }
    if (t.empty()) throw InputError("'" + path_ + "': PGM header ends early");
    return t;
  }
  long number(const char* what) {
    const std::string t = token();
    for (char ch : t) {
      if (!std::isdigit(static_cast<unsigned char>(ch))) {
        throw InputError("'" + path_ + "': PGM " + what + " '" + t + "' is not a number");
      }
    }
    if (t.size() > 9) throw InputError("'" + path_ + "': PGM " + what + " is too large");
    return std::stol(t);
  }
  // After maxval exactly one whitespace byte separates the header from the pixels.
  std::size_t pixelsStart() const { return pos_ + 1; }

 private:
  void skipSpaceAndComments() {
    while (pos_ < bytes_.size()) {
      if (std::isspace(static_cast<unsigned char>(bytes_[pos_]))) {
        ++pos_;
      } else if (bytes_[pos_] == '#') {
        while (pos_ < bytes_.size() && bytes_[pos_] != '\n') ++pos_;
      } else {
        break;
      }
    }
  }
  const std::string& bytes_;
  const std::string& path_;
  std::size_t pos_ = 0;
};

template <class T>
T yamlValue(const YAML::Node& root, const char* key, const std::string& path) {
  const YAML::Node n = root[key];
  if (!n) throw InputError("'" + path + "': missing key '" + key + "'");
  try {
    return n.as<T>();
  } catch (const YAML::Exception&) {
    throw InputError("'" + path + "': key '" + key + "' has the wrong type");
  }
}

}  // namespace

MapEvalResult evaluateMap(const msg::OccupancyGrid2D& map, const msg::OccupancyGrid2D& truth,
                          const msg::OccupancyGrid2D* mask) {
  checkGrid(map, "the evaluated map");
  checkGrid(truth, "the ground truth");
  if (mask != nullptr) checkGrid(*mask, "the mask map");
  MapEvalResult r;
  r.masked = mask != nullptr;
  const msg::OccupancyGrid2D& counted = mask != nullptr ? *mask : map;
  const double c = std::cos(truth.origin.theta), s = std::sin(truth.origin.theta);
  // The GT lattice, extended to cover every cell of the counted grid: its four corners in the
  // GT's axes give the range of GT-lattice columns and rows to visit.
  long col_lo = 0, row_lo = 0, col_hi = static_cast<long>(truth.width) - 1,
       row_hi = static_cast<long>(truth.height) - 1;
  {
    const double cc = std::cos(counted.origin.theta), cs = std::sin(counted.origin.theta);
    const double w = counted.width * counted.resolution, h = counted.height * counted.resolution;
    for (const auto& [a, b] : {std::pair{0.0, 0.0}, {w, 0.0}, {0.0, h}, {w, h}}) {
      const double x = counted.origin.x + cc * a - cs * b, y = counted.origin.y + cs * a + cc * b;
      const double dx = x - truth.origin.x, dy = y - truth.origin.y;
      const double u = (c * dx + s * dy) / truth.resolution, v = (-s * dx + c * dy) / truth.resolution;
      col_lo = std::min(col_lo, static_cast<long>(std::floor(u)) - 1);
      col_hi = std::max(col_hi, static_cast<long>(std::ceil(u)) + 1);
      row_lo = std::min(row_lo, static_cast<long>(std::floor(v)) - 1);
      row_hi = std::max(row_hi, static_cast<long>(std::ceil(v)) + 1);
    }
  }
  for (long row = row_lo; row <= row_hi; ++row) {
    for (long col = col_lo; col <= col_hi; ++col) {
      const bool inside = col >= 0 && row >= 0 && col < static_cast<long>(truth.width) &&
                          row < static_cast<long>(truth.height);
      const double u = (col + 0.5) * truth.resolution, v = (row + 0.5) * truth.resolution;
      const double x = truth.origin.x + c * u - s * v, y = truth.origin.y + s * u + c * v;
      float gt = 0.f;  // outside the GT's extent: no obstacle there
      if (inside) {
        gt = truth.at(static_cast<std::uint32_t>(col), static_cast<std::uint32_t>(row));
        if (gt < 0.f) continue;  // unknown in the ground truth: nothing to score
        ++r.ground_truth_cells;
      }
      const bool gt_obstacle = obstacle(gt);
      if (gt_obstacle) ++r.ground_truth_obstacle_cells;
      const float p = sampleAt(map, x, y);
      const float known = mask != nullptr ? sampleAt(*mask, x, y) : p;
      if (known < 0.f) {
        if (inside) ++r.undiscovered_cells;
        continue;
      }
      ++r.evaluated_cells;
      if (!inside) ++r.outside_truth_cells;
      if (p < 0.f) ++r.unknown_in_mask_cells;
      const bool marked = p >= 0.f && obstacle(p);
      if (gt_obstacle) {
        ++r.true_obstacle_cells;
        ++(marked ? r.detected_obstacle_cells : r.missed_obstacle_cells);
      } else {
        ++r.true_free_cells;
        if (marked) {
          ++r.false_obstacle_cells;
          if (!inside) ++r.false_obstacle_outside_cells;
        }
      }
    }
  }
  r.detection_rate = ratio(r.detected_obstacle_cells, r.true_obstacle_cells);
  r.false_obstacle_rate = ratio(r.false_obstacle_cells, r.true_free_cells);
  r.iou = ratio(r.detected_obstacle_cells,
                r.detected_obstacle_cells + r.false_obstacle_cells + r.missed_obstacle_cells);
  return r;
}

msg::OccupancyGrid2D loadMapServerMap(const std::string& yaml_path) {
  std::error_code ec;
  if (!fs::is_regular_file(yaml_path, ec)) throw InputError("no such file: '" + yaml_path + "'");
  YAML::Node root;
  try {
    root = YAML::LoadFile(yaml_path);
  } catch (const YAML::Exception& e) {
    throw InputError("'" + yaml_path + "': not valid YAML: " + e.what());
  }
  if (!root.IsMap()) throw InputError("'" + yaml_path + "': not a map_server YAML (no mapping)");
  const auto image = yamlValue<std::string>(root, "image", yaml_path);
  const auto resolution = yamlValue<double>(root, "resolution", yaml_path);
  const auto origin = yamlValue<std::vector<double>>(root, "origin", yaml_path);
  const int negate = root["negate"] ? yamlValue<int>(root, "negate", yaml_path) : 0;
  const double occ =
      root["occupied_thresh"] ? yamlValue<double>(root, "occupied_thresh", yaml_path) : 0.65;
  const double free =
      root["free_thresh"] ? yamlValue<double>(root, "free_thresh", yaml_path) : 0.196;
  const std::string mode =
      root["mode"] ? yamlValue<std::string>(root, "mode", yaml_path) : "trinary";
  if (!(resolution > 0.0) || !std::isfinite(resolution)) {
    throw InputError("'" + yaml_path + "': resolution must be positive");
  }
  if (origin.size() != 3) throw InputError("'" + yaml_path + "': origin must be [x, y, yaw]");
  if (!(free < occ)) {
    throw InputError("'" + yaml_path + "': free_thresh must be below occupied_thresh");
  }
  if (mode != "trinary" && mode != "scale") {
    throw InputError("'" + yaml_path + "': mode '" + mode +
                     "' is not supported (trinary or scale)");
  }

  fs::path pgm = image;
  if (pgm.is_relative()) pgm = fs::path(yaml_path).parent_path() / pgm;
  const std::string pgm_path = pgm.string();
  std::ifstream in(pgm, std::ios::binary);
  if (!in) throw InputError("'" + yaml_path + "': cannot open its image '" + pgm_path + "'");
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  PgmHeader header(bytes, pgm_path);
  if (header.token() != "P5") {
    throw InputError("'" + pgm_path + "': not a binary PGM (P5); other image formats are not read");
  }
  const long width = header.number("width"), height = header.number("height");
  const long maxval = header.number("maxval");
  if (width <= 0 || height <= 0) throw InputError("'" + pgm_path + "': empty image");
  if (maxval < 1 || maxval > 255) {
    throw InputError("'" + pgm_path + "': maxval " + std::to_string(maxval) +
                     " (only 8-bit PGMs are read)");
  }
  const std::size_t start = header.pixelsStart();
  const std::size_t cells = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  if (bytes.size() < start + cells) {
    throw InputError("'" + pgm_path + "': " + std::to_string(cells) + " pixels expected, " +
                     std::to_string(bytes.size() > start ? bytes.size() - start : 0) + " present");
  }

  msg::OccupancyGrid2D g;
  g.header.frame_id = "map";
  g.resolution = resolution;
  g.origin = {origin[0], origin[1], origin[2]};
  g.width = static_cast<std::uint32_t>(width);
  g.height = static_cast<std::uint32_t>(height);
  g.probability.resize(cells);
  for (long img_row = 0; img_row < height; ++img_row) {
    // Image rows run top-down, grid rows bottom-up.
    const std::size_t grid_row = static_cast<std::size_t>(height - 1 - img_row);
    for (long col = 0; col < width; ++col) {
      const auto v = static_cast<unsigned char>(
          bytes[start + static_cast<std::size_t>(img_row) * static_cast<std::size_t>(width) +
                static_cast<std::size_t>(col)]);
      const double p =
          negate ? static_cast<double>(v) / maxval : static_cast<double>(maxval - v) / maxval;
      float cell = msg::OccupancyGrid2D::kUnknown;
      if (p > occ) {
        cell = 1.f;
      } else if (p < free) {
        cell = 0.f;
      }
      g.probability[grid_row * g.width + static_cast<std::size_t>(col)] = cell;
    }
  }
  return g;
}

nlohmann::json mapEvalJson(const MapEvalResult& r) {
  // NaN rates (empty denominators) become null.
  auto rate = [](double v) { return std::isnan(v) ? nlohmann::json() : nlohmann::json(v); };
  return {{"detection_rate", rate(r.detection_rate)},
          {"false_obstacle_rate", rate(r.false_obstacle_rate)},
          {"iou", rate(r.iou)},
          {"true_obstacle_cells", r.true_obstacle_cells},
          {"detected_obstacle_cells", r.detected_obstacle_cells},
          {"missed_obstacle_cells", r.missed_obstacle_cells},
          {"true_free_cells", r.true_free_cells},
          {"false_obstacle_cells", r.false_obstacle_cells},
          {"evaluated_cells", r.evaluated_cells},
          {"undiscovered_cells", r.undiscovered_cells},
          {"outside_truth_cells", r.outside_truth_cells},
          {"false_obstacle_outside_cells", r.false_obstacle_outside_cells},
          {"mask", r.masked ? "mask map" : "own known cells"},
          {"unknown_in_mask_cells", r.unknown_in_mask_cells},
          {"ground_truth_cells", r.ground_truth_cells},
          // The share of the ground truth's known cells the map (mask) knows: a map that
          // abstains where it saw little must not score well unnoticed.
          {"ground_truth_known_fraction",
           rate(ratio(r.evaluated_cells - r.outside_truth_cells, r.ground_truth_cells))},
          {"ground_truth_obstacle_cells", r.ground_truth_obstacle_cells}};
}

}  // namespace strata::eval
