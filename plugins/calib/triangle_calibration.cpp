#include "triangle_calibration.h"
#include "calib_text.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/SVD>
#include <algorithm>
#include <cstdio>
#include <limits>
#include <memory>

namespace strata::calib {
namespace {

constexpr double kDeg = detail::kRadToDeg;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
using detail::format;

Eigen::Matrix3d expRotation(const double* delta) {
  const Eigen::Vector3d w(delta[0], delta[1], delta[2]);
  const double angle = w.norm();
  if (angle < 1e-15) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
}

// Eq. (6)/(7) for one end: the signed distance (px) of the projection of laser point `p` to the
// normalised image line `l`, with the camera pose in the laser frame given as position c and
// orientation Exp(delta) R_ref: X_C = R_ref^T Exp(-delta) (p - c).
struct EdgeDistance {
  EdgeDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& l, const Eigen::Matrix3d& r_ref,
               const Intrinsics& k)
      : p_(p), l_(l), laser_to_optical_(r_ref.transpose()), k_(k) {}

  template <typename T>
  bool operator()(const T* delta, const T* c, T* residual) const {
    const T d[3] = {T(p_.x()) - c[0], T(p_.y()) - c[1], T(p_.z()) - c[2]};
    const T minus_delta[3] = {-delta[0], -delta[1], -delta[2]};
    T q[3];
    ceres::AngleAxisRotatePoint(minus_delta, d, q);
    T x[3];
    for (int i = 0; i < 3; ++i)
      x[i] = laser_to_optical_(i, 0) * q[0] + laser_to_optical_(i, 1) * q[1] +
             laser_to_optical_(i, 2) * q[2];
    if (!(x[2] > T(1e-6))) return false;  // behind the camera: not a usable step
    const T u = k_.fx * x[0] / x[2] + k_.cx;
    const T v = k_.fy * x[1] / x[2] + k_.cy;
    residual[0] = l_.x() * u + l_.y() * v + l_.z();
    return true;
  }

 private:
  Eigen::Vector3d p_, l_;
  Eigen::Matrix3d laser_to_optical_;
  Intrinsics k_;
};

struct Usable {
  int index;  // in the input
  PoseObservation pose;
};

// The camera's pose in the laser frame, as the solver holds it.
struct State {
  Eigen::Matrix3d r_ref = Eigen::Matrix3d::Identity();
  double delta[3] = {0, 0, 0};
  double c[3] = {0, 0, 0};

  Extrinsics extrinsics() const {
    const Eigen::Matrix3d r_lc = expRotation(delta) * r_ref;
    Extrinsics e;
    e.R = r_lc.transpose();
    e.t = -e.R * Eigen::Vector3d(c[0], c[1], c[2]);
    return e;
  }
  void recentre() {
    r_ref = expRotation(delta) * r_ref;
    delta[0] = delta[1] = delta[2] = 0;
  }
};

// The residual blocks of all usable poses (E with l_AB, F with l_AC), owned by the problem.
struct Built {
  std::unique_ptr<ceres::Problem> problem;
  std::vector<ceres::CostFunction*> costs;  // owned by `problem`
};

Built build(const std::vector<Usable>& poses, const Intrinsics& k, State& s,
            const CalibrationOptions& o) {
  Built b;
  b.problem = std::make_unique<ceres::Problem>();
  for (const Usable& u : poses) {
    for (int end = 0; end < 2; ++end) {
      const Eigen::Vector3d& p = end == 0 ? u.pose.e : u.pose.f;
      const Eigen::Vector3d& l = end == 0 ? u.pose.l_ab : u.pose.l_ac;
      auto* cost = new ceres::AutoDiffCostFunction<EdgeDistance, 1, 3, 3>(
          new EdgeDistance(p, l, s.r_ref, k));
      ceres::LossFunction* loss = nullptr;
      if (o.loss == LossKind::kHuber) loss = new ceres::HuberLoss(o.loss_scale);
      if (o.loss == LossKind::kCauchy) loss = new ceres::CauchyLoss(o.loss_scale);
      b.problem->AddResidualBlock(cost, loss, s.delta, s.c);
      b.costs.push_back(cost);
    }
  }
  return b;
}

ceres::Solver::Summary solve(ceres::Problem& problem, const CalibrationOptions& o) {
  ceres::Solver::Options so;
  so.minimizer_type = ceres::TRUST_REGION;
  so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = o.max_iterations;
  so.function_tolerance = 1e-12;
  so.gradient_tolerance = 1e-12;
  so.parameter_tolerance = 1e-12;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  return summary;
}

const char* const kParamNames[6] = {
    "roll", "pitch", "yaw", "forward (x) position", "lateral (y) position", "height (z)"};

}  // namespace

double projectedDistance(const Extrinsics& e, const Intrinsics& k, const Eigen::Vector3d& p,
                         const Eigen::Vector3d& l) {
  const Eigen::Vector3d x = e.R * p + e.t;
  if (!(x.z() > 1e-6)) return kNaN;
  const double n = l.head<2>().norm();
  const double u = k.fx * x.x() / x.z() + k.cx, v = k.fy * x.y() / x.z() + k.cy;
  return (l.x() * u + l.y() * v + l.z()) / n;
}

Eigen::Isometry3d toLaserToCamera(const Extrinsics& e) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = e.R.transpose();
  t.translation() = -e.R.transpose() * e.t;
  return t;
}

Extrinsics fromLaserToCamera(const Eigen::Isometry3d& laser_to_camera) {
  Extrinsics e;
  e.R = laser_to_camera.linear().transpose();
  e.t = -e.R * laser_to_camera.translation();
  return e;
}

CalibrationResult calibrateTriangle(const std::vector<PoseObservation>& poses, const Intrinsics& k,
                                    const Extrinsics& init, const CalibrationOptions& o) {
  CalibrationResult res;
  res.estimate = init;
  res.residuals.assign(poses.size(), PoseResidual{false, kNaN, kNaN});

  if (!(k.fx > 0 && k.fy > 0 && std::isfinite(k.cx) && std::isfinite(k.cy))) {
    res.status = CalibrationStatus::kFailed;
    res.message = "the intrinsics are not usable: fx and fy must be positive";
    return res;
  }
  if (!(o.loss_scale > 0) || o.max_iterations < 1 || !(o.observability_pixel_sigma > 0) ||
      !(o.max_position_sigma > 0) || !(o.max_rotation_sigma_deg > 0)) {
    res.status = CalibrationStatus::kFailed;
    res.message =
        "options: loss_scale, max_iterations, observability_pixel_sigma, "
        "max_position_sigma and max_rotation_sigma_deg must be positive";
    return res;
  }

  // 1. Usable poses.
  std::vector<Usable> usable;
  std::string skipped;
  int n_skipped = 0;
  auto skip = [&](std::size_t i, const char* why) {
    if (++n_skipped <= 3) skipped += format("%spose %zu: %s", skipped.empty() ? "" : "; ", i, why);
  };
  for (std::size_t i = 0; i < poses.size(); ++i) {
    PoseObservation p = poses[i];
    if (!p.e.allFinite() || !p.f.allFinite() || !p.l_ab.allFinite() || !p.l_ac.allFinite()) {
      skip(i, "not finite");
      continue;
    }
    if (std::abs(p.e.z()) > 1e-3 || std::abs(p.f.z()) > 1e-3) {
      skip(i, "E or F is not in the scan plane (z = 0)");
      continue;
    }
    if ((p.e - p.f).norm() < 0.01) {
      skip(i, "E and F coincide");
      continue;
    }
    const double nab = p.l_ab.head<2>().norm(), nac = p.l_ac.head<2>().norm();
    if (!(nab > 1e-12) || !(nac > 1e-12)) {
      skip(i, "an image line has a = b = 0");
      continue;
    }
    p.l_ab /= nab;
    p.l_ac /= nac;
    if (!((init.R * p.e + init.t).z() > 0.05) || !((init.R * p.f + init.t).z() > 0.05)) {
      skip(i, "E or F is not in front of the camera at the initial guess");
      continue;
    }
    usable.push_back({static_cast<int>(i), p});
  }
  const int n = static_cast<int>(usable.size());
  res.used_poses = n;
  if (n < 3) {
    res.status = CalibrationStatus::kTooFewPoses;
    res.message = format(
        "3 usable board poses are needed (2 equations each for 6 unknowns), got "
        "%d of %zu",
        n, poses.size());
    if (!skipped.empty()) res.message += " (" + skipped + (n_skipped > 3 ? "; ..." : "") + ")";
    return res;
  }

  // 2. LM from the initial guess, then again re-centred on the estimate.
  State s;
  s.r_ref = init.R.transpose();
  const Eigen::Vector3d c0 = -init.R.transpose() * init.t;
  for (int i = 0; i < 3; ++i) s.c[i] = c0[i];
  Built b = build(usable, k, s, o);
  const ceres::Solver::Summary first = solve(*b.problem, o);
  s.recentre();
  b = build(usable, k, s, o);
  const ceres::Solver::Summary second = solve(*b.problem, o);
  res.iterations = static_cast<int>(first.iterations.size() + second.iterations.size());
  // The second run starts at the first one's end: its convergence is the estimate's.
  res.converged = second.termination_type == ceres::CONVERGENCE;
  res.final_cost = second.final_cost;
  const int m = 2 * n;
  res.residual_sigma = m > 6 ? std::sqrt(2.0 * second.final_cost / (m - 6)) : kNaN;
  const Extrinsics estimate = s.extrinsics();

  for (const Usable& u : usable) {
    PoseResidual& r = res.residuals[u.index];
    r.used = true;
    r.ab = projectedDistance(estimate, k, u.pose.e, u.pose.l_ab);
    r.ac = projectedDistance(estimate, k, u.pose.f, u.pose.l_ac);
  }
  if (!second.IsSolutionUsable() || !res.converged) {
    res.status = CalibrationStatus::kFailed;
    res.message = "Levenberg-Marquardt did not converge: " + second.message;
    return res;
  }

  // 3. Observability from the raw Jacobian at the estimate (delta = 0 after re-centring).
  Eigen::MatrixXd jac(m, 6);
  {
    const double* params[2] = {s.delta, s.c};
    for (int i = 0; i < m; ++i) {
      double r = 0, jd[3], jc[3];
      double* jacs[2] = {jd, jc};
      if (!b.costs[i]->Evaluate(params, &r, jacs)) {
        res.status = CalibrationStatus::kFailed;
        res.message = "a board point is behind the camera at the estimate";
        return res;
      }
      for (int j = 0; j < 3; ++j) {
        jac(i, j) = jd[j];
        jac(i, 3 + j) = jc[j];
      }
    }
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(jac, Eigen::ComputeFullV);
  const Eigen::VectorXd sv = svd.singularValues();
  const bool rank_deficient = !(sv(5) > 1e-9 * sv(0));
  Eigen::Matrix<double, 6, 1> unit_sigma = Eigen::Matrix<double, 6, 1>::Constant(INFINITY);
  if (!rank_deficient) {
    const Eigen::MatrixXd v = svd.matrixV();
    const Eigen::MatrixXd cov = v * sv.cwiseInverse().cwiseAbs2().asDiagonal() * v.transpose();
    for (int j = 0; j < 6; ++j) unit_sigma(j) = std::sqrt(cov(j, j)) * o.observability_pixel_sigma;
  }
  // The worst-determined quantity relative to its limit.
  int worst = 0;
  double worst_ratio = 0;
  for (int j = 0; j < 6; ++j) {
    const double limit = j < 3 ? o.max_rotation_sigma_deg / kDeg : o.max_position_sigma;
    const double ratio = unit_sigma(j) / limit;
    if (ratio > worst_ratio) {
      worst_ratio = ratio;
      worst = j;
    }
  }
  if (rank_deficient || worst_ratio > 1.0) {
    // How alike the poses are: distance of the chord's midpoint, direction of its normal.
    double dmin = INFINITY, dmax = -INFINITY, amin = INFINITY, amax = -INFINITY;
    for (const Usable& u : usable) {
      const Eigen::Vector3d mid = 0.5 * (u.pose.e + u.pose.f), chord = u.pose.e - u.pose.f;
      const double d = mid.head<2>().norm();
      const double a = std::atan2(-chord.x(), chord.y()) * kDeg;  // 0: facing the laser
      dmin = std::min(dmin, d);
      dmax = std::max(dmax, d);
      amin = std::min(amin, a);
      amax = std::max(amax, a);
    }
    const std::string spread = format("%.2f-%.2f m, %.1f to %.1f deg", dmin, dmax, amin, amax);
    std::string what;
    if (dmax - dmin < 0.1 && amax - amin < 10.0) {
      what = format("%d poses at one distance and angle (%s)", n, spread.c_str());
    } else if (rank_deficient) {
      what = format("the Jacobian of the %d poses (%s) is rank deficient", n, spread.c_str());
    } else {
      const bool rot = worst < 3;
      what = format(
          "the camera's %s would be uncertain by %.3g %s at %g px of image noise (%d "
          "poses, %s)",
          kParamNames[worst], rot ? unit_sigma(worst) * kDeg : unit_sigma(worst), rot ? "deg" : "m",
          o.observability_pixel_sigma, n, spread.c_str());
    }
    res.status = CalibrationStatus::kDegenerate;
    res.message = "the board poses do not constrain the extrinsics: " + what +
                  "; move and turn the board between poses";
    return res;
  }

  // 4. Covariance (Ceres, the robust weights included), scaled by the residual variance.
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.num_threads = 1;
  ceres::Covariance covariance(co);
  const std::vector<std::pair<const double*, const double*>> blocks = {
      {s.delta, s.delta}, {s.delta, s.c}, {s.c, s.c}};
  if (!covariance.Compute(blocks, b.problem.get())) {
    res.status = CalibrationStatus::kFailed;
    res.message = "the covariance of the estimate could not be computed";
    return res;
  }
  double dd[9], dc[9], cc[9];
  covariance.GetCovarianceBlock(s.delta, s.delta, dd);
  covariance.GetCovarianceBlock(s.delta, s.c, dc);
  covariance.GetCovarianceBlock(s.c, s.c, cc);
  Eigen::Matrix<double, 6, 6> cov;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      cov(i, j) = dd[3 * i + j];
      cov(i, 3 + j) = dc[3 * i + j];
      cov(3 + j, i) = dc[3 * i + j];
      cov(3 + i, 3 + j) = cc[3 * i + j];
    }
  const double s2 = res.residual_sigma * res.residual_sigma;  // NaN for 3 poses
  res.covariance = s2 * cov;
  for (int i = 0; i < 3; ++i) {
    res.rotation_sigma_deg(i) = std::sqrt(res.covariance(i, i)) * kDeg;
    res.position_sigma(i) = std::sqrt(res.covariance(3 + i, 3 + i));
  }
  res.estimate = estimate;
  res.status = CalibrationStatus::kOk;
  double ss = 0;
  for (const PoseResidual& r : res.residuals)
    if (r.used) ss += r.ab * r.ab + r.ac * r.ac;
  res.message =
      format("%d poses, %d iterations, residual %.3f px RMS", n, res.iterations, std::sqrt(ss / m));
  return res;
}

}  // namespace strata::calib
