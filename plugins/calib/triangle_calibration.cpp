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

// The stereo term for one edge (step 2b): the laser's board line through E and F, taken into
// the left camera, meets the plane through the left camera's centre and the edge's left-image
// line l at P, a point of the board's 3D edge as the left image and the laser see it; P's
// projection into the right image must lie on the edge's right-image line r (signed distance,
// px). Where along the line E and F lie does not enter: only the line's offset
// and direction, which the laser measures from every beam on the board.
struct StereoEdgeDistance {
  StereoEdgeDistance(const Eigen::Vector3d& e, const Eigen::Vector3d& f, const Eigen::Vector3d& l,
                     const Eigen::Vector3d& r, const Eigen::Matrix3d& r_ref, const Intrinsics& k,
                     double baseline)
      : e_(e), f_(f), r_(r), laser_to_optical_(r_ref.transpose()), k_(k), baseline_(baseline) {
    // The plane through the optical centre and the image line l: (K^T l) . X = 0.
    n_ = Eigen::Vector3d(l.x() * k.fx, l.y() * k.fy, l.x() * k.cx + l.y() * k.cy + l.z());
  }

  template <typename T>
  void toCamera(const T* delta, const T* c, const Eigen::Vector3d& p, T* x) const {
    const T d[3] = {T(p.x()) - c[0], T(p.y()) - c[1], T(p.z()) - c[2]};
    const T minus_delta[3] = {-delta[0], -delta[1], -delta[2]};
    T q[3];
    ceres::AngleAxisRotatePoint(minus_delta, d, q);
    for (int i = 0; i < 3; ++i)
      x[i] = laser_to_optical_(i, 0) * q[0] + laser_to_optical_(i, 1) * q[1] +
             laser_to_optical_(i, 2) * q[2];
  }

  template <typename T>
  bool operator()(const T* delta, const T* c, T* residual) const {
    T x0[3], x1[3];
    toCamera(delta, c, e_, x0);
    toCamera(delta, c, f_, x1);
    const T u[3] = {x1[0] - x0[0], x1[1] - x0[1], x1[2] - x0[2]};
    const T den = T(n_.x()) * u[0] + T(n_.y()) * u[1] + T(n_.z()) * u[2];
    const T num = T(n_.x()) * x0[0] + T(n_.y()) * x0[1] + T(n_.z()) * x0[2];
    // The line nearly in the plane (|cos| below 1e-3): no usable crossing.
    const T scale = T(n_.norm()) * ceres::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    if (!(ceres::abs(den) > T(1e-3) * scale)) return false;
    const T s = -num / den;
    const T p[3] = {x0[0] + s * u[0] - T(baseline_), x0[1] + s * u[1], x0[2] + s * u[2]};
    if (!(p[2] > T(1e-6))) return false;
    const T px = k_.fx * p[0] / p[2] + k_.cx;
    const T py = k_.fy * p[1] / p[2] + k_.cy;
    residual[0] = r_.x() * px + r_.y() * py + r_.z();
    return true;
  }

 private:
  Eigen::Vector3d e_, f_, r_, n_;
  Eigen::Matrix3d laser_to_optical_;
  Intrinsics k_;
  double baseline_;
};

struct Usable {
  int index;  // in the input
  PoseObservation pose;
  bool stereo = false;  // the stereo term is used for this pose
};

// One pose's residuals [eq. (7) at E, at F, then (with the stereo term) the stereo term at AB, at
// AC], raw (px), multiplied by a lower-triangular whitening matrix W: W r has unit covariance
// under the pose's error model (whitener() below).
struct WhitenedPose {
  WhitenedPose(const Usable& u, const Eigen::Matrix3d& r_ref, const Intrinsics& k, double baseline,
               const Eigen::MatrixXd& w)
      : eq_e_(u.pose.e, u.pose.l_ab, r_ref, k),
        eq_f_(u.pose.f, u.pose.l_ac, r_ref, k),
        st_e_(u.pose.e, u.pose.f, u.pose.l_ab, u.pose.r_ab, r_ref, k, baseline),
        st_f_(u.pose.e, u.pose.f, u.pose.l_ac, u.pose.r_ac, r_ref, k, baseline),
        stereo_(u.stereo),
        w_(w) {}

  template <typename T>
  bool operator()(const T* delta, const T* c, T* out) const {
    T raw[4];
    if (!eq_e_(delta, c, &raw[0]) || !eq_f_(delta, c, &raw[1])) return false;
    if (stereo_ && (!st_e_(delta, c, &raw[2]) || !st_f_(delta, c, &raw[3]))) return false;
    const int n = stereo_ ? 4 : 2;
    for (int i = 0; i < n; ++i) {
      out[i] = T(0);
      for (int j = 0; j <= i; ++j) out[i] += T(w_(i, j)) * raw[j];
    }
    return true;
  }

 private:
  EdgeDistance eq_e_, eq_f_;
  StereoEdgeDistance st_e_, st_f_;
  bool stereo_;
  Eigen::MatrixXd w_;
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

// The residual blocks of all usable poses, unweighted (px), owned by the problem: eq. (7) (E
// with l_AB, F with l_AC) for every pose, then the stereo term for those that have it; `stereo`
// says which a block is. The robust loss at `loss_scale` px.
struct Built {
  std::unique_ptr<ceres::Problem> problem;
  std::vector<ceres::CostFunction*> costs;  // owned by `problem`
  std::vector<char> stereo;
};

Built build(const std::vector<Usable>& poses, const Intrinsics& k, State& s,
            const CalibrationOptions& o, double baseline) {
  Built b;
  b.problem = std::make_unique<ceres::Problem>();
  auto add = [&](ceres::CostFunction* cost, bool stereo) {
    ceres::LossFunction* loss = nullptr;
    if (o.loss == LossKind::kHuber) loss = new ceres::HuberLoss(o.loss_scale);
    if (o.loss == LossKind::kCauchy) loss = new ceres::CauchyLoss(o.loss_scale);
    b.problem->AddResidualBlock(cost, loss, s.delta, s.c);
    b.costs.push_back(cost);
    b.stereo.push_back(stereo);
  };
  for (const Usable& u : poses) {
    for (int end = 0; end < 2; ++end) {
      const Eigen::Vector3d& p = end == 0 ? u.pose.e : u.pose.f;
      const Eigen::Vector3d& l = end == 0 ? u.pose.l_ab : u.pose.l_ac;
      add(new ceres::AutoDiffCostFunction<EdgeDistance, 1, 3, 3>(
              new EdgeDistance(p, l, s.r_ref, k)),
          false);
    }
  }
  for (const Usable& u : poses) {
    if (!u.stereo) continue;
    for (int end = 0; end < 2; ++end) {
      const Eigen::Vector3d& l = end == 0 ? u.pose.l_ab : u.pose.l_ac;
      const Eigen::Vector3d& r = end == 0 ? u.pose.r_ab : u.pose.r_ac;
      add(new ceres::AutoDiffCostFunction<StereoEdgeDistance, 1, 3, 3>(
              new StereoEdgeDistance(u.pose.e, u.pose.f, l, r, s.r_ref, k, baseline)),
          true);
    }
  }
  return b;
}

// The residual of every block at the state the problem holds; false if one fails.
bool rawResiduals(const Built& b, const State& s, std::vector<double>& out) {
  const double* params[2] = {s.delta, s.c};
  out.resize(b.costs.size());
  for (std::size_t i = 0; i < b.costs.size(); ++i) {
    if (!b.costs[i]->Evaluate(params, &out[i], nullptr)) return false;
  }
  return true;
}

// One pose's error model at state s (delta = 0): its raw residuals r (px) and their covariance
// from the laser's ends, x = [E along the line, F along the line, the line across at E, across
// at F] (metres), with covariance X: diag(|e_span|^2, |f_span|^2) / 12 (uniform) and the line
// fit's line_cov: C_laser = G X G^T, G = dr/dx (central differences). The image lines' own
// noise is added by whitener().
struct PoseModel {
  Eigen::VectorXd raw;
  Eigen::MatrixXd laser_cov;
  bool ok = false;
};

PoseModel poseModel(const Usable& u, const State& s, const Intrinsics& k, double baseline) {
  const int n = u.stereo ? 4 : 2;
  const double* params[2] = {s.delta, s.c};
  // The pose's raw residuals with its ends moved to e and f (WhitenedPose, unwhitened).
  auto rawAt = [&](const Eigen::Vector3d& e, const Eigen::Vector3d& f, Eigen::VectorXd& r) {
    r.resize(n);
    Usable moved = u;
    moved.pose.e = e;
    moved.pose.f = f;
    const WhitenedPose raw(moved, s.r_ref, k, baseline, Eigen::MatrixXd::Identity(n, n));
    return raw(params[0], params[1], r.data()) && r.allFinite();
  };
  PoseModel m;
  m.laser_cov = Eigen::MatrixXd::Zero(n, n);
  if (!rawAt(u.pose.e, u.pose.f, m.raw)) return m;
  const Eigen::Vector3d along = (u.pose.e - u.pose.f).normalized();
  const Eigen::Vector3d across(-along.y(), along.x(), 0.0);
  Eigen::Matrix4d x = Eigen::Matrix4d::Zero();
  x(0, 0) = u.pose.e_span.squaredNorm() / 12.0;
  x(1, 1) = u.pose.f_span.squaredNorm() / 12.0;
  x.block<2, 2>(2, 2) = u.pose.line_cov;
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(n, 4);
  constexpr double h = 1e-4;  // metres
  for (int j = 0; j < 4; ++j) {
    const Eigen::Vector3d step = h * (j < 2 ? along : across);
    const bool at_e = j % 2 == 0;
    Eigen::VectorXd plus, minus;
    if (!rawAt(at_e ? u.pose.e + step : u.pose.e, at_e ? u.pose.f : u.pose.f + step, plus) ||
        !rawAt(at_e ? u.pose.e - step : u.pose.e, at_e ? u.pose.f : u.pose.f - step, minus))
      return m;
    g.col(j) = (plus - minus) / (2 * h);
  }
  m.laser_cov = g * x * g.transpose();
  m.ok = true;
  return m;
}

// The whitening matrix W = L^-1 of C = C_laser + edge_sigma^2 diag(1, 1, 2, 2) = L L^T (each
// eq. (7) residual carries one image line's noise, each stereo residual two).
Eigen::MatrixXd whitener(const PoseModel& m, double edge_sigma) {
  const int n = static_cast<int>(m.laser_cov.rows());
  Eigen::MatrixXd c = m.laser_cov;
  for (int i = 0; i < n; ++i) c(i, i) += edge_sigma * edge_sigma * (i < 2 ? 1.0 : 2.0);
  const Eigen::LLT<Eigen::MatrixXd> llt(c);
  if (!m.ok || llt.info() != Eigen::Success) return Eigen::MatrixXd::Identity(n, n) / edge_sigma;
  const Eigen::MatrixXd l = llt.matrixL();
  return l.triangularView<Eigen::Lower>().solve(Eigen::MatrixXd::Identity(n, n));
}

// The problem of whitened pose blocks (one per usable pose), owned by the problem; the robust
// loss acts on each block's squared norm, with scale loss_sigmas * sqrt(block size).
Built buildWhitened(const std::vector<Usable>& poses, const Intrinsics& k, State& s,
                    const CalibrationOptions& o, const std::vector<Eigen::MatrixXd>& w,
                    double baseline, bool robust) {
  Built b;
  b.problem = std::make_unique<ceres::Problem>();
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const int n = poses[i].stereo ? 4 : 2;
    auto* cost = new ceres::AutoDiffCostFunction<WhitenedPose, ceres::DYNAMIC, 3, 3>(
        new WhitenedPose(poses[i], s.r_ref, k, baseline, w[i]), n);
    ceres::LossFunction* loss = nullptr;
    const double scale = o.loss_sigmas * std::sqrt(static_cast<double>(n));
    if (robust && o.loss == LossKind::kHuber) loss = new ceres::HuberLoss(scale);
    if (robust && o.loss == LossKind::kCauchy) loss = new ceres::CauchyLoss(scale);
    b.problem->AddResidualBlock(cost, loss, s.delta, s.c);
    b.costs.push_back(cost);
    b.stereo.push_back(poses[i].stereo);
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
                                    const Extrinsics& init, const CalibrationOptions& o,
                                    double baseline) {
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
    Usable u{static_cast<int>(i), p, false};
    if (o.use_right_image && p.has_right) {
      if (!(baseline > 0.0) || !std::isfinite(baseline)) {
        res.status = CalibrationStatus::kFailed;
        res.message = "poses carry right-image edges but the stereo baseline is not positive";
        return res;
      }
      const double rab = p.r_ab.head<2>().norm(), rac = p.r_ac.head<2>().norm();
      if (p.r_ab.allFinite() && p.r_ac.allFinite() && rab > 1e-12 && rac > 1e-12) {
        u.pose.r_ab /= rab;
        u.pose.r_ac /= rac;
        u.stereo = true;
      }
    }
    usable.push_back(u);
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

  // 2. LM from the initial guess, unweighted; then (2b, with an error model) whitened, or else
  // unweighted again, re-centred on the estimate each time.
  State s;
  s.r_ref = init.R.transpose();
  const Eigen::Vector3d c0 = -init.R.transpose() * init.t;
  for (int i = 0; i < 3; ++i) s.c[i] = c0[i];
  // A pose whose laser line does not cross an edge's plane at the guess gives no stereo term.
  int n_stereo = 0;
  for (Usable& u : usable) {
    if (!u.stereo) continue;
    const double* params[2] = {s.delta, s.c};
    double r = 0;
    for (int end = 0; end < 2 && u.stereo; ++end) {
      const StereoEdgeDistance f(u.pose.e, u.pose.f, end == 0 ? u.pose.l_ab : u.pose.l_ac,
                                 end == 0 ? u.pose.r_ab : u.pose.r_ac, s.r_ref, k, baseline);
      u.stereo = f(params[0], params[1], &r) && std::isfinite(r);
    }
    n_stereo += u.stereo ? 1 : 0;
  }
  res.stereo_poses = n_stereo;
  Built b = build(usable, k, s, o, baseline);
  const ceres::Solver::Summary first = solve(*b.problem, o);
  int iterations = static_cast<int>(first.iterations.size());
  s.recentre();
  std::vector<double> raw;
  auto kindRms = [&](bool stereo) {
    double ss = 0;
    int count = 0;
    for (std::size_t i = 0; i < raw.size(); ++i)
      if (static_cast<bool>(b.stereo[i]) == stereo) {
        ss += raw[i] * raw[i];
        ++count;
      }
    return count > 0 ? std::sqrt(ss / count) : kNaN;
  };
  // 2b. Weighted: each pose's residuals whitened by its error model (whitener()), re-solved
  // twice, re-centred each time, the whitening recomputed at the new estimate.
  bool model = n_stereo > 0;
  for (const Usable& u : usable)
    model = model || u.pose.e_span.norm() > 0 || u.pose.f_span.norm() > 0 ||
            u.pose.line_cov.norm() > 0;
  std::vector<Eigen::MatrixXd> whiteners;
  // The image lines' noise: with the stereo term, estimated from the stereo residuals (whose
  // laser part the model knows; the rest, two lines' noise each), at least edge_sigma_floor_px;
  // without, edge_sigma_px.
  double edge_sigma = o.edge_sigma_px;
  auto computeWhiteners = [&] {
    std::vector<PoseModel> models;
    double excess = 0;
    int count = 0;
    for (const Usable& u : usable) {
      models.push_back(poseModel(u, s, k, baseline));
      const PoseModel& pm = models.back();
      if (!pm.ok || !u.stereo) continue;
      for (int i = 2; i < 4; ++i) {
        excess += pm.raw[i] * pm.raw[i] - pm.laser_cov(i, i);
        count += 2;
      }
    }
    if (count > 0)
      edge_sigma = std::sqrt(std::max(excess / count, o.edge_sigma_floor_px * o.edge_sigma_floor_px));
    whiteners.clear();
    for (const PoseModel& pm : models) whiteners.push_back(whitener(pm, edge_sigma));
  };
  ceres::Solver::Summary second;
  if (model) {
    for (int pass = 0; pass < 2; ++pass) {
      computeWhiteners();
      b = buildWhitened(usable, k, s, o, whiteners, baseline, true);
      iterations += static_cast<int>(solve(*b.problem, o).iterations.size());
      s.recentre();
    }
    computeWhiteners();
    b = buildWhitened(usable, k, s, o, whiteners, baseline, true);
  } else {
    b = build(usable, k, s, o, baseline);
  }
  second = solve(*b.problem, o);
  res.iterations = iterations + static_cast<int>(second.iterations.size());
  // The last run starts at the one before's end: its convergence is the estimate's.
  res.converged = second.termination_type == ceres::CONVERGENCE;
  res.final_cost = second.final_cost;
  const Extrinsics estimate = s.extrinsics();
  // Re-centred on the estimate (delta = 0) for the residuals, the Jacobian and the covariance,
  // without the robust loss: it guards the estimate against outliers, while the covariance is
  // that of the (weighted) least squares at the estimate, scaled by the weighted residuals'
  // variance (the robust cost would understate it).
  s.recentre();
  CalibrationOptions plain = o;
  plain.loss = LossKind::kNone;
  // The problem the covariance is taken from, and the unweighted one (raw residuals, Jacobian).
  Built weighted = model ? buildWhitened(usable, k, s, o, whiteners, baseline, false)
                         : build(usable, k, s, plain, baseline);
  b = build(usable, k, s, plain, baseline);
  const int m = static_cast<int>(b.costs.size());
  {
    double ss = 0;
    bool ok = true;
    const double* params[2] = {s.delta, s.c};
    for (ceres::CostFunction* cost : weighted.costs) {
      std::vector<double> r(static_cast<std::size_t>(cost->num_residuals()));
      ok = ok && cost->Evaluate(params, r.data(), nullptr);
      for (double x : r) ss += x * x;
    }
    res.residual_sigma = ok && m > 6 ? std::sqrt(ss / (m - 6)) : kNaN;
  }
  if (model) res.edge_sigma_px = edge_sigma;
  if (rawResiduals(b, s, raw) && n_stereo > 0) {
    res.left_rms_px = kindRms(false);
    res.right_rms_px = kindRms(true);
  }

  {
    std::size_t next = 2 * usable.size();  // the stereo blocks follow eq. (7)'s
    for (const Usable& u : usable) {
      PoseResidual& r = res.residuals[u.index];
      r.used = true;
      r.ab = projectedDistance(estimate, k, u.pose.e, u.pose.l_ab);
      r.ac = projectedDistance(estimate, k, u.pose.f, u.pose.l_ac);
      if (u.stereo && next + 1 < raw.size()) {
        r.right_ab = raw[next];
        r.right_ac = raw[next + 1];
        next += 2;
      }
    }
  }
  if (!second.IsSolutionUsable() || !res.converged) {
    res.status = CalibrationStatus::kFailed;
    res.message = "Levenberg-Marquardt did not converge: " + second.message;
    return res;
  }

  // 3. Observability from the raw (unweighted) Jacobian at the estimate (delta = 0 after
  // re-centring).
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
  if (!covariance.Compute(blocks, weighted.problem.get())) {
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
  res.message = format("%d poses, %d iterations, residual %.3f px RMS", n, res.iterations,
                       std::sqrt(ss / (2 * n)));
  if (n_stereo > 0)
    res.message += format(" (right image: %.3f px RMS on %d poses)", res.right_rms_px, n_stereo);
  return res;
}

}  // namespace strata::calib
