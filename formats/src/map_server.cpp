#include "strata/formats/map_server.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <sstream>

#include "strata/error.h"
#include "strata/formats/atomic_file.h"
#include "yaml_fields.h"

namespace strata::formats {
namespace {

namespace fs = std::filesystem;
using detail::messageNumber;
using detail::YamlFields;

// PGM header tokens: whitespace-separated, '#' to the end of the line is a comment.
class PgmHeader {
 public:
  // `where` ends every message: "PGM: reason (the image of YAML)".
  PgmHeader(const std::string& bytes, std::string pgm, std::string where)
      : bytes_(bytes), pgm_(std::move(pgm)), where_(std::move(where)) {}

  [[noreturn]] void fail(const std::string& reason) const {
    throw InputError("'" + pgm_ + "': " + reason + where_);
  }
  std::string token() {
    skipSpaceAndComments();
    std::string t;
    while (pos_ < bytes_.size() && !std::isspace(static_cast<unsigned char>(bytes_[pos_]))) {
      t += bytes_[pos_++];
    }
    if (t.empty()) fail("PGM header ends early");
    return t;
  }
  long number(const char* what) {
    const std::string t = token();
    for (char ch : t) {
      if (!std::isdigit(static_cast<unsigned char>(ch))) {
        fail(std::string("PGM ") + what + " '" + t + "' is not a number");
      }
    }
    if (t.size() > 9) fail(std::string("PGM ") + what + " is too large");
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
  std::string pgm_;
  std::string where_;
  std::size_t pos_ = 0;
};

// The occupancy of grey level v of `maxval` under map_server's rule: p in [0, 1].
double occupancyOf(long v, long maxval, bool negate) {
  return negate ? static_cast<double>(v) / maxval : static_cast<double>(maxval - v) / maxval;
}

enum class CellClass { kOccupied, kFree, kUnknown };

CellClass classOf(double p, const MapServerParams& params) {
  if (p > params.occupied_thresh) return CellClass::kOccupied;
  if (p < params.free_thresh) return CellClass::kFree;
  return CellClass::kUnknown;
}

// The grey level the writer writes for class `want`: map_saver's `preferred` (0 occupied, 254
// free, 205 unknown; mirrored with negate) where it reads back as `want`, else the nearest level
// that does. False when none does.
bool pixelFor(int preferred, CellClass want, const MapServerParams& params, unsigned char& out) {
  if (params.negate) preferred = 255 - preferred;
  for (int d = 0; d <= 255; ++d) {
    for (int v : {preferred - d, preferred + d}) {
      if (v >= 0 && v <= 255 && classOf(occupancyOf(v, 255, params.negate), params) == want) {
        out = static_cast<unsigned char>(v);
        return true;
      }
    }
  }
  return false;
}

struct Pixels {
  unsigned char occupied = 0, free = 254, unknown = 205;
};

// Fills `px` when every class has a grey level; else says which has none.
std::string pixelsFor(const MapServerParams& params, Pixels& px) {
  const struct {
    int preferred;
    CellClass want;
    const char* name;
    unsigned char* out;
  } classes[] = {{0, CellClass::kOccupied, "occupied", &px.occupied},
                 {254, CellClass::kFree, "free", &px.free},
                 {205, CellClass::kUnknown, "unknown", &px.unknown}};
  for (const auto& c : classes) {
    if (!pixelFor(c.preferred, c.want, params, *c.out)) {
      return std::string("no 8-bit grey level reads back ") + c.name + " with occupied_thresh " +
             messageNumber(params.occupied_thresh) + " and free_thresh " +
             messageNumber(params.free_thresh);
    }
  }
  return "";
}

// Why a grid cannot be written ("" when it can).
std::string unwritableGrid(const msg::OccupancyGrid2D& grid) {
  if (grid.width == 0 || grid.height == 0) {
    return "the grid has no cells (" + std::to_string(grid.width) + " x " +
           std::to_string(grid.height) + ")";
  }
  if (grid.probability.size() != static_cast<std::size_t>(grid.width) * grid.height) {
    return "the grid has " + std::to_string(grid.probability.size()) +
           " cells, expected width * height = " +
           std::to_string(static_cast<std::size_t>(grid.width) * grid.height);
  }
  if (!(grid.resolution > 0.0) || !std::isfinite(grid.resolution)) {
    return "resolution " + messageNumber(grid.resolution) + " is not positive and finite";
  }
  if (!std::isfinite(grid.origin.x) || !std::isfinite(grid.origin.y) ||
      !std::isfinite(grid.origin.theta)) {
    return "the origin is not finite";
  }
  return "";
}

// The pixels of each class; throws RuntimeError "WHAT: reason" when grid or params cannot be
// written.
Pixels checkWritable(const msg::OccupancyGrid2D& grid, const MapServerParams& params,
                     const std::string& what) {
  std::string why = mapServerParamsProblem(params);
  if (why.empty()) why = unwritableGrid(grid);
  if (!why.empty()) throw RuntimeError(what + ": " + why);
  Pixels px;
  pixelsFor(params, px);
  return px;
}

// The shortest text that reads back to the same double.
std::string exactNumber(double v) {
  if (v == 0.0) v = 0.0;  // no "-0"
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

// A file name as a YAML scalar: plain when it is letters, digits and "._-/+", else quoted.
std::string yamlName(const std::string& name) {
  bool plain = !name.empty();
  for (char ch : name) {
    plain = plain && (std::isalnum(static_cast<unsigned char>(ch)) || ch == '.' || ch == '_' ||
                      ch == '-' || ch == '/' || ch == '+');
  }
  if (plain && name[0] != '-') return name;
  std::string out = "\"";
  for (char ch : name) {
    if (ch == '"' || ch == '\\') out += '\\';
    out += ch;
  }
  return out + "\"";
}

std::string commentLines(const std::string& comment) {
  std::string out;
  std::istringstream lines(comment);
  for (std::string line; std::getline(lines, line);) out += "# " + line + "\n";
  return out;
}

fs::path withExtension(const fs::path& prefix, const char* ext) {
  // Appended, not replaced: a prefix "maps/run.1" must give "maps/run.1.pgm".
  return prefix.parent_path() / (prefix.filename().string() + ext);
}

}  // namespace

std::string mapServerParamsProblem(const MapServerParams& params) {
  if (!(params.free_thresh > 0.0 && params.free_thresh < params.occupied_thresh &&
        params.occupied_thresh < 1.0)) {
    return "thresholds must satisfy 0 < free_thresh (" + messageNumber(params.free_thresh) +
           ") < occupied_thresh (" + messageNumber(params.occupied_thresh) + ") < 1";
  }
  if (params.mode != MapServerMode::kTrinary) {
    return "only mode trinary is written (a PGM cannot mark a scale map's unknown cells)";
  }
  Pixels px;
  return pixelsFor(params, px);
}

MapServerMap loadMapServerMap(const fs::path& yaml_path) {
  const YAML::Node root = detail::loadYamlFile(yaml_path, "map_server YAML");
  if (!root.IsMap()) {
    throw InputError(yaml_path.string() +
                     ":1: a map_server YAML is a map with keys image, resolution and origin");
  }
  const YamlFields r(yaml_path);
  MapServerMap m;
  const YAML::Node image = r.child(root, "", "image");
  m.image = r.text(image, "image");
  if (m.image.empty()) r.fail(image, "image", "empty file name");
  const double resolution =
      r.positive(r.child(root, "", "resolution"), "resolution", "the resolution");
  const std::vector<double> origin = r.numbers(r.child(root, "", "origin"), "origin", 3);

  MapServerParams& params = m.params;
  if (const YAML::Node n = YamlFields::optional(root, "negate"); n.IsDefined()) {
    const std::string t = r.text(n, "negate");
    if (t == "0" || t == "false") {
      params.negate = false;
    } else if (t == "1" || t == "true") {
      params.negate = true;
    } else {
      r.fail(n, "negate", "expected 0 or 1, got '" + t + "'");
    }
  }
  auto threshold = [&](const char* key, double& out) {
    const YAML::Node n = YamlFields::optional(root, key);
    if (!n.IsDefined()) return;
    out = r.number(n, key);
    if (out < 0.0 || out > 1.0) r.fail(n, key, "must be in [0, 1], got " + messageNumber(out));
  };
  threshold("occupied_thresh", params.occupied_thresh);
  threshold("free_thresh", params.free_thresh);
  if (!(params.free_thresh < params.occupied_thresh)) {
    const YAML::Node n = YamlFields::optional(root, "free_thresh");
    r.fail(n.IsDefined() ? n : root, "free_thresh",
           "must be below occupied_thresh (" + messageNumber(params.free_thresh) +
               " >= " + messageNumber(params.occupied_thresh) + ")");
  }
  if (const YAML::Node n = YamlFields::optional(root, "mode"); n.IsDefined()) {
    const std::string mode = r.text(n, "mode");
    if (mode == "trinary") {
      params.mode = MapServerMode::kTrinary;
    } else if (mode == "scale") {
      params.mode = MapServerMode::kScale;
    } else {
      r.fail(n, "mode", "'" + mode + "' is not read (trinary or scale)");
    }
  }

  m.image_path = m.image;
  if (m.image_path.is_relative()) m.image_path = yaml_path.parent_path() / m.image_path;
  const std::string pgm_path = m.image_path.string();
  const std::string where = " (the image of '" + yaml_path.string() + "')";
  std::ifstream in(m.image_path, std::ios::binary);
  if (!in) throw InputError("'" + pgm_path + "': cannot open" + where);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  PgmHeader header(bytes, pgm_path, where);
  if (header.token() != "P5") {
    header.fail("not a binary PGM (P5); other image formats are not read");
  }
  const long width = header.number("width"), height = header.number("height");
  const long maxval = header.number("maxval");
  if (width <= 0 || height <= 0) header.fail("empty image");
  if (maxval < 1 || maxval > 255) {
    header.fail("maxval " + std::to_string(maxval) + " (only 8-bit PGMs are read)");
  }
  const std::size_t start = header.pixelsStart();
  const std::size_t cells = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  if (bytes.size() < start + cells) {
    header.fail(std::to_string(cells) + " pixels expected, " +
                std::to_string(bytes.size() > start ? bytes.size() - start : 0) + " present");
  }

  msg::OccupancyGrid2D& g = m.grid;
  g.header.frame_id = "map";
  g.resolution = resolution;
  g.origin = {origin[0], origin[1], origin[2]};
  g.width = static_cast<std::uint32_t>(width);
  g.height = static_cast<std::uint32_t>(height);
  g.probability.resize(cells);
  for (long img_row = 0; img_row < height; ++img_row) {
    // Image rows run top-down, grid rows bottom-up.
    const std::size_t grid_row = static_cast<std::size_t>(height - 1 - img_row);
    const std::size_t line = start + static_cast<std::size_t>(img_row) * g.width;
    for (std::size_t col = 0; col < g.width; ++col) {
      const double p =
          occupancyOf(static_cast<unsigned char>(bytes[line + col]), maxval, params.negate);
      float cell = msg::OccupancyGrid2D::kUnknown;
      switch (classOf(p, params)) {
        case CellClass::kOccupied:
          cell = 1.f;
          break;
        case CellClass::kFree:
          cell = 0.f;
          break;
        case CellClass::kUnknown:
          if (params.mode == MapServerMode::kScale) {
            const double ratio =
                (p - params.free_thresh) / (params.occupied_thresh - params.free_thresh);
            cell = static_cast<float>(std::floor(1.0 + 98.0 * ratio) / 100.0);
          }
          break;
      }
      g.probability[grid_row * g.width + col] = cell;
    }
  }
  return m;
}

std::string formatMapServerPgm(const msg::OccupancyGrid2D& grid, const MapServerParams& params,
                               const std::string& comment) {
  const Pixels px = checkWritable(grid, params, "map_server map not written");
  std::string out = "P5\n" + commentLines(comment) + std::to_string(grid.width) + " " +
                    std::to_string(grid.height) + "\n255\n";
  const std::size_t header = out.size();
  out.resize(header + static_cast<std::size_t>(grid.width) * grid.height);
  for (std::uint32_t row = 0; row < grid.height; ++row) {
    // Image rows run top-down, grid rows bottom-up.
    char* line = &out[header + static_cast<std::size_t>(grid.height - 1 - row) * grid.width];
    for (std::uint32_t col = 0; col < grid.width; ++col) {
      const float p = grid.at(col, row);
      unsigned char v = px.unknown;
      if (p >= 0.f) {  // kUnknown and NaN stay unknown
        switch (classOf(p, params)) {
          case CellClass::kOccupied:
            v = px.occupied;
            break;
          case CellClass::kFree:
            v = px.free;
            break;
          case CellClass::kUnknown:
            break;
        }
      }
      line[col] = static_cast<char>(v);
    }
  }
  return out;
}

std::string formatMapServerYaml(const msg::OccupancyGrid2D& grid, const std::string& image,
                                const MapServerParams& params, const std::string& comment) {
  checkWritable(grid, params, "map_server map not written");
  if (image.empty() || image.find_first_of("\n\r") != std::string::npos) {
    throw RuntimeError("map_server map not written: bad image name '" + image + "'");
  }
  return commentLines(comment) + "image: " + yamlName(image) +
         "\nmode: trinary\nresolution: " + exactNumber(grid.resolution) + "\norigin: [" +
         exactNumber(grid.origin.x) + ", " + exactNumber(grid.origin.y) + ", " +
         exactNumber(grid.origin.theta) + "]\nnegate: " + (params.negate ? "1" : "0") +
         "\noccupied_thresh: " + exactNumber(params.occupied_thresh) +
         "\nfree_thresh: " + exactNumber(params.free_thresh) + "\n";
}

void saveMapServerMap(const fs::path& prefix, const msg::OccupancyGrid2D& grid,
                      const MapServerParams& params, const MapServerComments& comments) {
  const fs::path pgm = withExtension(prefix, ".pgm");
  const fs::path yaml = withExtension(prefix, ".yaml");
  checkWritable(grid, params, "cannot write map '" + yaml.string() + "'");
  writeFileAtomically(pgm, formatMapServerPgm(grid, params, comments.pgm));
  writeFileAtomically(yaml,
                      formatMapServerYaml(grid, pgm.filename().string(), params, comments.yaml));
}

}  // namespace strata::formats
