#include "strata/pose_buffer.h"

#include <algorithm>

namespace strata {

bool PoseBuffer::add(Time stamp, const Pose2d& pose) {
  if (!samples_.empty() && stamp < samples_.back().first) {
    ++rejected_;
    return false;
  }
  if (!samples_.empty() && stamp == samples_.back().first) {
    samples_.back().second = pose;  // a newer estimate for the same instant replaces the old
    return true;
  }
  samples_.emplace_back(stamp, pose);
  while (samples_.size() > capacity_) samples_.pop_front();
  return true;
}

PoseBuffer::Lookup PoseBuffer::lookup(Time stamp) const {
  if (samples_.empty()) return {Status::kNotYet, {}};
  if (stamp > samples_.back().first) return {Status::kNotYet, {}};
  if (stamp < samples_.front().first) return {Status::kTooOld, {}};
  // First sample with time >= stamp.
  auto hi = std::lower_bound(samples_.begin(), samples_.end(), stamp,
                             [](const auto& s, Time t) { return s.first < t; });
  if (hi->first == stamp) return {Status::kOk, hi->second};
  auto lo = std::prev(hi);
  const double t = static_cast<double>(stamp - lo->first) / static_cast<double>(hi->first - lo->first);
  return {Status::kOk, interpolate(lo->second, hi->second, t)};
}

void PoseBuffer::trimBefore(Time stamp) {
  while (samples_.size() >= 2 && samples_[1].first <= stamp) samples_.pop_front();
}

}  // namespace strata
