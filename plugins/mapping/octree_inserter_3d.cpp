#include "octree_inserter_3d.h"

#include <algorithm>
#include <cmath>
#include <utility>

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

bool FlatKeySet::insert(std::uint64_t key, float value) {
  if ((keys_.size() + 1) * 2 > slots_.size()) grow();
  const std::size_t mask = slots_.size() - 1;
  for (std::size_t i = hash(key) & mask;; i = (i + 1) & mask) {
    if (slots_[i] == kEmpty) {
      slots_[i] = static_cast<std::uint32_t>(keys_.size());
      keys_.push_back(key);
      values_.push_back(value);
      return true;
    }
    if (keys_[slots_[i]] == key) {
      float& v = values_[slots_[i]];
      v = std::max(v, value);
      return false;
    }
  }
}

bool FlatKeySet::contains(std::uint64_t key) const {
  const std::size_t mask = slots_.size() - 1;
  for (std::size_t i = hash(key) & mask;; i = (i + 1) & mask) {
    if (slots_[i] == kEmpty) return false;
    if (keys_[slots_[i]] == key) return true;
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
  values_.clear();
}

void FlatKeySet::grow() {
  slots_.assign(slots_.size() * 2, kEmpty);
  const std::size_t mask = slots_.size() - 1;
  for (std::size_t n = 0; n < keys_.size(); ++n) {
    std::size_t i = hash(keys_[n]) & mask;
    while (slots_[i] != kEmpty) i = (i + 1) & mask;
    slots_[i] = static_cast<std::uint32_t>(n);
  }
}

void FrameUpdate::addFree(const octomap::point3d& from, const octomap::point3d& to) {
  if (!tree_->computeRayKeys(from, to, ray_)) {
    ++stats_.out_of_bounds;
    return;
  }
  for (const octomap::OcTreeKey& k : ray_) free_.insert(FlatKeySet::pack(k));
}

void FrameUpdate::addOccupiedSegment(const octomap::point3d& from, const octomap::point3d& to,
                                     const octomap::point3d& point, double sigma) {
  octomap::OcTreeKey end;
  if (!tree_->coordToKeyChecked(to, end) || !tree_->computeRayKeys(from, to, ray_)) {
    ++stats_.out_of_bounds;
    return;
  }
  auto weight = [&](const octomap::OcTreeKey& k) {
    if (!(sigma > 0.0)) return 1.f;
    const double d = (tree_->keyToCoord(k) - point).norm();
    return static_cast<float>(std::exp(-0.5 * d * d / (sigma * sigma)));
  };
  octomap::OcTreeKey own;
  const bool has_own = tree_->coordToKeyChecked(point, own);
  for (const octomap::OcTreeKey& k : ray_) {
    occupied_.insert(FlatKeySet::pack(k), has_own && k == own ? 1.f : weight(k));
  }
  occupied_.insert(FlatKeySet::pack(end), has_own && end == own ? 1.f : weight(end));
  if (has_own && sigma > 0.0) occupied_.insert(FlatKeySet::pack(own), 1.f);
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
    occupied_.insert(FlatKeySet::pack(key), 1.f);
  } else {
    ++stats_.out_of_bounds;
  }
}

void FrameUpdate::addBandRay(const octomap::point3d& origin, const octomap::point3d& point,
                             double half, double band_lo, double band_hi, double sigma) {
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
  if (hi >= lo) {
    addOccupiedSegment(band_start, origin + dir * static_cast<float>(hi), point, sigma);
  }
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
  // Occupied voxels with their weights (1: OctoMap's hit), in Morton order too.
  std::vector<std::pair<std::uint64_t, float>> hits;
  hits.reserve(occupied_.size());
  const std::vector<std::uint64_t>& keys = occupied_.keys();
  const std::vector<float>& weights = occupied_.values();
  for (std::size_t i = 0; i < keys.size(); ++i) {
    hits.emplace_back(morton(FlatKeySet::unpack(keys[i])), weights[i]);
  }
  std::sort(hits.begin(), hits.end());
  const float l_hit = tree->getProbHitLog();
  for (const auto& [m, w] : hits) {
    if (w >= 1.f) {
      tree->updateNode(fromMorton(m), true, false);
    } else {
      tree->updateNode(fromMorton(m), w * l_hit, false);
    }
  }
  stats_.occupied_voxels = hits.size();
  const FrameUpdateStats s = stats_;
  stats_ = {};
  free_.clear();
  occupied_.clear();
  return s;
}

}  // namespace strata::mapping
