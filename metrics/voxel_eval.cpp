#include "voxel_eval.h"

#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <unordered_set>
#include <utility>

#include "strata/error.h"

namespace strata::eval {
namespace {

constexpr unsigned kTreeDepth = 16;  // octomap::OcTree's
constexpr const char* kBinaryHeader = "# Octomap OcTree binary file";

double ratio(std::size_t num, std::size_t den) {
  return den == 0 ? std::numeric_limits<double>::quiet_NaN()
                  : static_cast<double>(num) / static_cast<double>(den);
}

// A finest-level key as one integer.
std::uint64_t pack(unsigned x, unsigned y, unsigned z) {
  return static_cast<std::uint64_t>(x) | static_cast<std::uint64_t>(y) << 16 |
         static_cast<std::uint64_t>(z) << 32;
}
unsigned keyAt(std::uint64_t k, int axis) {
  return static_cast<unsigned>(k >> (16 * axis)) & 0xffff;
}

using KeySet = std::unordered_set<std::uint64_t>;

// Every finest-level voxel of the occupied leaves of `tree`, expanded from pruned leaves.
std::vector<std::uint64_t> occupiedVoxels(const octomap::OcTree& tree) {
  std::vector<std::uint64_t> out;
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    if (!tree.isNodeOccupied(*it)) continue;
    const octomap::OcTreeKey base = it.getIndexKey();  // the leaf cube's lowest corner
    const unsigned n = 1u << (kTreeDepth - it.getDepth());
    if (n > 1024) {
      throw InputError("an occupied leaf of " + std::to_string(n) +
                       "^3 voxels is too large to "
                       "count voxel by voxel");
    }
    for (unsigned dz = 0; dz < n; ++dz) {
      for (unsigned dy = 0; dy < n; ++dy) {
        for (unsigned dx = 0; dx < n; ++dx)
          out.push_back(pack(base[0] + dx, base[1] + dy, base[2] + dz));
      }
    }
  }
  return out;
}

// Whether `set` holds a key within Chebyshev distance n of k.
bool withinTolerance(const KeySet& set, std::uint64_t k, int n) {
  if (n == 0) return set.count(k) != 0;
  const int x = static_cast<int>(keyAt(k, 0)), y = static_cast<int>(keyAt(k, 1)),
            z = static_cast<int>(keyAt(k, 2));
  constexpr int kMax = 0xffff;
  for (int cz = std::max(0, z - n); cz <= std::min(kMax, z + n); ++cz) {
    for (int cy = std::max(0, y - n); cy <= std::min(kMax, y + n); ++cy) {
      for (int cx = std::max(0, x - n); cx <= std::min(kMax, x + n); ++cx) {
        if (set.count(pack(cx, cy, cz)) != 0) return true;
      }
    }
  }
  return false;
}

// The bin of a range: the last edge at or below it.
std::size_t binOf(double range) {
  std::size_t b = 0;
  while (b + 1 < kRangeEdges.size() && !(range < kRangeEdges[b + 1])) ++b;
  return b;
}

// Checks the node data of a binary tree (OccupancyOcTreeBase::readBinaryNode's layout): per node
// two bytes holding 2 bits per child (children 0-3, then 4-7; 01 occupied leaf, 10 free leaf,
// 11 inner node, 00 none), then the inner children's data in child order. Counts the nodes.
class BinaryDataCheck {
 public:
  BinaryDataCheck(const std::string& bytes, std::size_t pos, const std::string& path)
      : bytes_(bytes), pos_(pos), path_(path) {}
  std::size_t nodes() {
    node(0);
    return count_ + 1;  // and the root
  }

 private:
  void node(unsigned depth) {
    if (pos_ > bytes_.size() || bytes_.size() - pos_ < 2) {
      throw InputError("'" + path_ + "': OctoMap tree data end early (truncated file?)");
    }
    const unsigned char b[2] = {static_cast<unsigned char>(bytes_[pos_]),
                                static_cast<unsigned char>(bytes_[pos_ + 1])};
    pos_ += 2;
    bool inner[8] = {};
    for (unsigned i = 0; i < 8; ++i) {
      const unsigned bits = (b[i / 4] >> (2 * (i % 4))) & 3u;
      if (bits != 0) ++count_;
      inner[i] = bits == 3;
      if (inner[i] && depth + 1 >= kTreeDepth) {
        throw InputError("'" + path_ + "': corrupt OctoMap tree data (a node below depth 16)");
      }
    }
    for (unsigned i = 0; i < 8; ++i) {
      if (inner[i]) node(depth + 1);
    }
  }
  const std::string& bytes_;
  std::size_t pos_;
  const std::string& path_;
  std::size_t count_ = 0;
};

}  // namespace

double VoxelCounts::precision() const { return ratio(true_positive, map_occupied); }
double VoxelCounts::recall() const { return ratio(gt_found, gt_occupied_observed); }

NearestPoint::NearestPoint(std::vector<Eigen::Vector3d> points)
    : points_(std::move(points)), axis_(points_.size(), 0) {
  build(0, points_.size());
}

void NearestPoint::build(std::size_t lo, std::size_t hi) {
  if (hi <= lo) return;
  Eigen::Vector3d mn = points_[lo], mx = points_[lo];
  for (std::size_t i = lo + 1; i < hi; ++i) {
    mn = mn.cwiseMin(points_[i]);
    mx = mx.cwiseMax(points_[i]);
  }
  int axis = 0;
  (mx - mn).maxCoeff(&axis);
  const std::size_t mid = lo + (hi - lo) / 2;
  std::nth_element(
      points_.begin() + lo, points_.begin() + mid, points_.begin() + hi,
      [axis](const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return a[axis] < b[axis]; });
  axis_[mid] = axis;
  build(lo, mid);
  build(mid + 1, hi);
}

void NearestPoint::search(std::size_t lo, std::size_t hi, const Eigen::Vector3d& q,
                          double& best2) const {
  if (hi <= lo) return;
  const std::size_t mid = lo + (hi - lo) / 2;
  const Eigen::Vector3d& p = points_[mid];
  best2 = std::min(best2, (p - q).squaredNorm());
  const double d = q[axis_[mid]] - p[axis_[mid]];
  // Points left of mid have coordinate <= p's on the axis, right of it >= p's.
  if (d < 0) {
    search(lo, mid, q, best2);
    if (d * d < best2) search(mid + 1, hi, q, best2);
  } else {
    search(mid + 1, hi, q, best2);
    if (d * d < best2) search(lo, mid, q, best2);
  }
}

double NearestPoint::distance(const Eigen::Vector3d& query) const {
  double best2 = std::numeric_limits<double>::infinity();
  search(0, points_.size(), query, best2);
  return std::sqrt(best2);
}

void checkSameResolution(const octomap::OcTree& map, const octomap::OcTree& truth,
                         const std::string& map_name, const std::string& truth_name) {
  const double a = map.getResolution(), b = truth.getResolution();
  if (std::abs(a - b) <= 1e-9 * std::max(a, b)) return;
  std::ostringstream s;
  s << map_name << " has resolution " << a << " m, " << truth_name << " " << b
    << " m: a voxel map is scored against a ground truth of its own resolution";
  throw InputError(s.str());
}

VoxelEvalResult evaluateVoxels(const octomap::OcTree& map, const octomap::OcTree& truth,
                               int tolerance_voxels, const std::vector<Eigen::Vector3d>* cameras) {
  checkSameResolution(map, truth);
  if (tolerance_voxels < 0) throw InputError("the tolerance must be >= 0 voxels");
  VoxelEvalResult r;
  r.resolution = truth.getResolution();
  r.tolerance_voxels = tolerance_voxels;

  const std::vector<std::uint64_t> map_occ = occupiedVoxels(map), gt_occ = occupiedVoxels(truth);
  const KeySet map_set(map_occ.begin(), map_occ.end()), gt_set(gt_occ.begin(), gt_occ.end());
  r.gt_occupied = gt_occ.size();

  std::unique_ptr<NearestPoint> nearest;
  if (cameras != nullptr) {
    nearest = std::make_unique<NearestPoint>(*cameras);
    for (std::size_t b = 0; b < kRangeEdges.size(); ++b) {
      VoxelBin bin;
      bin.range_min = kRangeEdges[b];
      bin.range_max =
          b + 1 < kRangeEdges.size() ? kRangeEdges[b + 1] : std::numeric_limits<double>::infinity();
      r.bins.push_back(bin);
    }
  }
  // The counts of the voxel's bin, or nullptr without a split.
  auto binCounts = [&](std::uint64_t k) -> VoxelCounts* {
    if (!nearest) return nullptr;
    const Eigen::Vector3d centre(truth.keyToCoord(static_cast<octomap::key_type>(keyAt(k, 0))),
                                 truth.keyToCoord(static_cast<octomap::key_type>(keyAt(k, 1))),
                                 truth.keyToCoord(static_cast<octomap::key_type>(keyAt(k, 2))));
    return &r.bins[binOf(nearest->distance(centre))].counts;
  };

  for (const std::uint64_t k : map_occ) {
    const bool tp = withinTolerance(gt_set, k, tolerance_voxels);
    ++r.counts.map_occupied;
    r.counts.true_positive += tp;
    if (VoxelCounts* b = binCounts(k)) {
      ++b->map_occupied;
      b->true_positive += tp;
    }
  }
  for (const std::uint64_t k : gt_occ) {
    const octomap::OcTreeKey key(static_cast<octomap::key_type>(keyAt(k, 0)),
                                 static_cast<octomap::key_type>(keyAt(k, 1)),
                                 static_cast<octomap::key_type>(keyAt(k, 2)));
    const bool observed = map.search(key) != nullptr;
    const bool found = observed && withinTolerance(map_set, k, tolerance_voxels);
    VoxelCounts* b = binCounts(k);
    for (VoxelCounts* c : {&r.counts, b}) {
      if (c == nullptr) continue;
      c->gt_occupied_observed += observed;
      c->gt_occupied_unobserved += !observed;
      c->gt_found += found;
    }
  }
  r.precision = r.counts.precision();
  r.recall = r.counts.recall();
  return r;
}

std::shared_ptr<const octomap::OcTree> loadOcTree(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot read '" + path + "' (no such file?)");
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw InputError("error reading '" + path + "'");
  const std::string header = kBinaryHeader;
  if (bytes.compare(0, header.size(), header) != 0) {
    throw InputError("'" + path + "' is not an OctoMap binary tree (.bt): its first line is not '" +
                     header + "'");
  }
  // The header, token by token as OctoMap's readBinaryFileHeader() reads it, up to "data".
  std::istringstream h(bytes);
  std::string line, token;
  std::getline(h, line);
  double res = 0.0;
  long long size = -1;
  bool data = false;
  while (h >> token) {
    if (token == "data") {
      data = true;
      std::getline(h, line);  // the binary data start on the next line
      break;
    }
    if (token == "res") {
      h >> res;
    } else if (token == "size") {
      h >> size;
    } else if (token == "id") {
      h >> token;
    } else {
      std::getline(h, line);  // a comment, or a key OctoMap skips too
    }
    if (!h) break;
  }
  if (!data || !(res > 0.0) || !std::isfinite(res) || size < 0) {
    throw InputError("'" + path + "': corrupt OctoMap header (needs res > 0, size and data)");
  }
  // The data line may be the file's last, with no newline: then the stream is at its end, where
  // tellg() answers -1 (the fuzzer's find: that became the offset SIZE_MAX).
  const std::streamoff at = h && !h.eof() ? static_cast<std::streamoff>(h.tellg()) : -1;
  const std::size_t start = at >= 0 ? static_cast<std::size_t>(at) : bytes.size();
  if (size > 0) {
    const std::size_t nodes = BinaryDataCheck(bytes, start, path).nodes();
    if (nodes != static_cast<std::size_t>(size)) {
      throw InputError("'" + path + "': corrupt OctoMap tree: the header says " +
                       std::to_string(size) + " nodes, the data hold " + std::to_string(nodes));
    }
  }
  // OctoMap's readBinary() would parse the header again and print it to stderr; its data reader
  // alone reads the nodes.
  auto tree = std::make_shared<octomap::OcTree>(res);
  if (size > 0) {
    std::istringstream s(bytes);
    s.seekg(static_cast<std::streamoff>(start));
    tree->readBinaryData(s);
    if (!s || tree->size() != static_cast<std::size_t>(size)) {
      throw InputError("OctoMap cannot read '" + path + "'");
    }
  }
  return tree;
}

nlohmann::json voxelEvalJson(const VoxelEvalResult& r) {
  auto counts = [](nlohmann::json& j, const VoxelCounts& c) {
    j["map_occupied"] = c.map_occupied;
    j["true_positive"] = c.true_positive;
    j["gt_occupied_observed"] = c.gt_occupied_observed;
    j["gt_found"] = c.gt_found;
    j["gt_occupied_unobserved"] = c.gt_occupied_unobserved;
  };
  nlohmann::json j = {{"resolution", r.resolution},
                      {"tolerance_voxels", r.tolerance_voxels},
                      {"precision", r.precision},
                      {"recall", r.recall},
                      {"gt_occupied", r.gt_occupied}};
  counts(j, r.counts);
  nlohmann::json bins = nlohmann::json::array();
  for (const VoxelBin& b : r.bins) {
    nlohmann::json o = {{"range_min", b.range_min},
                        {"range_max", b.range_max},
                        {"precision", b.counts.precision()},
                        {"recall", b.counts.recall()}};
    counts(o, b.counts);
    bins.push_back(o);
  }
  j["bins"] = bins;
  return j;
}

}  // namespace strata::eval
