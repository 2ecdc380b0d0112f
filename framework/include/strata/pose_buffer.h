// PoseBuffer: the robot's pose at any time stamp, interpolated from a stream of
// timed poses (SLAM output, odometry).
//
// Sensors run at different rates: a camera frame taken between two laser scans
// must be placed at the pose of its own stamp, not at the nearest scan's pose.
// Stages that need the pose at a stamp add every pose message to a PoseBuffer
// and look the stamp up:
//   - Status::kOk: stamp within [oldest, newest]: linear interpolation in
//     translation, shortest-arc in rotation (exact at the samples).
//   - Status::kNotYet: stamp after the newest pose: the pose will come later;
//     hold the message and retry (see PoseBuffer::pending helpers below).
//   - Status::kTooOld: stamp before the oldest pose still held (or the buffer
//     is empty and will stay so): the message cannot be placed.
// Poses must be added in non-decreasing stamp order; an out-of-order pose is
// ignored and counted (rejected()). The buffer keeps at most `capacity` poses.
#pragma once

#include <cstddef>
#include <deque>
#include <optional>
#include <utility>

#include "strata/geometry.h"
#include "strata/message.h"

namespace strata {

class PoseBuffer {
 public:
  enum class Status { kOk, kNotYet, kTooOld };
  struct Lookup {
    Status status;
    Pose2d pose;  // valid when status == kOk
  };

  explicit PoseBuffer(std::size_t capacity = 100000) : capacity_(capacity) {}

  // Adds a pose; returns false (and counts it) if it is older than the newest.
  bool add(Time stamp, const Pose2d& pose);

  Lookup lookup(Time stamp) const;

  // The pose at `stamp`, or nullopt if it is not (yet) covered.
  std::optional<Pose2d> at(Time stamp) const {
    const Lookup l = lookup(stamp);
    return l.status == Status::kOk ? std::optional<Pose2d>(l.pose) : std::nullopt;
  }

  bool empty() const { return samples_.empty(); }
  std::size_t size() const { return samples_.size(); }
  Time oldest() const { return samples_.front().first; }
  Time newest() const { return samples_.back().first; }
  std::size_t rejected() const { return rejected_; }

  // Drops poses older than `stamp`, keeping the one just before it so that
  // lookups at `stamp` or later still interpolate.
  void trimBefore(Time stamp);

 private:
  std::size_t capacity_;
  std::deque<std::pair<Time, Pose2d>> samples_;
  std::size_t rejected_ = 0;
};

}  // namespace strata
