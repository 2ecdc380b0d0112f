#include "laser_odom_perturb.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>
#include <vector>

#include "strata_perturb_schemas.h"

namespace strata::perturb {
namespace {

constexpr Time kRateWindow = kNanosPerSecond / 2;  // the turn rate is read over ~0.5 s

const char* const kCounterNames[] = {"scans_dropped", "beams_dropped", "beams_invalidated",
                                     "odom_dropped",  "odom_gaps",     "odom_jumps",
                                     "odom_resets",   "reordered"};

std::optional<Time> atOrOff(double seconds) {
  return seconds >= 0 ? std::optional<Time>(fromSeconds(seconds)) : std::nullopt;
}

}  // namespace

StageSpec LaserOdomPerturb::spec() {
  StageSpec s;
  s.type = "perturb.laser_odom";
  s.summary =
      "Perturbs a laser + odometry log (drops, beams, gaps, resets, delays, jitter, "
      "reordering, wheel slip, kidnap), seeded; the identity by default";
  s.inputs = {portSpec(kScan, true, "the log's scans"),
              portSpec(kOdom, false, "the log's odometry")};
  s.outputs = {portSpec(kScan, "the perturbed scans, in the order to be read"),
               portSpec(kOdom, "the perturbed odometry, in the order to be read")};
  s.params_schema = strata_schemas::perturb_laser_odom;
  s.check_params = &checkParams;
  return s;
}

StageSpec::ParamProblems LaserOdomPerturb::checkParams(const nlohmann::json& p) {
  StageSpec::ParamProblems problems;
  const auto slip = p.at("wheel_slip").get<std::vector<double>>();
  if (slip.size() == 2 && !(slip[0] > 0)) {
    problems.push_back({"wheel_slip", "the scale (first number) must be positive"});
  }
  if (slip.size() == 2 && !(slip[1] > 0)) {
    problems.push_back({"wheel_slip", "the track width (second number) must be positive"});
  }
  return problems;
}

void LaserOdomPerturb::configure(StageContext& ctx) {
  ctx_ = &ctx;
  scan_in_ = ctx.input(kScan);
  odom_in_ = ctx.input(kOdom);
  scan_out_ = ctx.output(kScan);
  odom_out_ = ctx.output(kOdom);
  const Params& p = ctx.params();
  for (const auto& [key, message] : checkParams(p.json())) {
    throw InputError("param '" + key + "': " + message);
  }
  const auto seed = static_cast<std::uint64_t>(p.get<std::int64_t>("seed"));
  for (int s = 0; s < kStreams; ++s) {
    std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                      static_cast<std::uint32_t>(s)};
    rng_[s].seed(seq);
  }
  keep_every_ = p.get<int>("keep_every_scan");
  decimation_ = p.get<int>("beam_decimation");
  count_jitter_ = p.get<double>("beam_count_jitter");
  invalid_ = p.get<double>("invalid_beam_fraction");
  gap_ = fromSeconds(p.get<double>("odom_gap"));
  turn_rate_ = p.get<double>("odom_turn_rate");
  spacing_ = fromSeconds(p.get<double>("odom_event_spacing"));
  jump_ = p.get<double>("odom_jump_turn");
  reset_at_ = atOrOff(p.get<double>("odom_reset_at"));
  delay_ = fromSeconds(p.get<double>("odom_delay"));
  scan_jitter_ = fromSeconds(p.get<double>("scan_stamp_jitter"));
  shuffle_ = fromSeconds(p.get<double>("shuffle_window"));
  const auto slip = p.get<std::vector<double>>("wheel_slip");
  slip_ = slip.at(0);
  track_ = slip.at(1);
  const auto kidnap = p.get<std::vector<double>>("kidnap");
  kidnap_at_ = atOrOff(kidnap.at(0));
  kidnap_dx_ = kidnap.at(1);
  kidnap_dy_ = kidnap.at(2);
  if (!odom_in_.connected()) {
    const std::pair<const char*, bool> odom_params[] = {
        {"odom_gap", gap_ > 0},      {"odom_jump_turn", jump_ > 0}, {"odom_reset_at", !!reset_at_},
        {"odom_delay", delay_ != 0}, {"wheel_slip", slip_ != 1.0},  {"kidnap", !!kidnap_at_}};
    for (const auto& [key, set] : odom_params) {
      if (set)
        throw InputError("param '" + std::string(key) +
                         "' perturbs odometry, but input "
                         "'odom' is not wired");
    }
  }
  for (int c = 0; c < kCounts; ++c) counts_[c] = &ctx.counter(kCounterNames[c]);
}

double LaserOdomPerturb::uniform(Stream s) {
  return static_cast<double>(rng_[s]() >> 11) * 0x1.0p-53;
}

std::uint64_t LaserOdomPerturb::uniformInt(Stream s, std::uint64_t n) {
  return std::min(n, static_cast<std::uint64_t>(uniform(s) * static_cast<double>(n + 1)));
}

void LaserOdomPerturb::process(const Input& input) {
  if (const Ptr<msg::LaserScan> scan = input.get(scan_in_)) {
    if (Ptr<msg::LaserScan> out = perturbScan(scan)) pass(std::move(out), true);
  } else if (const Ptr<msg::Odometry> odom = input.get(odom_in_)) {
    if (Ptr<msg::Odometry> out = perturbOdom(odom)) pass(std::move(out), false);
  }
}

Ptr<msg::LaserScan> LaserOdomPerturb::perturbScan(const Ptr<msg::LaserScan>& in) {
  if (!first_scan_) first_scan_ = in->header.stamp;
  if (scans_in_++ % keep_every_ != 0) {
    counts_[kScansDropped]->add();
    return nullptr;
  }
  if (decimation_ == 1 && count_jitter_ == 0 && invalid_ == 0 && scan_jitter_ == 0) return in;
  auto s = std::make_shared<msg::LaserScan>(*in);
  const bool intensities = s->intensities.size() == s->ranges.size();
  if (decimation_ > 1) {
    std::size_t n = 0;
    for (std::size_t i = 0; i < s->ranges.size(); i += static_cast<std::size_t>(decimation_)) {
      s->ranges[n] = s->ranges[i];
      if (intensities) s->intensities[n] = s->intensities[i];
      ++n;
    }
    counts_[kBeamsDropped]->add(static_cast<std::int64_t>(s->ranges.size() - n));
    s->ranges.resize(n);
    if (intensities) s->intensities.resize(n);
    s->angle_increment *= static_cast<float>(decimation_);
    s->time_increment *= static_cast<float>(decimation_);
  }
  if (count_jitter_ > 0) {
    const auto most = static_cast<std::uint64_t>(std::floor(count_jitter_ * s->ranges.size()));
    const std::uint64_t drop = uniformInt(kBeamJitter, most);
    const std::uint64_t head = uniformInt(kBeamJitter, drop);
    auto cut = [&](std::vector<float>& v) {
      v.erase(v.end() - static_cast<std::ptrdiff_t>(drop - head), v.end());
      v.erase(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(head));
    };
    cut(s->ranges);
    if (intensities) cut(s->intensities);
    s->angle_min += static_cast<float>(head) * s->angle_increment;
    counts_[kBeamsDropped]->add(static_cast<std::int64_t>(drop));
  }
  if (invalid_ > 0) {
    const std::size_t n = s->ranges.size();
    const auto m = static_cast<std::size_t>(std::lround(invalid_ * static_cast<double>(n)));
    std::vector<std::size_t> beams(n);
    std::iota(beams.begin(), beams.end(), 0);
    for (std::size_t k = 0; k < m; ++k) {  // a partial Fisher-Yates shuffle: m distinct beams
      std::swap(beams[k], beams[k + uniformInt(kInvalid, n - 1 - k)]);
      const bool coin = (rng_[kInvalid]() >> 63) != 0;
      float& r = s->ranges[beams[k]];
      if (k < m / 2) {
        r = coin ? s->range_max : s->range_max * 1.01f;
      } else {
        r = coin ? std::numeric_limits<float>::quiet_NaN() : 0.f;
      }
    }
    counts_[kBeamsInvalidated]->add(static_cast<std::int64_t>(m));
  }
  if (scan_jitter_ > 0) {
    s->header.stamp += static_cast<Time>(
        std::llround((2.0 * uniform(kStampJitter) - 1.0) * static_cast<double>(scan_jitter_)));
  }
  return s;
}

bool LaserOdomPerturb::inEvent(Time t, double theta) {
  if (gap_ <= 0 && jump_ <= 0) return false;
  const double before = history_.empty() ? theta : history_.back().heading;
  const double heading = history_.empty() ? theta : before + normalizeAngle(theta - last_theta_);
  last_theta_ = theta;
  history_.push_back({t, heading});
  while (history_.size() > 1 && history_[1].t <= t - kRateWindow) history_.pop_front();
  const Heading& ref = history_.front();
  const bool turning = t - ref.t >= kRateWindow &&
                       std::abs(heading - ref.heading) / toSeconds(t - ref.t) > turn_rate_;
  if (!in_event_ && turning && t - *first_odom_ >= spacing_ / 2 &&
      (!event_start_ || t - *event_start_ >= spacing_)) {
    in_event_ = true;
    event_start_ = t;
    event_heading_ = before;
    ++events_;
    if (gap_ > 0) counts_[kOdomGaps]->add();
    if (jump_ > 0) counts_[kOdomJumps]->add();
  }
  if (!in_event_) return false;
  in_event_ = t - *event_start_ < gap_ || (turning && std::abs(heading - event_heading_) < jump_);
  return in_event_;
}

Ptr<msg::Odometry> LaserOdomPerturb::perturbOdom(const Ptr<msg::Odometry>& in) {
  const Time t = in->header.stamp;
  const bool first = !first_odom_;
  if (first) first_odom_ = t;
  ++odom_read_;
  Pose2d pose = in->pose;
  double vx = in->vx, wz = in->wz;
  bool changed = false;
  if (slip_ != 1.0) {
    // A differential drive whose right wheel reads slip_ times its distance.
    auto wheels = [this](double forward, double turn, double& f, double& w) {
      const double l = forward - turn * track_ / 2, r = (forward + turn * track_ / 2) * slip_;
      f = (l + r) / 2;
      w = (r - l) / track_;
    };
    if (first) {
      slipped_ = in->pose;
    } else {
      const Pose2d inc = prev_true_.inverse() * in->pose;
      double ds = 0, dtheta = 0;
      wheels(inc.x, inc.theta, ds, dtheta);
      slipped_ = slipped_ * Pose2d{ds, inc.y, dtheta};
    }
    prev_true_ = in->pose;
    pose = slipped_;
    wheels(in->vx, in->wz, vx, wz);
    changed = true;
  }
  if (kidnap_at_ && first_scan_ && t >= *first_scan_ + *kidnap_at_) {
    if (!kidnap_offset_) {
      const double c = std::cos(pose.theta), s = std::sin(pose.theta);
      kidnap_offset_ =
          Eigen::Vector2d(c * kidnap_dx_ - s * kidnap_dy_, s * kidnap_dx_ + c * kidnap_dy_);
    }
    pose.x -= kidnap_offset_->x();
    pose.y -= kidnap_offset_->y();
    changed = true;
  }
  if (reset_at_ && t - *first_odom_ >= *reset_at_) {
    if (!origin_inv_) {
      origin_inv_ = pose.inverse();
      counts_[kOdomResets]->add();
      pose = Pose2d{};
    } else {
      pose = *origin_inv_ * pose;
    }
    changed = true;
  }
  if (inEvent(t, in->pose.theta)) {
    counts_[kOdomDropped]->add();
    return nullptr;
  }
  if (!changed && delay_ == 0) return in;
  auto o = std::make_shared<msg::Odometry>(*in);
  o->header.stamp += delay_;
  o->pose = pose;
  o->vx = vx;
  o->wz = wz;
  return o;
}

void LaserOdomPerturb::pass(MessagePtr message, bool scan) {
  if (shuffle_ <= 0) return send({std::move(message), scan});
  const Time stamp = message->header.stamp;
  max_stamp_ = max_stamp_ ? std::max(*max_stamp_, stamp) : stamp;
  const auto jitter = static_cast<Time>(uniform(kShuffle) * static_cast<double>(shuffle_));
  held_.emplace(std::make_pair(*max_stamp_ + jitter, seq_++), Held{std::move(message), scan});
  release(*max_stamp_);
}

void LaserOdomPerturb::release(Time upto) {
  while (!held_.empty() && held_.begin()->first.first <= upto) {
    const std::uint64_t seq = held_.begin()->first.second;
    if (released_any_ && seq < max_released_) {
      counts_[kReordered]->add();
    } else {
      max_released_ = seq;
    }
    released_any_ = true;
    send(held_.begin()->second);
    held_.erase(held_.begin());
  }
}

void LaserOdomPerturb::send(const Held& h) {
  if (h.scan) {
    ++scans_out_;
    scan_out_.emit(std::static_pointer_cast<const msg::LaserScan>(h.message));
  } else {
    ++odom_sent_;
    odom_out_.emit(std::static_pointer_cast<const msg::Odometry>(h.message));
  }
}

void LaserOdomPerturb::finish() {
  if (ctx_ == nullptr) return;
  release(std::numeric_limits<Time>::max());
  auto n = [this](Count c) { return counts_[c]->value(); };
  ctx_->log().info(
      "scans {} in, {} out ({} dropped; {} beams dropped, {} invalidated); odometry {} in, {} "
      "out ({} dropped in {} gaps and {} jumps; {} resets{}); {} messages reordered",
      scans_in_, scans_out_, n(kScansDropped), n(kBeamsDropped), n(kBeamsInvalidated), odom_read_,
      odom_sent_, n(kOdomDropped), n(kOdomGaps), n(kOdomJumps), n(kOdomResets),
      kidnap_offset_ ? "; kidnapped" : "", n(kReordered));
  if ((gap_ > 0 || jump_ > 0) && events_ == 0) {
    ctx_->log().warn(
        "odom_gap / odom_jump_turn set, but no turn above odom_turn_rate {} rad/s "
        "came late enough in the odometry: nothing was removed",
        turn_rate_);
  }
}

}  // namespace strata::perturb
