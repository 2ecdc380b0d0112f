#include "path.h"

#include <algorithm>
#include <cmath>

namespace strata::sim {

Trajectory::Trajectory(const PathConfig& path) {
  const auto& wp = path.waypoints;
  if (wp.size() < 2) return;
  double t = 0.0;
  Pose2d pose{wp[0].x(), wp[0].y(), std::atan2(wp[1].y() - wp[0].y(), wp[1].x() - wp[0].x())};
  for (std::size_t i = 1; i < wp.size(); ++i) {
    const Eigen::Vector2d d = wp[i] - Eigen::Vector2d(pose.x, pose.y);
    const double heading = std::atan2(d.y(), d.x());
    const double turn = normalizeAngle(heading - pose.theta);
    if (std::abs(turn) > 1e-12) {
      const double dt = std::abs(turn) / path.turn_rate;
      segments_.push_back({t, t + dt, pose, 0.0, std::copysign(path.turn_rate, turn)});
      t += dt;
      pose.theta = heading;
    }
    const double dist = d.norm();
    const double dt = dist / path.speed;
    segments_.push_back({t, t + dt, pose, path.speed, 0.0});
    t += dt;
    pose.x = wp[i].x();
    pose.y = wp[i].y();
  }
}

Pose2d Trajectory::at(double t) const {
  if (segments_.empty()) return {};
  t = std::clamp(t, 0.0, duration());
  // The first segment that ends at or after t (segments are few: a linear search is enough).
  auto it =
      std::find_if(segments_.begin(), segments_.end(), [t](const Segment& s) { return s.t1 >= t; });
  if (it == segments_.end()) it = segments_.end() - 1;
  const double dt = t - it->t0;
  const Pose2d& s = it->start;
  return {s.x + std::cos(s.theta) * it->v * dt, s.y + std::sin(s.theta) * it->v * dt,
          normalizeAngle(s.theta + it->w * dt)};
}

std::vector<double> Trajectory::sampleTimes(double rate_hz) const {
  std::vector<double> out;
  const double end = duration();
  for (std::int64_t k = 0;; ++k) {
    const double t = static_cast<double>(k) / rate_hz;
    if (t > end + 1e-9) break;
    out.push_back(t);
  }
  return out;
}

double Gaussian::uniform() {
  // 53 random bits, offset by half a step so that 0 (log(0)) never comes out.
  return (static_cast<double>(rng_() >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

double Gaussian::operator()() {
  if (have_spare_) {
    have_spare_ = false;
    return spare_;
  }
  // Marsaglia's polar form of the Box-Muller transform (Marsaglia and Bray, "A convenient
  // method for generating normal variables", SIAM Review 1964): no trigonometry.
  double x, y, s;
  do {
    x = 2.0 * uniform() - 1.0;
    y = 2.0 * uniform() - 1.0;
    s = x * x + y * y;
  } while (s >= 1.0 || s == 0.0);
  const double f = std::sqrt(-2.0 * std::log(s) / s);
  spare_ = y * f;
  have_spare_ = true;
  return x * f;
}

OdometryModel::OdometryModel(const OdometryNoise& noise, const Pose2d& start, std::uint64_t seed)
    : noise_(noise), last_truth_(start), odom_(start), gauss_(seed) {}

const Pose2d& OdometryModel::step(const Pose2d& truth) {
  const Pose2d rel = last_truth_.inverse() * truth;
  last_truth_ = truth;
  const double ds = std::hypot(rel.x, rel.y);
  // Both draws are made every step, so the random stream does not depend on the motion.
  const double e_trans = gauss_() * noise_.trans_sigma * std::sqrt(ds);
  const double e_rot =
      gauss_() * std::sqrt(noise_.rot_sigma * noise_.rot_sigma * std::abs(rel.theta) +
                           noise_.drift * noise_.drift * ds);
  const double scale = ds > 0.0 ? (ds + e_trans) / ds : 1.0;
  odom_ = odom_ * Pose2d{rel.x * scale, rel.y * scale, rel.theta + e_rot};
  return odom_;
}

std::uint64_t mixSeed(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t z = seed + 0x9e3779b97f4a7c15ull * (stream + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

}  // namespace strata::sim
