// Synthetic geometry for the calibration tests, made from known truth: a laser scan of flat
// objects edge-on to the scan plane, an image of a triangle (each pixel the area it covers), a
// triangular board at a known pose in the laser frame, the paper room's camera (Bumblebee left
// camera, 640x480, 60 deg horizontal field of view: fx = fy = 320 / tan(30 deg) = 554.26, 23 cm
// above the laser, looking forward), and the true laser ends E, F and image lines l_AB, l_AC of
// each pose.
#pragma once

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

#include "strata/messages.h"
#include "triangle_calibration.h"

namespace strata::calib::test {

inline Intrinsics paperCamera() {
  Intrinsics k;
  k.fx = k.fy = 320.0 / std::tan(M_PI / 6);  // 554.256
  k.cx = 319.5;
  k.cy = 239.5;
  k.width = 640;
  k.height = 480;
  return k;
}

// The camera's nominal orientation in the laser frame: optical z along laser x (forward),
// optical x along laser -y (right), optical y along laser -z (down).
inline Eigen::Matrix3d nominalLaserToCameraRotation() {
  Eigen::Matrix3d r;
  r.col(0) = Eigen::Vector3d(0, -1, 0);
  r.col(1) = Eigen::Vector3d(0, 0, -1);
  r.col(2) = Eigen::Vector3d(1, 0, 0);
  return r;
}

// The true camera: 0.23 m above the laser, a little off the nominal mounting (5 cm forward,
// 2 cm to the right; roll 1, pitch -2, yaw 1.5 deg about the laser axes), so that nothing in
// the solver can profit from an axis-aligned truth.
inline Eigen::Isometry3d trueLaserToCamera() {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  const double d = M_PI / 180;
  t.linear() = (Eigen::AngleAxisd(1.5 * d, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(-2.0 * d, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(1.0 * d, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix() *
               nominalLaserToCameraRotation();
  t.translation() = Eigen::Vector3d(0.05, -0.02, 0.23);
  return t;
}

// A board pose: the base's midpoint at distance `distance` and bearing `bearing` from the laser,
// `base_z` below the scan plane (the laser is 0.2 m above the floor); the board faces the laser
// turned by `yaw` about the vertical and leans back by `tilt`.
struct BoardPose {
  double distance = 2.0, bearing = 0.0, yaw = 0.0, tilt = 0.0, base_z = -0.2;
};

// The triangle: apex A `height` above the base midpoint, B at +width/2 on the board's left (as
// the laser sees it), C at -width/2 on its right.
struct Board {
  double width = 0.8, height = 0.8;
  bool apex_up = true;
};

struct BoardCorners {
  Eigen::Vector3d a, b, c;
};

inline BoardCorners boardCorners(const Board& board, const BoardPose& p) {
  const double heading = p.bearing + p.yaw;
  const Eigen::Vector3d facing(std::cos(heading), std::sin(heading), 0);  // away from the laser
  const Eigen::Vector3d left(-std::sin(heading), std::cos(heading), 0);
  const Eigen::Vector3d up =
      std::cos(p.tilt) * Eigen::Vector3d::UnitZ() + std::sin(p.tilt) * facing;
  const Eigen::Vector3d base(p.distance * std::cos(p.bearing), p.distance * std::sin(p.bearing),
                             p.base_z);
  BoardCorners c;
  if (board.apex_up) {
    c.a = base + board.height * up;
    c.b = base + 0.5 * board.width * left;
    c.c = base - 0.5 * board.width * left;
  } else {  // apex down: A at the bottom, the base on top
    c.a = base;
    c.b = base + board.height * up + 0.5 * board.width * left;
    c.c = base + board.height * up - 0.5 * board.width * left;
  }
  return c;
}

// Where the segment p-q crosses the scan plane z = 0.
inline Eigen::Vector3d crossScanPlane(const Eigen::Vector3d& p, const Eigen::Vector3d& q) {
  const double s = p.z() / (p.z() - q.z());
  Eigen::Vector3d x = p + s * (q - p);
  x.z() = 0;
  return x;
}

inline Eigen::Vector2d project(const Eigen::Isometry3d& laser_to_camera, const Intrinsics& k,
                               const Eigen::Vector3d& p_laser) {
  const Eigen::Vector3d x = laser_to_camera.inverse() * p_laser;
  return {k.fx * x.x() / x.z() + k.cx, k.fy * x.y() / x.z() + k.cy};
}

// The normalised line through two image points.
inline Eigen::Vector3d lineThrough(const Eigen::Vector2d& p, const Eigen::Vector2d& q) {
  const Eigen::Vector3d l =
      Eigen::Vector3d(p.x(), p.y(), 1).cross(Eigen::Vector3d(q.x(), q.y(), 1));
  return l / l.head<2>().norm();
}

struct Noise {
  double range_sigma = 0.01;  // m, on E and F along their beams
  double pixel_sigma = 0.3;   // px, on each projected vertex of each line (per coordinate)
};

// The observation of one board pose with noise. `in_view` is set to whether E and F project
// into the image.
inline PoseObservation observe(const Board& board, const BoardPose& pose,
                               const Eigen::Isometry3d& laser_to_camera, const Intrinsics& k,
                               const Noise& noise, std::mt19937& rng, bool* in_view = nullptr) {
  std::normal_distribution<double> gauss(0.0, 1.0);
  const BoardCorners c = boardCorners(board, pose);
  PoseObservation o;
  o.e = crossScanPlane(c.a, c.b);
  o.f = crossScanPlane(c.a, c.c);
  auto image_line = [&](const Eigen::Vector3d& p, const Eigen::Vector3d& q) {
    const Eigen::Vector2d np(noise.pixel_sigma * gauss(rng), noise.pixel_sigma * gauss(rng));
    const Eigen::Vector2d nq(noise.pixel_sigma * gauss(rng), noise.pixel_sigma * gauss(rng));
    return lineThrough(project(laser_to_camera, k, p) + np, project(laser_to_camera, k, q) + nq);
  };
  o.l_ab = image_line(c.a, c.b);
  o.l_ac = image_line(c.a, c.c);
  if (in_view) {
    auto visible = [&](const Eigen::Vector3d& p) {
      if ((laser_to_camera.inverse() * p).z() <= 0) return false;
      const Eigen::Vector2d x = project(laser_to_camera, k, p);
      return x.x() >= 0 && x.y() >= 0 && x.x() <= k.width - 1 && x.y() <= k.height - 1;
    };
    *in_view = visible(o.e) && visible(o.f);
  }
  o.e += noise.range_sigma * gauss(rng) * o.e.normalized();
  o.f += noise.range_sigma * gauss(rng) * o.f.normalized();
  return o;
}

// Observations of `count` board poses at distances uniform in [1, 3] m, yaws uniform in
// +-30 deg and bearings uniform in +-20 deg (a pose whose E or F would fall outside the image is
// drawn again): the board spread across the camera's view. The spread matters for the roll
// about the optical axis, the worst-determined angle: within +-10 deg of bearing its standard
// deviation is about twice as large (0.18 instead of 0.09 deg for 10 poses).
inline std::vector<PoseObservation> observeVariedPoses(const Board& board, int count,
                                                       const Eigen::Isometry3d& laser_to_camera,
                                                       const Intrinsics& k, const Noise& noise,
                                                       std::mt19937& rng) {
  std::uniform_real_distribution<double> dist(1.0, 3.0), yaw(-M_PI / 6, M_PI / 6),
      bearing(-M_PI / 9, M_PI / 9);
  std::vector<PoseObservation> out;
  while (static_cast<int>(out.size()) < count) {
    BoardPose p;
    p.distance = dist(rng);
    p.yaw = yaw(rng);
    p.bearing = bearing(rng);
    bool in_view = false;
    const PoseObservation o = observe(board, p, laser_to_camera, k, noise, rng, &in_view);
    if (in_view) out.push_back(o);
  }
  return out;
}

// Rotation by `angle` about a random axis.
inline Eigen::Matrix3d randomRotation(double angle, std::mt19937& rng) {
  std::normal_distribution<double> gauss(0.0, 1.0);
  const Eigen::Vector3d axis = Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng)).normalized();
  return Eigen::AngleAxisd(angle, axis).toRotationMatrix();
}

inline Eigen::Vector3d randomDirection(std::mt19937& rng) {
  std::normal_distribution<double> gauss(0.0, 1.0);
  return Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng)).normalized();
}

// A flat board edge-on to the scan plane: the segment from `right` to `left` (laser frame).
struct Segment2 {
  Eigen::Vector2d right, left;
};

// The board's chord in the scan plane: centre at `distance` and `bearing`, turned by `yaw`
// from facing the laser, `width` long.
inline Segment2 boardChord(double distance, double bearing, double yaw, double width) {
  const Eigen::Vector2d centre(distance * std::cos(bearing), distance * std::sin(bearing));
  const Eigen::Vector2d left(-std::sin(bearing + yaw), std::cos(bearing + yaw));
  return {centre - 0.5 * width * left, centre + 0.5 * width * left};
}

// A SICK S200-like scan (270 deg, 0.5 deg steps, 50 m): the segments in front of a round room
// of radius `background` (0: nothing, max-range misses), with Gaussian range noise.
inline msg::LaserScan makeScan(const std::vector<Segment2>& objects, double background,
                               double sigma, std::mt19937& rng, double step = 0.5 * M_PI / 180) {
  msg::LaserScan s;
  s.angle_min = static_cast<float>(-0.75 * M_PI);
  s.angle_increment = static_cast<float>(step);
  s.range_min = 0.05f;
  s.range_max = 50.f;
  const int n = static_cast<int>(std::lround(1.5 * M_PI / step)) + 1;
  std::normal_distribution<double> gauss(0.0, sigma);
  for (int i = 0; i < n; ++i) {
    const double a = static_cast<double>(s.angle_min) + i * static_cast<double>(s.angle_increment);
    const Eigen::Vector2d u(std::cos(a), std::sin(a));
    double r = background > 0 ? background : INFINITY;
    for (const Segment2& o : objects) {
      // Ray t u against the segment p + s (q - p), s in [0, 1].
      const Eigen::Vector2d d = o.left - o.right;
      const double den = u.x() * d.y() - u.y() * d.x();
      if (std::abs(den) < 1e-12) continue;
      const double t = (o.right.x() * d.y() - o.right.y() * d.x()) / den;
      const double sp = (o.right.x() * u.y() - o.right.y() * u.x()) / den;
      if (t > 0 && sp >= 0 && sp <= 1) r = std::min(r, t);
    }
    s.ranges.push_back(std::isfinite(r) ? static_cast<float>(r + gauss(rng)) : 0.f);
  }
  return s;
}

// A triangle of grey level `fg` on `bg`, vertices at sub-pixel positions (pixel centres at
// integer coordinates), as a camera sees it: each pixel integrates the area it covers. Drawn
// with cv::fillConvexPoly (8 bits of sub-pixel shift) at 16x resolution and averaged down
// (INTER_AREA). OpenCV fills the pixels whose centre is within half a pixel of the polygon
// horizontally (a span from round(x_left) to round(x_right)), half a pixel too wide at the
// working resolution, 1/32 px at 16x. Then a Gaussian blur (optics) and Gaussian noise.
inline cv::Mat renderTriangle(const std::vector<Eigen::Vector2d>& v, double fg, double bg,
                              double blur_sigma, double noise_sigma, unsigned seed,
                              cv::Size size = {640, 480}) {
  constexpr int kSuper = 16, kShift = 8;
  // Only the triangle's bounding box (within the image) is drawn at 16x.
  double x_lo = size.width, y_lo = size.height, x_hi = 0, y_hi = 0;
  for (const auto& p : v) {
    x_lo = std::min(x_lo, p.x());
    y_lo = std::min(y_lo, p.y());
    x_hi = std::max(x_hi, p.x());
    y_hi = std::max(y_hi, p.y());
  }
  const int x0 = std::clamp(static_cast<int>(std::floor(x_lo)) - 2, 0, size.width - 1);
  const int y0 = std::clamp(static_cast<int>(std::floor(y_lo)) - 2, 0, size.height - 1);
  const int x1 = std::clamp(static_cast<int>(std::ceil(x_hi)) + 2, x0, size.width - 1);
  const int y1 = std::clamp(static_cast<int>(std::ceil(y_hi)) + 2, y0, size.height - 1);
  const cv::Rect roi(x0, y0, x1 - x0 + 1, y1 - y0 + 1);
  cv::Mat hi(roi.height * kSuper, roi.width * kSuper, CV_8UC1, cv::Scalar(0));
  std::vector<cv::Point> pts;
  for (const auto& p : v) {
    // Pixel centre x at low resolution is the centre of the 16 high-resolution pixels
    // 16x .. 16x + 15, at 16x + 7.5.
    const double hx = kSuper * (p.x() - x0) + (kSuper - 1) / 2.0;
    const double hy = kSuper * (p.y() - y0) + (kSuper - 1) / 2.0;
    pts.emplace_back(static_cast<int>(std::lround(hx * (1 << kShift))),
                     static_cast<int>(std::lround(hy * (1 << kShift))));
  }
  cv::fillConvexPoly(hi, pts, cv::Scalar(255), cv::LINE_8, kShift);
  cv::Mat cover(size, CV_8UC1, cv::Scalar(0));
  cv::Mat cover_roi = cover(roi);
  cv::resize(hi, cover_roi, roi.size(), 0, 0, cv::INTER_AREA);
  cv::Mat f;
  cover.convertTo(f, CV_32F, (fg - bg) / 255.0, bg);
  if (blur_sigma > 0) cv::GaussianBlur(f, f, cv::Size(), blur_sigma);
  cv::Mat noise(f.size(), CV_32F);
  cv::setRNGSeed(static_cast<int>(seed));
  cv::randn(noise, 0.0, noise_sigma);
  f += noise;
  cv::Mat out;
  f.convertTo(out, CV_8U);  // rounds and saturates
  return out;
}

}  // namespace strata::calib::test
