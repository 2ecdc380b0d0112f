// Redrawing a map from a loop-closing back end's trajectory (msg::Trajectory2D, e.g.
// slam.pose_graph's): the one rule map.stereo_grid2d and map.octomap3d share for where a message
// they inserted lies once the back end has corrected the poses, and the bookkeeping both need to
// insert the same messages again. (map.grid2d joins its scans to the nodes by order and stamp
// instead: its scans are the back end's own.)
//
// Contract
// - TrajectoryPoses: the corrected pose of a message is the trajectory interpolated at the
//   message's stamp (a PoseBuffer built from the nodes in order, strata/pose_buffer.h: linear in
//   translation, shortest arc in rotation, exact at a node). A node whose stamp is not after the
//   previous node kept is skipped (jittered logs). A stamp outside the kept nodes' range [first,
//   last] (and every stamp, for a trajectory without nodes) keeps the pose the message was first
//   inserted with.
// - TrajectoryRedraw: the newest trajectory received. One replaces the one held only when its
//   revision is higher (the first always; an older or repeated revision is ignored). due() says
//   that the map was not yet drawn from the one held; take() gives its poses and marks it drawn.
// - PlacedPtrs<T>: PoseSync (strata/pose_sync.h) hands place() a `const T&`; a stage that keeps
//   the message pushes every Ptr it pushes into the PoseSync here too, in the same order, and
//   take()s the Ptr of the message placed. PoseSync places or drops its messages in push order,
//   so the Ptrs ahead of the placed one are those it dropped (too old) and are released.
// - RecentScanPtrs: the same for the scans of a RecentScans (stereo_model.h), whose nearest()
//   gives a raw pointer: add() each scan given to RecentScans::add(), with the same history;
//   ptrOf() the scan nearest() chose. It holds the same window of scans as RecentScans.
// - Both hand back a copy, never null, for a message they do not hold (which the rules above
//   rule out).
#pragma once

#include <algorithm>
#include <cstddef>
#include <deque>
#include <memory>
#include <optional>
#include <utility>

#include "strata/geometry.h"
#include "strata/message.h"
#include "strata/messages.h"
#include "strata/pose_buffer.h"

namespace strata::mapping {

// The poses a trajectory gives the messages of a map.
class TrajectoryPoses {
 public:
  explicit TrajectoryPoses(const msg::Trajectory2D& trajectory)
      : poses_(std::max<std::size_t>(trajectory.nodes.size(), 1)) {
    bool any = false;
    Time last = 0;
    for (const msg::Trajectory2D::Node& n : trajectory.nodes) {
      if (any && n.stamp <= last) continue;  // not after the previous node kept
      poses_.add(n.stamp, n.pose);
      last = n.stamp;
      any = true;
    }
  }

  // The robot pose at `stamp` by the trajectory; `inserted` (the pose the message was first
  // inserted with) where the trajectory does not cover the stamp.
  Pose2d at(Time stamp, const Pose2d& inserted) const {
    const std::optional<Pose2d> p = poses_.at(stamp);
    return p ? *p : inserted;
  }

  // The nodes kept (for tests).
  std::size_t size() const { return poses_.size(); }

 private:
  PoseBuffer poses_;
};

// The newest trajectory received, and whether the map has been drawn from it.
class TrajectoryRedraw {
 public:
  // Keeps `trajectory` if none is held or its revision is higher; returns whether it did.
  bool offer(Ptr<msg::Trajectory2D> trajectory) {
    if (trajectory == nullptr) return false;
    if (newest_ != nullptr && trajectory->revision <= newest_->revision) return false;
    newest_ = std::move(trajectory);
    drawn_ = false;
    return true;
  }
  // Whether a trajectory arrived that the map has not been drawn from.
  bool due() const { return newest_ != nullptr && !drawn_; }
  // The newest trajectory's poses; the map counts as drawn from it from now on.
  TrajectoryPoses take() {
    drawn_ = true;
    return newest_ != nullptr ? TrajectoryPoses(*newest_) : TrajectoryPoses(msg::Trajectory2D{});
  }
  const msg::Trajectory2D* newest() const { return newest_.get(); }

 private:
  Ptr<msg::Trajectory2D> newest_;
  bool drawn_ = false;
};

// The Ptrs behind the messages a PoseSync places (see the contract).
template <class T>
class PlacedPtrs {
 public:
  void push(Ptr<T> message) { held_.push_back(std::move(message)); }
  // The Ptr of `placed`, the message PoseSync hands place(); releases it and those before it.
  Ptr<T> take(const T& placed) {
    const auto it = std::find_if(held_.begin(), held_.end(),
                                 [&](const Ptr<T>& p) { return p.get() == &placed; });
    if (it == held_.end()) return std::make_shared<const T>(placed);
    Ptr<T> p = std::move(*it);
    held_.erase(held_.begin(), it + 1);
    return p;
  }
  void clear() { held_.clear(); }
  std::size_t size() const { return held_.size(); }

 private:
  std::deque<Ptr<T>> held_;
};

// The Ptrs of the scans a RecentScans holds (see the contract).
class RecentScanPtrs {
 public:
  // As RecentScans::add() with RecentScans::history() `history`: the newest always stays.
  void add(Ptr<msg::LaserScan> scan, Time history) {
    const Time newest = scan->header.stamp;
    scans_.push_back(std::move(scan));
    while (scans_.size() > 1 && scans_.front()->header.stamp < newest - history) {
      scans_.pop_front();
    }
  }
  // The Ptr of `scan`, one RecentScans::nearest() returned.
  Ptr<msg::LaserScan> ptrOf(const msg::LaserScan& scan) const {
    for (auto it = scans_.rbegin(); it != scans_.rend(); ++it) {
      if (it->get() == &scan) return *it;
    }
    return std::make_shared<const msg::LaserScan>(scan);
  }
  std::size_t size() const { return scans_.size(); }

 private:
  std::deque<Ptr<msg::LaserScan>> scans_;
};

}  // namespace strata::mapping
