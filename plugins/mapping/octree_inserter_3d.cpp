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
  for (const octomap::OcTreeKey& k : ray_) updates_.insert(FlatKeySet::pack(k), l_miss_);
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
    updates_.insert(FlatKeySet::pack(key), l_hit_);
  } else {
    ++stats_.out_of_bounds;
  }
}

void FrameUpdate::addGaussianRay(const octomap::point3d& origin, const octomap::point3d& toward,
                                 double surface, double sigma, double k,
                                 double max_hit_sigma, double free_until) {
  ++stats_.rays;
  const double reach = (toward - origin).norm();
  if (!(reach > 0.0) || !(surface > 0.0)) return;
  const octomap::point3d dir = (toward - origin) * static_cast<float>(1.0 / reach);
  if (max_range_ > 0.0 && surface > max_range_) {
    const double free_end = free_until >= 0.0 ? std::min(max_range_, free_until) : max_range_;
    if (free_end > 0.0) addFree(origin, origin + dir * static_cast<float>(free_end));
    return;
  }
  sigma = std::max(sigma, 1e-6);
  const double lo = std::max(0.0, surface - k * sigma), hi = surface + k * sigma;
  const double free_end = free_until >= 0.0 ? std::min(lo, free_until) : lo;
  if (free_end > 0.0) addFree(origin, origin + dir * static_cast<float>(free_end));
  if (max_hit_sigma > 0.0 && sigma > max_hit_sigma) return;
  const octomap::point3d band_start = origin + dir * static_cast<float>(lo);
  const octomap::point3d band_end = origin + dir * static_cast<float>(hi);
  octomap::OcTreeKey end;
  if (!tree_->coordToKeyChecked(band_end, end) ||
      !tree_->computeRayKeys(band_start, band_end, ray_)) {
    ++stats_.out_of_bounds;
    return;
  }
  ray_.addKey(end);
  const double h = 0.5 * tree_->getResolution();
  const double inv = 1.0 / (sigma * std::sqrt(2.0));
  auto phi = [&](double x) { return 0.5 * std::erfc(-x * inv); };  // Phi(x / sigma)
  for (const octomap::OcTreeKey& key : ray_) {
    const double t = (tree_->keyToCoord(key) - origin).dot(dir) - surface;
    const double beyond = 1.0 - phi(t + h);
    const double inside = phi(t + h) - phi(t - h);
    updates_.insert(FlatKeySet::pack(key), static_cast<float>(inside * l_hit_ + beyond * l_miss_));
  }
}

void FrameUpdate::addRangeRay(const octomap::point3d& origin, const octomap::point3d& toward,
                              double r, double margin, double free_until) {
  ++stats_.rays;
  const double reach = (toward - origin).norm();
  if (!(reach > 0.0) || !(r > 0.0)) return;
  const octomap::point3d dir = (toward - origin) * static_cast<float>(1.0 / reach);
  if (max_range_ > 0.0 && r > max_range_) {
    addFree(origin, origin + dir * static_cast<float>(max_range_));
    return;
  }
  double free_end = std::max(0.0, r - margin);
  if (free_until >= 0.0) free_end = std::min(free_end, free_until);
  const octomap::point3d far = origin + dir * static_cast<float>(r + margin);
  if (free_end > 0.0) addFree(origin, origin + dir * static_cast<float>(free_end));
  octomap::OcTreeKey key;
  if (tree_->coordToKeyChecked(far, key)) {
    updates_.insert(FlatKeySet::pack(key), l_hit_);
  } else {
    ++stats_.out_of_bounds;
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

FrameUpdateStats FrameUpdate::apply(octomap::OcTree* tree, bool lazy) {
  std::vector<std::pair<std::uint64_t, float>> order;
  order.reserve(updates_.size());
  const std::vector<std::uint64_t>& keys = updates_.keys();
  const std::vector<float>& values = updates_.values();
  for (std::size_t i = 0; i < keys.size(); ++i) {
    order.emplace_back(morton(FlatKeySet::unpack(keys[i])), values[i]);
  }
  std::sort(order.begin(), order.end());
  for (const auto& [m, l] : order) {
    if (l == 0.f) continue;
    tree->updateNode(fromMorton(m), l, lazy);
    ++(l > 0.f ? stats_.occupied_voxels : stats_.free_voxels);
  }
  const FrameUpdateStats s = stats_;
  stats_ = {};
  updates_.clear();
  return s;
}

void finishLazyUpdates(octomap::OcTree* tree) {
  tree->updateInnerOccupancy();
  tree->prune();
}

}  // namespace strata::mapping
