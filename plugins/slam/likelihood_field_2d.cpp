#include "likelihood_field_2d.h"

#include <algorithm>
#include <limits>

namespace strata::slam {

namespace {

// Sliding-window maximum over [i, i + k) of `n` values spaced `stride` apart, in place through
// `tmp` (values past the end count as 0). O(n k) with k <= 16, cheaper in practice than the
// van Herk / Gil-Werman scheme at these sizes.
void windowMax(float* data, int n, int stride, int k, std::vector<float>& tmp) {
  tmp.resize(n);
  for (int i = 0; i < n; ++i) tmp[i] = data[static_cast<std::size_t>(i) * stride];
  for (int i = 0; i < n; ++i) {
    float m = 0.f;
    const int end = std::min(n, i + k);
    for (int j = i; j < end; ++j) m = std::max(m, tmp[j]);
    data[static_cast<std::size_t>(i) * stride] = m;
  }
}

}  // namespace

void LikelihoodField2D::build(const std::vector<Eigen::Vector2d>& points, double resolution,
                              double sigma, int coarse_factor, double margin) {
  resolution_ = resolution;
  inv_res_ = 1.0 / resolution;
  coarse_ = std::max(1, coarse_factor);
  if (points.empty()) {
    width_ = height_ = 0;
    fine_.clear();
    pooled_.clear();
    return;
  }
  Eigen::Vector2d lo = points.front(), hi = points.front();
  for (const auto& p : points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const double pad = margin + 3.0 * sigma + resolution;
  // The origin sits on a multiple of the resolution, so that rebuilding the field from a
  // slightly different set of points does not shift every cell by a fraction of a cell.
  origin_ =
      ((lo - Eigen::Vector2d::Constant(pad)) * inv_res_).array().floor().matrix() * resolution_;
  width_ = static_cast<int>(std::ceil((hi.x() - origin_.x() + pad) * inv_res_)) + 1;
  height_ = static_cast<int>(std::ceil((hi.y() - origin_.y() + pad) * inv_res_)) + 1;
  fine_.assign(static_cast<std::size_t>(width_) * height_, 0.f);

  // Splat each point's Gaussian into the cells within 3 sigma, keeping the maximum: the value of
  // a cell is then that of its nearest point, without a full distance transform.
  const int radius = static_cast<int>(std::ceil(3.0 * sigma * inv_res_));
  const double inv_two_s2 = 1.0 / (2.0 * sigma * sigma);
  // The Gaussian is separable: 2 (2 radius + 1) exponentials per point instead of their square.
  std::vector<float> gx(2 * radius + 1), gy(2 * radius + 1);
  for (const auto& p : points) {
    const int cx = cellX(p.x()), cy = cellY(p.y());
    for (int d = -radius; d <= radius; ++d) {
      const double dx = origin_.x() + (cx + d + 0.5) * resolution_ - p.x();
      const double dy = origin_.y() + (cy + d + 0.5) * resolution_ - p.y();
      gx[d + radius] = static_cast<float>(std::exp(-dx * dx * inv_two_s2));
      gy[d + radius] = static_cast<float>(std::exp(-dy * dy * inv_two_s2));
    }
    for (int j = 0; j <= 2 * radius; ++j) {
      float* row = &fine_[static_cast<std::size_t>(cy - radius + j) * width_ + cx - radius];
      for (int i = 0; i <= 2 * radius; ++i) row[i] = std::max(row[i], gx[i] * gy[j]);
    }
  }

  // The coarse table: max over k x k blocks, separably (rows, then columns).
  pooled_ = fine_;
  if (coarse_ > 1) {
    std::vector<float> tmp;
    for (int iy = 0; iy < height_; ++iy) {
      windowMax(&pooled_[static_cast<std::size_t>(iy) * width_], width_, 1, coarse_, tmp);
    }
    for (int ix = 0; ix < width_; ++ix) windowMax(&pooled_[ix], height_, width_, coarse_, tmp);
  }
}

double LikelihoodField2D::interpolate(const Eigen::Vector2d& p, Eigen::Vector2d* gradient) const {
  // Catmull-Rom cubic convolution over the 4 x 4 cell centres around p. Bilinear interpolation
  // would not do: its maxima sit on cell centres, and between two equal centres (a wall on a
  // cell boundary) it is flat, so a refinement could slide by half a cell along every wall
  // that the grid happens to align with.
  const double gx = (p.x() - origin_.x()) * inv_res_ - 0.5;
  const double gy = (p.y() - origin_.y()) * inv_res_ - 0.5;
  const int ix = static_cast<int>(std::floor(gx)), iy = static_cast<int>(std::floor(gy));
  const double tx = gx - ix, ty = gy - iy;
  auto weights = [](double t, double w[4], double dw[4]) {
    const double t2 = t * t, t3 = t2 * t;
    w[0] = 0.5 * (-t + 2 * t2 - t3);
    w[1] = 0.5 * (2 - 5 * t2 + 3 * t3);
    w[2] = 0.5 * (t + 4 * t2 - 3 * t3);
    w[3] = 0.5 * (-t2 + t3);
    dw[0] = 0.5 * (-1 + 4 * t - 3 * t2);
    dw[1] = 0.5 * (-10 * t + 9 * t2);
    dw[2] = 0.5 * (1 + 8 * t - 9 * t2);
    dw[3] = 0.5 * (-2 * t + 3 * t2);
  };
  double wx[4], dwx[4], wy[4], dwy[4];
  weights(tx, wx, dwx);
  weights(ty, wy, dwy);
  double value = 0.0, ddx = 0.0, ddy = 0.0;
  for (int j = 0; j < 4; ++j) {
    double row = 0.0, drow = 0.0;
    for (int i = 0; i < 4; ++i) {
      const double v = at(ix - 1 + i, iy - 1 + j);
      row += wx[i] * v;
      drow += dwx[i] * v;
    }
    value += wy[j] * row;
    ddx += wy[j] * drow;
    ddy += dwy[j] * row;
  }
  if (gradient != nullptr) *gradient = Eigen::Vector2d(ddx * inv_res_, ddy * inv_res_);
  return value;
}

}  // namespace strata::slam
