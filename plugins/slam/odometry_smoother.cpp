#include "odometry_smoother.h"

#include <algorithm>
#include <cmath>

namespace strata::slam {

void OdometrySmoother::link(Sample& next, const Sample& prev) const {
  const double step = std::hypot(next.pose.x - prev.pose.x, next.pose.y - prev.pose.y);
  const double turn = normalizeAngle(next.pose.theta - prev.pose.theta);
  const double dt = toSeconds(next.stamp - prev.stamp);
  next.theta = prev.theta + turn;
  if (isOdometryJump(step, turn, dt, jump_.data())) {
    next.piece = prev.piece + 1;  // a jump: a new piece of path, no fit across it
    next.s = 0.0;
  } else {
    next.piece = prev.piece;
    next.s = prev.s + step + kTurnLength * std::abs(turn);
  }
}

void OdometrySmoother::add(Time stamp, const Pose2d& pose) {
  if (!samples_.empty() && stamp == samples_.back().stamp) samples_.pop_back();
  Sample next{stamp, pose, pose.theta, 0.0, 0};
  if (!samples_.empty()) link(next, samples_.back());
  samples_.push_back(next);
}

Pose2d OdometrySmoother::at(Time stamp) const {
  // The sample at or just before the stamp names the piece of path the lookup is on.
  auto hi = std::lower_bound(samples_.begin(), samples_.end(), stamp,
                             [](const Sample& s, Time t) { return s.stamp < t; });
  if (hi == samples_.end()) return samples_.back().pose;
  if (hi->stamp == stamp && hi == samples_.begin()) return hi->pose;
  const auto here = hi->stamp == stamp ? hi : std::prev(hi);
  const int piece = here->piece;
  auto first = here, last = here;
  while (first != samples_.begin() && std::prev(first)->piece == piece &&
         stamp - std::prev(first)->stamp <= window_) {
    --first;
  }
  while (std::next(last) != samples_.end() && std::next(last)->piece == piece &&
         std::next(last)->stamp - stamp <= window_) {
    ++last;
  }
  const auto n = std::distance(first, last) + 1;
  if (n < 3) {
    if (hi->stamp == stamp || hi->piece != piece) return here->pose;
    const double u =
        static_cast<double>(stamp - here->stamp) / static_cast<double>(hi->stamp - here->stamp);
    return interpolate(here->pose, hi->pose, u);
  }
  // Least-squares line s = a + b (t - stamp); the length at the stamp is a.
  double mt = 0.0, ms = 0.0;
  for (auto it = first; it != std::next(last); ++it) {
    mt += toSeconds(it->stamp - stamp);
    ms += it->s;
  }
  mt /= static_cast<double>(n);
  ms /= static_cast<double>(n);
  double stt = 0.0, sts = 0.0;
  for (auto it = first; it != std::next(last); ++it) {
    const double dt = toSeconds(it->stamp - stamp) - mt;
    stt += dt * dt;
    sts += dt * (it->s - ms);
  }
  double s = stt > 0.0 ? ms - (sts / stt) * mt : ms;
  s = std::clamp(s, first->s, last->s);
  // The pose on the path at length s: the first sample at or past it, or between two.
  auto at = std::lower_bound(first, std::next(last), s,
                             [](const Sample& x, double v) { return x.s < v; });
  if (at == std::next(last)) at = last;
  if (at->s <= s || at == first) return at->pose;
  const auto before = std::prev(at);
  const double u = (s - before->s) / (at->s - before->s);
  return {before->pose.x + u * (at->pose.x - before->pose.x),
          before->pose.y + u * (at->pose.y - before->pose.y),
          normalizeAngle(before->theta + u * (at->theta - before->theta))};
}

void OdometrySmoother::trimBefore(Time stamp) {
  while (samples_.size() >= 2 && samples_[1].stamp + window_ <= stamp) samples_.pop_front();
}

}  // namespace strata::slam
