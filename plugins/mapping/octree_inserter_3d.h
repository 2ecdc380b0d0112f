// Sensor data into an octomap::OcTree (Hornung, Wurm, Bennewitz, Stachniss and Burgard,
// "OctoMap: an efficient probabilistic 3D mapping framework based on octrees", Autonomous Robots
// 34, 2013): the 3D store of map.octomap3d. The sensor model is stereo_model.h's, the same one the
// 2D stereo grid uses; this file only decides which voxels of each ray take which update.
//
// One update round per frame or scan (FrameUpdate), with OctoMap's own rules (as
// OccupancyOcTreeBase::insertPointCloud / computeUpdate):
//   - a ray marks the voxels it crosses from its origin to its end free, the end voxel itself
//     excluded (OcTreeBaseImpl::computeRayKeys, Amanatides and Woo's traversal);
//   - a voxel takes at most one update per round, and an occupied update wins over a free one;
//   - rays longer than max_range (> 0) are cut there and mark only free space.
// It is faster than insertPointCloud for the same result: the round's keys are gathered in flat
// open-addressing sets of packed 48-bit keys instead of std::unordered_set nodes, and applied in
// Morton (z-order) order, so that consecutive tree descents share their upper nodes in cache.
// updateNode() is called with lazy_eval off, as insertPointCloud's default, so the tree holds the
// same values, pruned the same way (bench/octomap_bench measures both).
//
// What each ray is:
//   - addEndpointRay(o, p): OctoMap's plain model (map.octomap3d stereo_band: endpoint, laser
//     scans): free from o to p, p's voxel occupied.
//   - addBandRay(o, p, half, ...): the paper's eq. (8) carried into 3D (stereo_band: paper): the
//     ray's voxels from o up to |p - o| - half are free, those within [|p - o| - half,
//     |p - o| + half] occupied (the whole band, as the 2D grid marks the cells within 2 sigma' of
//     the point); [band_lo, band_hi] (ray lengths) clips the band further (a point the laser
//     explains keeps only the return's own voxels).
//   - addFreeRay(o, p): free from o to p, nothing occupied (floor points: they prove the space
//     above the floor empty, but the floor is not an obstacle).
#pragma once

#include <octomap/OcTree.h>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace strata::mapping {

// A set of OcTree keys packed into 64-bit integers (open addressing, linear probing), each with a
// float value (the largest given).
class FlatKeySet {
 public:
  static std::uint64_t pack(const octomap::OcTreeKey& k) {
    return (static_cast<std::uint64_t>(k[0]) << 32) | (static_cast<std::uint64_t>(k[1]) << 16) |
           static_cast<std::uint64_t>(k[2]);
  }
  static octomap::OcTreeKey unpack(std::uint64_t v) {
    return octomap::OcTreeKey(static_cast<octomap::key_type>(v >> 32),
                              static_cast<octomap::key_type>((v >> 16) & 0xffff),
                              static_cast<octomap::key_type>(v & 0xffff));
  }

  FlatKeySet() { slots_.assign(1u << 12, kEmpty); }
  // True if the key was not in the set; its value becomes the larger of the two.
  bool insert(std::uint64_t key, float value = 0.f);
  bool contains(std::uint64_t key) const;
  void clear();
  const std::vector<std::uint64_t>& keys() const { return keys_; }  // in insertion order
  const std::vector<float>& values() const { return values_; }      // the keys' values
  std::size_t size() const { return keys_.size(); }

 private:
  static constexpr std::uint32_t kEmpty = ~std::uint32_t{0};
  static std::size_t hash(std::uint64_t k) {
    k ^= k >> 29;
    k *= 0xbf58476d1ce4e5b9ULL;
    k ^= k >> 32;
    return static_cast<std::size_t>(k);
  }
  void grow();
  std::vector<std::uint32_t> slots_;  // index into keys_, or kEmpty
  std::vector<std::uint64_t> keys_;
  std::vector<float> values_;
};

struct FrameUpdateStats {
  std::size_t rays = 0;
  std::size_t free_voxels = 0;      // free updates applied
  std::size_t occupied_voxels = 0;  // occupied updates applied
  std::size_t out_of_bounds = 0;    // rays whose ends lie outside the tree's key range
};

class FrameUpdate {
 public:
  explicit FrameUpdate(const octomap::OcTree& tree, double max_range = -1.0)
      : tree_(&tree), max_range_(max_range) {}

  void addEndpointRay(const octomap::point3d& origin, const octomap::point3d& end);
  // sigma > 0: a band voxel at distance d from the point along the ray takes the hit weighted by
  // exp(-d^2 / (2 sigma^2)) (eq. (8)'s Gaussian depth error as the inverse sensor model; the
  // point's own voxel the full hit); sigma <= 0: every band voxel the full hit.
  void addBandRay(const octomap::point3d& origin, const octomap::point3d& point, double half,
                  double band_lo = 0.0, double band_hi = -1.0, double sigma = 0.0);
  void addFreeRay(const octomap::point3d& origin, const octomap::point3d& end);

  // Applies the round to `tree` (the one given to the constructor), occupied over free, and
  // clears it for the next round.
  FrameUpdateStats apply(octomap::OcTree* tree);

 private:
  void addFree(const octomap::point3d& from, const octomap::point3d& to);
  void addOccupiedSegment(const octomap::point3d& from, const octomap::point3d& to,
                          const octomap::point3d& point, double sigma);

  const octomap::OcTree* tree_;
  double max_range_;
  octomap::KeyRay ray_;
  FlatKeySet free_, occupied_;
  FrameUpdateStats stats_;
};

}  // namespace strata::mapping
