// LikelihoodField2D: a rasterised measurement likelihood of a point map, for correlative scan
// matching, with a max-pooled copy for the coarse level of the multi-resolution search.
//
// After Olson, "Real-Time Correlative Scan Matching", ICRA 2009, sections III-B (the
// rasterised lookup table) and IV (the low-resolution table whose cells hold the maximum of
// the high-resolution cells they cover, so that a coarse score bounds every fine score under
// it).
//
// Contract
// - build(points, resolution, sigma, coarse_factor): the grid covers the points' bounding box
//   plus `margin` metres. Cell (ix, iy) covers [origin + ix * res, +res) on each axis; its value
//   is exp(-d^2 / (2 sigma^2)), d the distance from the cell centre to the nearest map point
//   (computed only within 3 sigma; farther cells are 0). Values are in [0, 1].
// - at(ix, iy): the fine value, 0 outside the grid. pooled(ix, iy): the maximum of the fine
//   values over cells [ix, ix + k) x [iy, iy + k), k = coarse_factor, 0 outside.
// - interpolate(p, &gradient): Catmull-Rom (bicubic) interpolation between cell centres, with
//   cells outside the grid read as 0, and its gradient in metres^-1 (for the local refinement).
//   Exact at cell centres; may overshoot [0, 1] slightly between them.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <vector>

namespace strata::slam {

class LikelihoodField2D {
 public:
  void build(const std::vector<Eigen::Vector2d>& points, double resolution, double sigma,
             int coarse_factor, double margin);

  bool empty() const { return width_ == 0; }
  double resolution() const { return resolution_; }
  int coarseFactor() const { return coarse_; }
  int width() const { return width_; }
  int height() const { return height_; }
  const Eigen::Vector2d& origin() const { return origin_; }

  // Cell index of a coordinate (may be outside the grid).
  int cellX(double x) const { return static_cast<int>(std::floor((x - origin_.x()) * inv_res_)); }
  int cellY(double y) const { return static_cast<int>(std::floor((y - origin_.y()) * inv_res_)); }

  float at(int ix, int iy) const {
    return inside(ix, iy) ? fine_[static_cast<std::size_t>(iy) * width_ + ix] : 0.f;
  }
  float pooled(int ix, int iy) const {
    return inside(ix, iy) ? pooled_[static_cast<std::size_t>(iy) * width_ + ix] : 0.f;
  }
  double interpolate(const Eigen::Vector2d& p, Eigen::Vector2d* gradient) const;

 private:
  bool inside(int ix, int iy) const {
    return static_cast<unsigned>(ix) < static_cast<unsigned>(width_) &&
           static_cast<unsigned>(iy) < static_cast<unsigned>(height_);
  }

  double resolution_ = 0.05, inv_res_ = 20.0;
  int coarse_ = 1;
  int width_ = 0, height_ = 0;
  Eigen::Vector2d origin_ = Eigen::Vector2d::Zero();
  std::vector<float> fine_;
  std::vector<float> pooled_;
};

}  // namespace strata::slam
