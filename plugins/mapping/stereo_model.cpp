#include "stereo_model.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <unordered_map>

#include "strata/depth_image.h"
#include "strata/error.h"


namespace strata::mapping {
std::string checkDepthImage(const msg::DepthImage& image) {
  std::string problem = msg::depthImageProblem(image);
  if (problem.empty() && !(image.calibration.baseline > 0.0)) {
    problem = "calibration has a non-positive baseline";
  }
  return problem;
}

bool usableDepthFrame(const msg::DepthImage& image, spdlog::logger& log, Counter& bad) {
  const std::string problem = checkDepthImage(image);
  if (problem.empty()) return true;
  if (bad.value() == 0) {
    log.warn("depth frame at {:.6f} s skipped: {}", toSeconds(image.header.stamp), problem);
  }
  bad.add();
  return false;
}

std::vector<StereoPoint> projectDepth(const msg::DepthImage& image, const StereoModel& model) {
  const msg::CameraIntrinsics& k = image.intrinsics;
  const Eigen::Matrix3d r = image.calibration.laser_to_camera.linear();
  const Eigen::Vector3d t = image.calibration.laser_to_camera.translation();
  // Disparity noise is in pixels of the matched (full-resolution) pair; see the header.
  const double focal = image.calibration.left.fx > 0.0 ? image.calibration.left.fx : k.fx;
  const double baseline = image.calibration.baseline;
  std::vector<StereoPoint> points;
  points.reserve(image.depth.size() / 4);
  std::vector<double> column_bearing(image.width);
  for (std::uint32_t u = 0; u < image.width; ++u) {
    const Eigen::Vector3d ray = r * Eigen::Vector3d((u - k.cx) / k.fx, 0.0, 1.0);
    column_bearing[u] = std::atan2(ray.y(), ray.x());
  }
  for (std::uint32_t v = 0; v < image.height; ++v) {
    for (std::uint32_t u = 0; u < image.width; ++u) {
      const double z = image.at(u, v);
      if (!std::isfinite(z) || z <= 0.0) continue;
      if (model.max_depth > 0.0 && z > model.max_depth) continue;
      const Eigen::Vector3d ray((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
      const Eigen::Vector3d ray_laser = r * ray;  // per metre of depth, in the laser frame
      const double planar = ray_laser.head<2>().norm();
      StereoPoint p;
      p.point3 = t + z * ray_laser;
      p.origin3 = t;
      p.xy = p.point3.head<2>();
      p.origin = t.head<2>();
      p.depth = z;
      p.near_depth = z;
      p.column_bearing = column_bearing[u];
      for (std::uint32_t nv = v > 0 ? v - 1 : 0; nv <= std::min(v + 1, image.height - 1); ++nv) {
        for (std::uint32_t nu = u > 0 ? u - 1 : 0; nu <= std::min(u + 1, image.width - 1); ++nu) {
          const double n = image.at(nu, nv);
          if (std::isfinite(n) && n > 0.0) p.near_depth = std::min(p.near_depth, n);
        }
      }
      p.sigma = depthSigma(z, model.disparity_sigma, focal, baseline);
      p.sigma_plane = p.sigma * planar;
      points.push_back(p);
    }
  }
  return points;
}

bool beyondLaserReturn(const StereoPoint& p, const msg::LaserScan& scan, double bound_sigmas) {
  const double inc = scan.angle_increment;
  const long beams = static_cast<long>(scan.ranges.size());
  const double bearing = std::atan2(p.xy.y(), p.xy.x());
  const long beam =
      inc != 0.0 ? static_cast<long>(std::floor((bearing - scan.angle_min) / inc + 0.5)) : 0;
  if (beam < 0 || beam >= beams || !scan.valid(static_cast<std::size_t>(beam))) return false;
  return p.xy.norm() > scan.ranges[static_cast<std::size_t>(beam)] + bound_sigmas * p.sigma_plane;
}

void RecentScans::configure(const Params& p) {
  max_dt_ = fromSeconds(p.get<double>("max_scan_dt"));
  history_ = fromSeconds(p.get<double>("scan_history"));
  if (history_ < max_dt_) throw InputError("param 'scan_history' must be at least 'max_scan_dt'");
}

void stereoParamsFrom(const Params& p, StereoModel* model, BeamFilterOptions* filter) {
  model->disparity_sigma = p.get<double>("disparity_sigma");
  model->bound_sigmas = p.get<double>("bound_sigmas");
  model->max_depth = p.get<double>("max_depth");
  const auto q = p.get<std::vector<double>>("beam_quantiles");
  if (q.size() != 2 || !(q[0] >= 0.0) || !(q[1] <= 1.0) || !(q[0] < q[1])) {
    throw InputError(
        "param 'beam_quantiles' must be [lo, hi] with 0 <= lo < hi <= 1 (the paper's [0.25, "
        "0.75])");
  }
  filter->q_lo = q[0];
  filter->q_hi = q[1];
  filter->min_group = static_cast<std::size_t>(p.get<int>("min_group"));
  filter->bound_sigmas = model->bound_sigmas;
  filter->laser_explains = p.get<bool>("laser_explains");
  filter->laser_range_sigma = p.get<double>("laser_range_sigma");
}

void RecentScans::add(Ptr<msg::LaserScan> scan) {
  const Time newest = scan->header.stamp;
  scans_.push_back(std::move(scan));
  // Keep the recent past only; the newest scan always stays.
  while (scans_.size() > 1 && scans_.front()->header.stamp < newest - history_) scans_.pop_front();
}

const msg::LaserScan* RecentScans::nearest(Time stamp) const {
  const msg::LaserScan* best = nullptr;
  Time best_dt = 0;
  for (const Ptr<msg::LaserScan>& s : scans_) {
    const Time dt = std::llabs(s->header.stamp - stamp);
    if (best == nullptr || dt < best_dt) {
      best = s.get();
      best_dt = dt;
    }
  }
  return best != nullptr && best_dt <= max_dt_ ? best : nullptr;
}

double quantile(std::vector<double>* values, double q) {
  if (values->empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(values->begin(), values->end());
  const double h = std::clamp(q, 0.0, 1.0) * static_cast<double>(values->size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, values->size() - 1);
  return (*values)[lo] + (h - static_cast<double>(lo)) * ((*values)[hi] - (*values)[lo]);
}

std::vector<StereoPoint> filterByLaserBeams(const std::vector<StereoPoint>& points,
                                            const msg::LaserScan& scan,
                                            const BeamFilterOptions& options,
                                            BeamFilterStats* stats) {
  BeamFilterStats local;
  BeamFilterStats& s = stats != nullptr ? *stats : local;
  const double inc = scan.angle_increment;
  const long beams = static_cast<long>(scan.ranges.size());
  const double laser_margin = options.bound_sigmas * options.laser_range_sigma;
  // Per point: its beam, and the beam's return when the laser explains the point (else NaN).
  std::vector<long> beam_of(points.size(), 0);
  // Per point: its camera column, the bin of the laser's angular step that its planar ray from
  // the camera's projected origin falls in (step 3 (d)).
  std::vector<long> column_of(points.size(), 0);
  std::vector<double> explained_by(points.size(), std::numeric_limits<double>::quiet_NaN());
  // (a) behind the laser return, (b) explained by it, and grouping by beam.
  std::unordered_map<long, std::vector<std::size_t>> groups;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const StereoPoint& p = points[i];
    const double bearing = std::atan2(p.xy.y(), p.xy.x());
    // A scan without an angular step has one beam: everything is one group.
    const long beam =
        inc != 0.0 ? static_cast<long>(std::floor((bearing - scan.angle_min) / inc + 0.5)) : 0;
    beam_of[i] = beam;
    const Eigen::Vector2d ray = p.xy - p.origin;
    const double column =
        std::isnan(p.column_bearing) ? std::atan2(ray.y(), ray.x()) : p.column_bearing;
    column_of[i] =
        inc != 0.0 ? static_cast<long>(std::floor((column - scan.angle_min) / inc + 0.5)) : 0;
    if (beam >= 0 && beam < beams && scan.valid(static_cast<std::size_t>(beam))) {
      const double ret = scan.ranges[static_cast<std::size_t>(beam)];
      const double margin = options.bound_sigmas * p.sigma_plane;
      const double r = p.xy.norm();
      if (r > ret + margin) {
        ++s.beyond_laser;
        continue;
      }
      if (options.laser_explains && r >= ret - margin) {
        explained_by[i] = ret;
        ++s.laser_explained;
      }
    }
    groups[beam].push_back(i);
  }
  // (d) Where each camera column's free evidence ends: the nearest band start of its points
  // (before the quantile filter), as a length along the planar ray from the camera's projected
  // origin. By column, not by laser beam: the points of one image column lie on one such ray,
  // and with the camera beside the laser (a calibration a few millimetres off is enough) they
  // would straddle two beams, leaving the far ones' beam without the near band that must stop
  // the clearing.
  std::unordered_map<long, double> free_until;
  for (const auto& [beam, members] : groups) {
    for (std::size_t i : members) {
      const StereoPoint& p = points[i];
      const double along = (p.xy - p.origin).norm() - p.xy.norm();  // ray length minus range
      const double band_start =
          !std::isnan(explained_by[i]) ? explained_by[i]
                                       : p.xy.norm() - options.bound_sigmas * p.sigma_plane;
      auto [it, fresh] = free_until.try_emplace(column_of[i], band_start + along);
      if (!fresh) it->second = std::min(it->second, band_start + along);
    }
  }
  for (auto& [column, until] : free_until) until = std::max(0.0, until);
  // (c) the quantile band of each group's planar ranges.
  std::vector<char> keep(points.size(), 0);
  std::vector<std::size_t> judged;
  std::vector<double> ranges, sorted;
  for (const auto& [beam, members] : groups) {
    judged.clear();
    for (std::size_t i : members) {
      if (!std::isnan(explained_by[i])) {
        keep[i] = 1;  // the laser's surface: not judged against the obstacles in front of it
      } else {
        judged.push_back(i);
      }
    }
    if (judged.size() < options.min_group) {
      for (std::size_t i : judged) keep[i] = 1;
      continue;
    }
    ranges.clear();
    for (std::size_t i : judged) ranges.push_back(points[i].xy.norm());
    sorted = ranges;
    const double lo = quantile(&sorted, options.q_lo);
    const double hi = quantile(&sorted, options.q_hi);
    for (std::size_t j = 0; j < judged.size(); ++j) {
      if (ranges[j] >= lo && ranges[j] <= hi) {
        keep[judged[j]] = 1;
      } else {
        ++s.quantile;
      }
    }
  }
  std::vector<StereoPoint> out;
  out.reserve(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!keep[i]) continue;
    StereoPoint p = points[i];
    p.free_until = free_until[column_of[i]];
    if (!std::isnan(explained_by[i])) {
      p.band_floor = explained_by[i];
      p.band_ceil = explained_by[i] + laser_margin;
    }
    out.push_back(p);
  }
  return out;
}

}  // namespace strata::mapping
