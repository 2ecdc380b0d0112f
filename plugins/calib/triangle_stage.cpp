#include "triangle_stage.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "calib_text.h"
#include "strata/error.h"
#include "strata/formats/atomic_file.h"
#include "strata/formats/calibration_yaml.h"
#include "strata_calib_schemas.h"

namespace strata::calib {

namespace {

// Columns: the optical frame's axes (x right, y down, z forward) in the body frame (x forward,
// y left, z up).
Eigen::Matrix3d bodyToOptical() {
  Eigen::Matrix3d r;
  r << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  return r;
}

// An image as 8-bit grey (a view when it is mono8); `which` names it in the error.
cv::Mat greyOf(const msg::Image& img, const char* which = "left") {
  const int w = static_cast<int>(img.width), h = static_cast<int>(img.height);
  auto* data = const_cast<std::uint8_t*>(img.data.data());
  if (img.encoding == "mono8") return cv::Mat(h, w, CV_8UC1, data, img.step);
  cv::Mat grey;
  if (img.encoding == "rgb8") {
    cv::cvtColor(cv::Mat(h, w, CV_8UC3, data, img.step), grey, cv::COLOR_RGB2GRAY);
  } else if (img.encoding == "bgr8") {
    cv::cvtColor(cv::Mat(h, w, CV_8UC3, data, img.step), grey, cv::COLOR_BGR2GRAY);
  } else {
    throw RuntimeError(std::string("stereo frame: ") + which + " image has encoding '" +
                       img.encoding + "', expected mono8, rgb8 or bgr8");
  }
  return grey;
}

// Pixel of laser point p under extrinsics e; NaN when behind the camera.
Eigen::Vector2d project(const Extrinsics& e, const Intrinsics& k, const Eigen::Vector3d& p) {
  const Eigen::Vector3d c = e.R * p + e.t;
  if (c.z() <= 1e-6) return Eigen::Vector2d::Constant(NAN);
  return {k.fx * c.x() / c.z() + k.cx, k.fy * c.y() / c.z() + k.cy};
}

void drawLine(cv::Mat& img, const ImageLine& l, const cv::Scalar& colour) {
  cv::line(img, cv::Point2d(l.from.x(), l.from.y()), cv::Point2d(l.to.x(), l.to.y()), colour, 1,
           cv::LINE_AA);
}

void drawPoint(cv::Mat& img, const Eigen::Vector2d& p, const cv::Scalar& colour) {
  if (!p.allFinite()) return;
  cv::circle(img, cv::Point2d(p.x(), p.y()), 4, colour, 1, cv::LINE_AA);
}

}  // namespace

Eigen::Isometry3d laserToCameraFromPose(const std::vector<double>& v) {
  if (v.size() != 6) throw InputError("a camera pose is [x, y, z, roll, pitch, yaw]: 6 numbers");
  const Eigen::Matrix3d body =
      (Eigen::AngleAxisd(v[5] / detail::kRadToDeg, Eigen::Vector3d::UnitZ()) *
       Eigen::AngleAxisd(v[4] / detail::kRadToDeg, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(v[3] / detail::kRadToDeg, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = body * bodyToOptical();
  t.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
  return t;
}

std::vector<double> poseFromLaserToCamera(const Eigen::Isometry3d& t) {
  const Eigen::Matrix3d body = t.linear() * bodyToOptical().transpose();
  // Z-Y-X Euler angles of body = Rz(yaw) Ry(pitch) Rx(roll).
  const double pitch = std::asin(std::clamp(-body(2, 0), -1.0, 1.0));
  const double roll = std::atan2(body(2, 1), body(2, 2));
  const double yaw = std::atan2(body(1, 0), body(0, 0));
  const Eigen::Vector3d p = t.translation();
  return {p.x(),
          p.y(),
          p.z(),
          roll * detail::kRadToDeg,
          pitch * detail::kRadToDeg,
          yaw * detail::kRadToDeg};
}

StageSpec TriangleCalibrationStage::spec() {
  StageSpec s;
  s.type = "calib.triangle";
  s.summary =
      "Laser-camera extrinsics from a triangular board at N poses (paper section 2.3): laser "
      "segment ends, image edges, Levenberg-Marquardt";
  s.inputs = {
      portSpec(kScan, true, "scans; each board pose takes the one nearest its frame"),
      portSpec(kStereo, true,
               "one rectified stereo frame per board pose (left image: eq. (7); right: the "
               "stereo term)"),
  };
  s.params_schema = strata_schemas::calib_triangle;
  return s;
}

void TriangleCalibrationStage::configure(StageContext& ctx) {
  ctx_ = &ctx;
  scan_in_ = ctx.input(kScan);
  stereo_in_ = ctx.input(kStereo);
  const Params& p = ctx.params();
  init_ = p.get<std::vector<double>>("init");
  if (!init_.empty() && init_.size() != 6) {
    throw InputError("param 'init': [x, y, z, roll, pitch, yaw] (metres, degrees), got " +
                     std::to_string(init_.size()) + " numbers");
  }
  max_scan_dt_ = fromSeconds(p.get<double>("max_scan_dt"));
  edges_.apex = p.get<std::string>("apex") == "down" ? ApexDirection::kDown : ApexDirection::kUp;
  laser_.min_range = p.get<double>("min_range");
  laser_.max_range = p.get<double>("max_range");
  laser_.min_points = p.get<int>("min_points");
  laser_.max_line_residual = p.get<double>("max_line_residual");
  solver_.loss_scale = p.get<double>("loss_scale");
  solver_.use_right_image = p.get<bool>("use_right_image");
  for (const std::string& problem : {checkOptions(laser_), checkOptions(edges_)}) {
    if (!problem.empty()) throw InputError("params: " + problem);
  }
  auto output = [&](const char* key) {
    const std::string v = p.get<std::string>(key);
    return v.empty() ? std::filesystem::path() : ctx.outputPath(v);
  };
  path_ = output("path");
  report_ = output("report");
  pictures_ = output("pictures");
  ctx.counter("poses_used");
  ctx.counter("poses_skipped");
  ctx.counter("poses_without_right_edges");
}

void TriangleCalibrationStage::process(const Input& input) {
  if (Ptr<msg::LaserScan> s = input.get(scan_in_)) scans_.push_back(std::move(s));
  if (Ptr<msg::StereoFrame> f = input.get(stereo_in_)) frames_.push_back(std::move(f));
}

void TriangleCalibrationStage::finish() {
  if (ctx_ == nullptr) return;
  if (frames_.empty())
    throw InputError("no stereo frame received: no board pose to calibrate from");
  const msg::StereoCalibration& stereo = frames_.front()->calibration;
  const Intrinsics& k = stereo.left;
  const Eigen::Isometry3d init_pose =
      init_.empty() ? stereo.laser_to_camera : laserToCameraFromPose(init_);
  const Extrinsics init = fromLaserToCamera(init_pose);

  std::vector<PoseObservation> observations;
  std::vector<int> observation_frame;  // frame index of each observation
  std::vector<std::optional<BoardEdges>> edges(frames_.size());
  std::vector<std::optional<BoardSegment>> segments(frames_.size());
  nlohmann::json poses = nlohmann::json::array();
  for (std::size_t i = 0; i < frames_.size(); ++i) {
    const msg::StereoFrame& f = *frames_[i];
    nlohmann::json pose = {{"index", i}, {"stamp", toSeconds(f.header.stamp)}};
    std::string reason;
    // The scan nearest the frame.
    const msg::LaserScan* scan = nullptr;
    Time best = max_scan_dt_ + 1;
    for (const auto& s : scans_) {
      const Time dt = std::abs(s->header.stamp - f.header.stamp);
      if (dt < best) {
        best = dt;
        scan = s.get();
      }
    }
    if (scan == nullptr || best > max_scan_dt_) {
      reason = "no scan within " + std::to_string(toSeconds(max_scan_dt_)) + " s of the frame";
    } else if (!(segments[i] = extractBoardSegment(*scan, laser_, &reason))) {
      reason = "laser: " + reason;
    } else if (!(edges[i] = detectBoardEdges(greyOf(f.left), edges_, &reason))) {
      reason = "image: " + reason;
    }
    if (!reason.empty()) {
      ctx_->counter("poses_skipped").add();
      ctx_->log().warn("board pose {} (frame at {:.3f} s) skipped: {}", i,
                       toSeconds(f.header.stamp), reason);
      pose["used"] = false;
      pose["reason"] = reason;
    } else {
      PoseObservation o;
      o.e = Eigen::Vector3d(segments[i]->e.x(), segments[i]->e.y(), 0.0);
      o.f = Eigen::Vector3d(segments[i]->f.x(), segments[i]->f.y(), 0.0);
      o.l_ab = edges[i]->ab.abc;
      o.l_ac = edges[i]->ac.abc;
      o.e_span = Eigen::Vector3d(segments[i]->e_span.x(), segments[i]->e_span.y(), 0.0);
      o.f_span = Eigen::Vector3d(segments[i]->f_span.x(), segments[i]->f_span.y(), 0.0);
      o.line_cov = segments[i]->line_cov;
      if (solver_.use_right_image) {
        std::string why;
        std::optional<BoardEdges> right;
        if (f.right.width == 0 || f.right.height == 0)
          why = "the frame has no right image";
        else
          right = detectBoardEdges(greyOf(f.right, "right"), edges_, &why);
        if (right) {
          o.has_right = true;
          o.r_ab = right->ab.abc;
          o.r_ac = right->ac.abc;
        } else {
          ctx_->counter("poses_without_right_edges").add();
          ctx_->log().warn("board pose {} (frame at {:.3f} s): no edges in the right image ({}); "
                           "eq. (7) alone for it", i, toSeconds(f.header.stamp), why);
          pose["right_image"] = why;
        }
      }
      observations.push_back(o);
      observation_frame.push_back(static_cast<int>(i));
      pose["used"] = true;
      pose["laser_points"] = segments[i]->points;
      pose["e"] = {o.e.x(), o.e.y()};
      pose["f"] = {o.f.x(), o.f.y()};
    }
    poses.push_back(pose);
  }

  const CalibrationResult r = calibrateTriangle(observations, k, init, solver_, stereo.baseline);
  const bool ok = r.status == CalibrationStatus::kOk;
  double sum2 = 0.0;
  int n = 0;
  for (std::size_t j = 0; j < r.residuals.size(); ++j) {
    nlohmann::json& pose = poses[static_cast<std::size_t>(observation_frame[j])];
    if (!r.residuals[j].used) {
      pose["used"] = false;
      pose["reason"] = "not usable by the solver (E, F or a line degenerate, or behind the camera)";
      continue;
    }
    ctx_->counter("poses_used").add();
    pose["residual_px"] = {r.residuals[j].ab, r.residuals[j].ac};
    if (std::isfinite(r.residuals[j].right_ab))
      pose["right_residual_px"] = {r.residuals[j].right_ab, r.residuals[j].right_ac};
    sum2 += r.residuals[j].ab * r.residuals[j].ab + r.residuals[j].ac * r.residuals[j].ac;
    n += 2;
  }
  const double rms = n > 0 ? std::sqrt(sum2 / n) : NAN;
  const Eigen::Isometry3d estimate = toLaserToCamera(r.estimate);
  nlohmann::json report = {{"status", ok ? "ok" : "refused"},
                           {"message", r.message},
                           {"poses", poses},
                           {"used_poses", r.used_poses},
                           {"init", poseFromLaserToCamera(init_pose)},
                           {"partial", ctx_->partial()}};
  if (ok) {
    report["estimate"] = poseFromLaserToCamera(estimate);
    report["estimate_units"] =
        "[x, y, z] m, [roll, pitch, yaw] deg: the camera body in the laser frame";
    report["position_sigma_m"] = {r.position_sigma.x(), r.position_sigma.y(), r.position_sigma.z()};
    report["rotation_sigma_deg"] = {r.rotation_sigma_deg.x(), r.rotation_sigma_deg.y(),
                                    r.rotation_sigma_deg.z()};
    report["residual_rms_px"] = rms;
    report["stereo_poses"] = r.stereo_poses;
    report["weighted_residual_sigma"] = r.residual_sigma;
    report["edge_sigma_px"] = r.edge_sigma_px;
    if (r.stereo_poses > 0) report["right_residual_rms_px"] = r.right_rms_px;
    report["iterations"] = r.iterations;
    report["converged"] = r.converged;
  }
  if (!report_.empty()) {
    formats::AtomicFile file(report_);
    file.write(report.dump(2) + "\n");
    file.commit();
  }
  ctx_->metric("used_poses", r.used_poses);
  ctx_->metric("skipped_poses", static_cast<double>(frames_.size()) - r.used_poses);
  if (!ok) throw InputError("calibration refused: " + r.message);

  ctx_->metric("residual_rms_px", rms);
  ctx_->metric("position_sigma_m", r.position_sigma.maxCoeff());
  ctx_->metric("rotation_sigma_deg", r.rotation_sigma_deg.maxCoeff());
  const std::vector<double> e = poseFromLaserToCamera(estimate);
  ctx_->log().info(
      "{} of {} board poses used, residual {:.3f} px RMS; camera at ({:.4f}, {:.4f}, {:.4f}) m "
      "+- ({:.4f}, {:.4f}, {:.4f}), roll {:.3f} pitch {:.3f} yaw {:.3f} deg +- ({:.3f}, {:.3f}, "
      "{:.3f})",
      r.used_poses, frames_.size(), rms, e[0], e[1], e[2], r.position_sigma.x(),
      r.position_sigma.y(), r.position_sigma.z(), e[3], e[4], e[5], r.rotation_sigma_deg.x(),
      r.rotation_sigma_deg.y(), r.rotation_sigma_deg.z());
  if (!path_.empty()) {
    msg::StereoCalibration out = stereo;
    out.laser_to_camera = estimate;
    char comment[256];
    std::snprintf(comment, sizeof comment,
                  "strata calibrate (calib.triangle): %d board poses, residual %.3f px RMS",
                  r.used_poses, rms);
    formats::saveCalibration(path_, out, comment);
    ctx_->log().info("wrote {}", path_.string());
  }
  if (!pictures_.empty()) {
    std::filesystem::create_directories(pictures_);
    for (std::size_t i = 0; i < frames_.size(); ++i) {
      cv::Mat colour;
      cv::cvtColor(greyOf(frames_[i]->left), colour, cv::COLOR_GRAY2BGR);
      if (edges[i]) {
        drawLine(colour, edges[i]->ab, {0, 220, 255});
        drawLine(colour, edges[i]->ac, {0, 220, 255});
      }
      if (segments[i]) {
        for (const Eigen::Vector2d& q : {segments[i]->e, segments[i]->f}) {
          const Eigen::Vector3d p(q.x(), q.y(), 0.0);
          drawPoint(colour, project(init, k, p), {0, 0, 255});
          drawPoint(colour, project(r.estimate, k, p), {0, 200, 0});
        }
      }
      char name[32];
      std::snprintf(name, sizeof name, "pose_%03zu.png", i);
      cv::imwrite((pictures_ / name).string(), colour);
    }
  }
}

}  // namespace strata::calib
