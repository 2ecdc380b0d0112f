#include "octree_inserter_3d.h"

#include <algorithm>
#include <cmath>

namespace strata::mapping {
namespace {

// Spreads the 16 bits of v two zeros apart (bit i goes to bit 3 i).
std::uint64_t spread3(std::uint64_t v) {
  v &= 0xffff;
  v = (v | (v << 16)) & 0x0000ff0000ffULL;
  v = (v | (v << 8)) & 0x00f00f00f00fULL;
  v = (v | (v << 4)) & 0x0c30c30c30c3ULL;
  v = (v | (v << 2)) & 0x249249249249ULL;
  return v;
}
std::uint64_t compact3(std::uint64_t v) {
  v &= 0x249249249249ULL;
  v = (v | (v >> 2)) & 0x0c30c30c30c3ULL;
  v = (v | (v >> 4)) & 0x00f00f00f00fULL;
  v = (v | (v >> 8)) & 0x0000ff0000ffULL;
  v = (v | (v >> 16)) & 0xffff;
  return v;
}
std::uint64_t morton(const octomap::OcTreeKey& k) {
  return spread3(k[0]) | (spread3(k[1]) << 1) | (spread3(k[2]) << 2);
}
octomap::OcTreeKey fromMorton(std::uint64_t m) {
  return octomap::OcTreeKey(static_cast<octomap::key_type>(compact3(m)),
                            static_cast<octomap::key_type>(compact3(m >> 1)),
                            static_cast<octomap::key_type>(compact3(m >> 2)));
}

}  // namespace

bool FlatKeySet::insert(std::uint64_t key) {
  if ((keys_.size() + 1) * 2 > slots_.size()) grow();
  const std::size_t mask = slots_.size() - 1;
  for (std::size_t i = hash(key) & mask;; i = (i + 1) & mask) {
    if (slots_[i] == key) return false;
    if (slots_[i] == kEmpty) {
      slots_[i] = key;
      keys_.push_back(key);
      return true;
    }
  }
}

bool FlatKeySet::contains(std::uint64_t key) const {
  const std::size_t mask = slots_.size() - 1;
  for (std::size_t i = hash(key) & mask;; i = (i + 1) & mask) {
    if (slots_[i] == key) return true;
    if (slots_[i] == kEmpty) return false;
  }
}

void FlatKeySet::clear() {
  // Clearing touches only the used slots when the set was small compared with its table.
  if (keys_.size() * 8 < slots_.size()) {
    const std::size_t mask = slots_.size() - 1;
    for (std::uint64_t k : keys_) {
      for (std::size_t i = hash(k) & mask; slots_[i] != kEmpty; i = (i + 1) & mask) {
        slots_[i] = kEmpty;
      }
    }
  } else {
    std::fill(slots_.begin(), slots_.end(), kEmpty);
  }
  keys_.clear();
}

void FlatKeySet::grow() {
  slots_.assign(slots_.size() * 2, kEmpty);
  const std::size_t mask = slots_.size() - 1;
  for (std::uint64_t k : keys_) {
    std::size_t i = hash(k) & mask;
    while (slots_[i] != kEmpty) i = (i + 1) & mask;
    slots_[i] = k;
  }
}

void FrameUpdate::addFree(const octomap::point3d& from, const octomap::point3d& to) {
  if (!tree_->computeRayKeys(from, to, ray_)) {
    ++stats_.out_of_bounds;
    return;
  }
  for (const octomap::OcTreeKey& k : ray_) free_.insert(FlatKeySet::pack(k));
}

void FrameUpdate::addOccupiedSegment(const octomap::point3d& from, const octomap::point3d& to) {
  octomap::OcTreeKey end;
  if (!tree_->coordToKeyChecked(to, end) || !tree_->computeRayKeys(from, to, ray_)) {
    ++stats_.out_of_bounds;
    return;
  }
  for (const octomap::OcTreeKey& k : ray_) occupied_.insert(FlatKeySet::pack(k));
  occupied_.insert(FlatKeySet::pack(end));
}

void FrameUpdate::addEndpointRay(const octomap::point3d& origin, const octomap::point3d& end) {
  ++stats_.rays;
  const double length = (end - origin).norm();
  if (max_range_ > 0.0 && length > max_range_) {
    addFree(origin, origin + (end - origin).normalized() * static_cast<float>(max_range_));
    return;
  }
  addFree(origin, end);
  octomap::OcTreeKey key;
  if (tree_->coordToKeyChecked(end, key)) {
    occupied_.insert(FlatKeySet::pack(key));
  } else {
    ++stats_.out_of_bounds;
  }
}

void FrameUpdate::addBandRay(const octomap::point3d& origin, const octomap::point3d& point,
                             double half, double band_lo, double band_hi) {
  ++stats_.rays;
  const double length = (point - origin).norm();
  if (!(length > 0.0)) return;
  const octomap::point3d dir = (point - origin) * static_cast<float>(1.0 / length);
  double lo = std::max({0.0, length - half, band_lo});
  double hi = length + half;
  if (band_hi >= 0.0) hi = std::min(hi, band_hi);
  if (max_range_ > 0.0 && lo > max_range_) {
    addFree(origin, origin + dir * static_cast<float>(max_range_));
    return;
  }
  if (max_range_ > 0.0) hi = std::min(hi, max_range_);
  const octomap::point3d band_start = origin + dir * static_cast<float>(lo);
  if (lo > 0.0) addFree(origin, band_start);
  if (hi >= lo) addOccupiedSegment(band_start, origin + dir * static_cast<float>(hi));
}

void FrameUpdate::addFreeRay(const octomap::point3d& origin, const octomap::point3d& end) {
  ++stats_.rays;
  const double length = (end - origin).norm();
  if (max_range_ > 0.0 && length > max_range_) {
    addFree(origin, origin + (end - origin).normalized() * static_cast<float>(max_range_));
  } else {
    addFree(origin, end);
  }
}

FrameUpdateStats FrameUpdate::apply(octomap::OcTree* tree) {
  std::vector<std::uint64_t> order;
  order.reserve(std::max(free_.size(), occupied_.size()));
  for (std::uint64_t k : free_.keys()) {
    if (!occupied_.contains(k)) order.push_back(morton(FlatKeySet::unpack(k)));
  }
  std::sort(order.begin(), order.end());
  for (std::uint64_t m : order) tree->updateNode(fromMorton(m), false, false);
  stats_.free_voxels = order.size();
  order.clear();
  for (std::uint64_t k : occupied_.keys()) order.push_back(morton(FlatKeySet::unpack(k)));
  std::sort(order.begin(), order.end());
  for (std::uint64_t m : order) tree->updateNode(fromMorton(m), true, false);
  stats_.occupied_voxels = order.size();
  const FrameUpdateStats s = stats_;
  stats_ = {};
  free_.clear();
  occupied_.clear();
  return s;
}

}  // namespace strata::mapping
