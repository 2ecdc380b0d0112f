// Sensor data into an octomap::OcTree (Hornung, Wurm, Bennewitz, Stachniss and Burgard,
// "OctoMap: an efficient probabilistic 3D mapping framework based on octrees", Autonomous Robots
// 34, 2013): the 3D store of map.octomap3d. The sensor model is stereo_model.h's, the same one the
// 2D stereo grid uses; this file only decides which voxels of each ray take which update.
//
// One update round per frame or scan (FrameUpdate). Each voxel a ray touches is given a log-odds
// update, and a voxel takes one update per round, the largest it was given (so an occupied update
// wins over a free one: OctoMap's insertPointCloud / computeUpdate rule):
//   - addEndpointRay(o, p): OctoMap's plain model (map.octomap3d stereo_band: endpoint, laser
//     scans): the voxels from o to p, p's excluded (OcTreeBaseImpl::computeRayKeys, Amanatides
//     and Woo's traversal), take l_miss, p's voxel l_hit. Rays longer than max_range (> 0) are cut
//     there and take only l_miss.
//   - addGaussianRay(o, p, s, sigma, k): the paper's eq. (8) carried into 3D (stereo_band: paper):
//     the surface lies at distance s along the ray, with the Gaussian error sigma of eq. (8)
//     along it. A voxel whose centre lies t from the surface (t < 0: in front) takes
//       m(t) l_hit + f(t) l_miss,  m(t) = P(surface inside the voxel) = Phi((t + h) / sigma) -
//       Phi((t - h) / sigma), f(t) = P(surface beyond it) = 1 - Phi((t + h) / sigma),
//     h = half a voxel: the inverse sensor model of a range with Gaussian noise. Voxels before
//     t = -k sigma take l_miss, those after t = k sigma nothing. As sigma shrinks below a voxel
//     this is the endpoint model; a far, noisy point is weak evidence spread over the voxels it
//     may lie in, and the voxels in front of it are mostly free, not painted occupied. A ray
//     whose sigma exceeds max_hit_sigma (> 0) only frees the voxels before its band: the
//     occupancy such a point could add is spread over more voxels than a 1-voxel map can hold,
//     and summed over many frames it would build a shell of false voxels behind each surface.
//   - addRangeRay(o, p, r, margin): a precise range (the laser's; margin = 2 x its 1 cm noise):
//     l_miss up to r - margin, l_hit on the voxel at r + margin, the voxels between untouched.
//     The hit goes to the first voxel that lies at or behind the surface whatever the noise:
//     with the endpoint model a wall face on a voxel border puts half of the returns in the free
//     voxel in front of it, which OctoMap's hit / miss (+0.85 / -0.41) then calls occupied.
//   - addFreeRay(o, p): l_miss from o to p, nothing occupied (floor points: they prove the space
//     above the floor empty, but the floor is not an obstacle).
// It is faster than insertPointCloud for the same result: the round's keys are gathered in a flat
// open-addressing set of packed 48-bit keys instead of std::unordered_set nodes, and applied in
// Morton (z-order) order, so that consecutive tree descents share their upper nodes in cache.
// apply(tree, lazy = true) updates the leaves only (updateNode's lazy_eval): the inner nodes'
// occupancy and the pruning wait for finishLazyUpdates(), once before the tree is read as a whole
// (published, written). The leaves hold the same values as insertPointCloud's with its default
// lazy_eval off, and after finishLazyUpdates() the tree is the same, pruned the same way
// (bench/octomap_bench measures both).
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
  std::size_t free_voxels = 0;      // negative updates applied
  std::size_t occupied_voxels = 0;  // positive updates applied
  std::size_t out_of_bounds = 0;    // rays whose ends lie outside the tree's key range
};

class FrameUpdate {
 public:
  explicit FrameUpdate(const octomap::OcTree& tree, double max_range = -1.0)
      : tree_(&tree),
        max_range_(max_range),
        l_hit_(tree.getProbHitLog()),
        l_miss_(tree.getProbMissLog()) {}

  void addEndpointRay(const octomap::point3d& origin, const octomap::point3d& end);
  // `toward`: any point on the ray beyond the origin; `surface`, `sigma`: metres along it.
  // max_hit_sigma > 0: a ray whose sigma exceeds it only frees the voxels before the band.
  // free_until >= 0: no voxel beyond this ray length takes the plain free update (a ray at a depth
  // edge, which may graze a nearer object); the band's own updates stay.
  void addGaussianRay(const octomap::point3d& origin, const octomap::point3d& toward,
                      double surface, double sigma, double k, double max_hit_sigma = 0.0,
                      double free_until = -1.0);
  void addFreeRay(const octomap::point3d& origin, const octomap::point3d& end);
  // A precise range r (the laser's) along the ray towards `toward`: free up to r - margin (and
  // free_until, >= 0), the voxel at r + margin occupied, nothing between (see the contract).
  void addRangeRay(const octomap::point3d& origin, const octomap::point3d& toward, double r,
                   double margin, double free_until = -1.0);

  // Applies the round to `tree` (the one given to the constructor) and clears it for the next.
  // lazy: leaves only; call finishLazyUpdates() before the inner nodes are read.
  FrameUpdateStats apply(octomap::OcTree* tree, bool lazy = false);

 private:
  void addFree(const octomap::point3d& from, const octomap::point3d& to);

  const octomap::OcTree* tree_;
  double max_range_;
  float l_hit_, l_miss_;
  octomap::KeyRay ray_;
  FlatKeySet updates_;  // key -> the largest log-odds update of the round
  FrameUpdateStats stats_;
};

// The inner nodes' occupancy and the pruning that apply(tree, true) left out, for the whole tree.
void finishLazyUpdates(octomap::OcTree* tree);

}  // namespace strata::mapping
