// PoseSync<T>: the pose-synchronised input policy of the mapping stages (map.grid2d,
// map.stereo_grid2d, map.octomap3d): a sensor message is held until the robot pose at its stamp
// is known, then handed on with that pose.
//
// Contract
// - addPose(pose): poses in non-decreasing stamp order; one going back in time is ignored and
//   counted (counter "poses_out_of_order"). The pose's frame_id, if set, becomes mapFrame().
// - push(message): holds the message (in arrival order) until drain() can place it.
// - drain(place, ready): for the oldest held message, looks its stamp up in the pose stream:
//     not yet covered (stamp after the newest pose): stop, it waits for a later pose;
//     older than every pose held: dropped, counted ("<what>_too_old") and warned about once;
//     covered: `ready(message)` is asked whether the stage can place it now (another input,
//     such as the nearest scan, may still be on its way; it always is at finish()); if so
//     `place(message, pose)` is called and the message released. Repeats while messages remain.
//   After each placed message, poses older than `history` before its stamp are trimmed.
// - finish(place): drains what the poses cover (ready is not asked), then counts the messages
//   after the last pose ("<what>_without_pose") and warns with their number; warns once more if
//   any were too old.
// - Every counter exists from construction on, so the run summary shows zeros too.
// MediaPipe calls such an object an input stream handler: one named policy instead of ad-hoc
// buffering in every stage.
#pragma once

#include <spdlog/logger.h>

#include <cstdint>
#include <deque>
#include <string>
#include <utility>

#include "strata/message.h"
#include "strata/messages.h"
#include "strata/pose_buffer.h"
#include "strata/stage.h"

namespace strata {

template <class T>
class PoseSync {
 public:
  // `what`: the plural noun of the held messages in counters and warnings ("scans", "frames",
  // "clouds"). `history`: how far behind the newest placed message poses are kept.
  PoseSync(StageContext& ctx, std::string what, Time history = 10 * kNanosPerSecond)
      : ctx_(&ctx),
        what_(std::move(what)),
        history_(history),
        out_of_order_(&ctx.counter("poses_out_of_order")),
        too_old_(&ctx.counter(what_ + "_too_old")),
        without_pose_(&ctx.counter(what_ + "_without_pose")) {}

  // `count`: whether an out-of-order pose is counted here (a stage that feeds one pose stream to
  // several PoseSyncs counts it in one).
  bool addPose(const msg::Pose2D& pose, bool count = true) {
    if (!poses_.add(pose.header.stamp, pose.pose)) {
      if (count) out_of_order_->add();
      return false;
    }
    if (!pose.header.frame_id.empty()) map_frame_ = pose.header.frame_id;
    return true;
  }

  void push(Ptr<T> message) { pending_.push_back(std::move(message)); }

  template <class Place, class Ready>
  void drain(Place&& place, Ready&& ready) {
    while (!pending_.empty()) {
      const Ptr<T> m = pending_.front();
      const PoseBuffer::Lookup l = poses_.lookup(m->header.stamp);
      if (l.status == PoseBuffer::Status::kNotYet) return;
      if (l.status == PoseBuffer::Status::kTooOld) {
        if (too_old_->value() == 0) {
          ctx_->log().warn("{} at {:.6f} s is older than every pose held (oldest {}): skipped",
                           singular(), toSeconds(m->header.stamp),
                           poses_.empty() ? std::string("none")
                                          : std::to_string(toSeconds(poses_.oldest())) + " s");
        }
        too_old_->add();
      } else {
        if (!finishing_ && !ready(*m)) return;
        place(*m, l.pose);
        poses_.trimBefore(m->header.stamp - history_);
      }
      pending_.pop_front();
    }
  }
  template <class Place>
  void drain(Place&& place) {
    drain(std::forward<Place>(place), [](const T&) { return true; });
  }

  template <class Place>
  void finish(Place&& place) {
    finishing_ = true;
    drain(std::forward<Place>(place));
    if (!pending_.empty()) {
      without_pose_->add(static_cast<std::int64_t>(pending_.size()));
      ctx_->log().warn("{} {} after the last pose ({}) were not inserted", pending_.size(), what_,
                       poses_.empty() ? std::string("no pose arrived")
                                      : std::to_string(toSeconds(poses_.newest())) + " s");
      pending_.clear();
    }
    if (too_old_->value() > 0) {
      ctx_->log().warn("{} {} older than every pose were skipped", too_old_->value(), what_);
    }
  }

  const std::string& mapFrame() const { return map_frame_; }
  const PoseBuffer& poses() const { return poses_; }
  std::size_t held() const { return pending_.size(); }
  bool finishing() const { return finishing_; }

 private:
  std::string singular() const {
    return what_.size() > 1 && what_.back() == 's' ? what_.substr(0, what_.size() - 1) : what_;
  }

  StageContext* ctx_;
  std::string what_;
  Time history_;
  Counter* out_of_order_;
  Counter* too_old_;
  Counter* without_pose_;
  PoseBuffer poses_;
  std::deque<Ptr<T>> pending_;
  std::string map_frame_ = "map";
  bool finishing_ = false;
};

}  // namespace strata
