#include "likelihood_field_2d.h"

#include <algorithm>
#include <limits>

namespace strata::slam {

void LikelihoodField2D::reset(double resolution, double sigma, int coarse_factor, double margin) {
  resolution_ = resolution;
  inv_res_ = 1.0 / resolution;
  sigma_ = sigma;
  margin_ = margin;
  coarse_ = std::max(1, coarse_factor);
  cap_ = 9.0 * sigma * sigma;
  width_ = height_ = 0;
  fine_.clear();
  pooled_.clear();
  sq_dist_.clear();
}

void LikelihoodField2D::cover(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi) {
  const auto cell_lo = (lo * inv_res_).array().floor().cast<int>();
  const auto cell_hi = (hi * inv_res_).array().ceil().cast<int>();
  const int ox = static_cast<int>(std::lround(origin_.x() * inv_res_));
  const int oy = static_cast<int>(std::lround(origin_.y() * inv_res_));
  if (width_ > 0 && cell_lo.x() >= ox && cell_lo.y() >= oy && cell_hi.x() < ox + width_ &&
      cell_hi.y() < oy + height_) {
    return;
  }
  // Grow by slack_ cells on every side (kGrowthSlack; none for build()).
  int nx0 = cell_lo.x() - slack_, ny0 = cell_lo.y() - slack_;
  int nx1 = cell_hi.x() + slack_, ny1 = cell_hi.y() + slack_;
  if (width_ > 0) {
    nx0 = std::min(nx0, ox);
    ny0 = std::min(ny0, oy);
    nx1 = std::max(nx1, ox + width_ - 1);
    ny1 = std::max(ny1, oy + height_ - 1);
  }
  const int nw = nx1 - nx0 + 1, nh = ny1 - ny0 + 1;
  std::vector<float> fine(static_cast<std::size_t>(nw) * nh, 0.f);
  std::vector<float> pooled(fine.size(), 0.f);
  std::vector<float> sq_dist(fine.size(), static_cast<float>(cap_));
  for (int iy = 0; iy < height_; ++iy) {
    const std::size_t src = static_cast<std::size_t>(iy) * width_;
    const std::size_t dst = static_cast<std::size_t>(iy + oy - ny0) * nw + (ox - nx0);
    std::copy(&fine_[src], &fine_[src] + width_, &fine[dst]);
    std::copy(&pooled_[src], &pooled_[src] + width_, &pooled[dst]);
    std::copy(&sq_dist_[src], &sq_dist_[src] + width_, &sq_dist[dst]);
  }
  fine_.swap(fine);
  pooled_.swap(pooled);
  sq_dist_.swap(sq_dist);
  width_ = nw;
  height_ = nh;
  origin_ = Eigen::Vector2d(nx0, ny0) * resolution_;
}

void LikelihoodField2D::insert(const std::vector<Eigen::Vector2d>& points) {
  if (points.empty()) return;
  Eigen::Vector2d lo = points.front(), hi = points.front();
  for (const auto& p : points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const int radius = static_cast<int>(std::ceil(3.0 * sigma_ * inv_res_));
  const double pad = margin_ + (radius + coarse_ + 1) * resolution_;
  cover(lo - Eigen::Vector2d::Constant(pad), hi + Eigen::Vector2d::Constant(pad));

  const double inv_two_s2 = 1.0 / (2.0 * sigma_ * sigma_);
  const int k = coarse_;
  // The Gaussian is separable: 2 (2 radius + 1) exponentials per point instead of their square.
  std::vector<float> gx(2 * radius + 1), gy(2 * radius + 1), dx2(2 * radius + 1),
      dy2(2 * radius + 1);
  for (const auto& p : points) {
    const int cx = cellX(p.x()), cy = cellY(p.y());
    for (int d = -radius; d <= radius; ++d) {
      const double dx = origin_.x() + (cx + d + 0.5) * resolution_ - p.x();
      const double dy = origin_.y() + (cy + d + 0.5) * resolution_ - p.y();
      dx2[d + radius] = static_cast<float>(dx * dx);
      dy2[d + radius] = static_cast<float>(dy * dy);
      gx[d + radius] = static_cast<float>(std::exp(-dx * dx * inv_two_s2));
      gy[d + radius] = static_cast<float>(std::exp(-dy * dy * inv_two_s2));
    }
    for (int j = 0; j <= 2 * radius; ++j) {
      float* row = &sq_dist_[static_cast<std::size_t>(cy - radius + j) * width_ + cx - radius];
      for (int i = 0; i <= 2 * radius; ++i) row[i] = std::min(row[i], dx2[i] + dy2[j]);
    }
    // Splat, keeping the maximum: a cell's value is then that of its nearest point, without a
    // distance transform.
    for (int j = 0; j <= 2 * radius; ++j) {
      float* row = &fine_[static_cast<std::size_t>(cy - radius + j) * width_ + cx - radius];
      for (int i = 0; i <= 2 * radius; ++i) row[i] = std::max(row[i], gx[i] * gy[j]);
    }
    // The pooled cells whose k x k block meets the kernel: the kernel's maximum over a block is
    // at the block's cell nearest to the point's cell (the kernel falls off monotonically on
    // each axis), so each update is one product.
    for (int by = cy - radius - k + 1; by <= cy + radius; ++by) {
      const int ny = std::clamp(cy, by, by + k - 1);
      const float wy = gy[ny - cy + radius];
      float* row = &pooled_[static_cast<std::size_t>(by) * width_];
      for (int bx = cx - radius - k + 1; bx <= cx + radius; ++bx) {
        const int nx = std::clamp(cx, bx, bx + k - 1);
        row[bx] = std::max(row[bx], gx[nx - cx + radius] * wy);
      }
    }
  }
}

double LikelihoodField2D::interpolate(const Eigen::Vector2d& p, Eigen::Vector2d* gradient) const {
  return interpolateTable(fine_, 0.f, p, gradient);
}

double LikelihoodField2D::squaredDistance(const Eigen::Vector2d& p,
                                          Eigen::Vector2d* gradient) const {
  return interpolateTable(sq_dist_, static_cast<float>(cap_), p, gradient);
}

double LikelihoodField2D::interpolateTable(const std::vector<float>& table, float outside,
                                           const Eigen::Vector2d& p,
                                           Eigen::Vector2d* gradient) const {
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
      const int cx = ix - 1 + i, cy = iy - 1 + j;
      const double v = inside(cx, cy) ? table[static_cast<std::size_t>(cy) * width_ + cx] : outside;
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
