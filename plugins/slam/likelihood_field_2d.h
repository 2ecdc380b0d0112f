// LikelihoodField2D: a rasterised measurement likelihood of a point map, for correlative scan
// matching, with a max-pooled copy for the coarse level of the multi-resolution search.
//
// After Olson, "Real-Time Correlative Scan Matching", ICRA 2009, sections III-B (the
// rasterised lookup table) and IV (the low-resolution table whose cells hold the maximum of
// the high-resolution cells they cover, so that a coarse score bounds every fine score under
// it).
//
// Contract
// - reset(resolution, sigma, coarse_factor, margin) empties the field; insert(points) adds
//   points to it, growing the grid so that it covers every point inserted plus `margin` metres
//   (the origin stays on a multiple of the resolution, so growing never shifts cells).
//   build() is reset() then insert(). Cell (ix, iy) covers [origin + ix * res, +res) on each
//   axis; its value is exp(-d^2 / (2 sigma^2)), d the distance from the cell centre to the
//   nearest point inserted (computed only within 3 sigma; farther cells are 0), in [0, 1].
//   Inserting is incremental: its cost is that of the new points, not of the grid (the pooled
//   table is updated around each point too), so a submap can take scan after scan.
// - at(ix, iy): the fine value, 0 outside the grid. pooled(ix, iy): the maximum of the fine
//   values over cells [ix, ix + k) x [iy, iy + k), k = coarse_factor, 0 outside.
// - interpolate(p, &gradient): Catmull-Rom (bicubic) interpolation of the likelihood between
//   cell centres (cells outside the grid read as 0), with its gradient in metres^-1.
// - squaredDistance(p, &gradient): the same interpolation of a second table, the squared
//   distance from each cell centre to the nearest point, capped at (3 sigma)^2 (the value
//   outside the grid). This is what the local refinement minimises: near a wall it is a
//   parabola, which Catmull-Rom reproduces exactly (Keys 1981: cubic convolution is exact for
//   quadratics), so the minimum lies exactly on the wall whatever the wall's position within
//   its cell. The likelihood itself is flat at the top between two cell centres of equal
//   value, and 1 - L grows like d^4, so neither pins a pose to better than a cell.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <vector>

namespace strata::slam {

class LikelihoodField2D {
 public:
  void reset(double resolution, double sigma, int coarse_factor, double margin);
  void insert(const std::vector<Eigen::Vector2d>& points);
  // One insertion into an empty field, covering the points (and the margin) exactly: no slack
  // for growth (a field built once, as slam.pose_graph's refinement fields are).
  void build(const std::vector<Eigen::Vector2d>& points, double resolution, double sigma,
             int coarse_factor, double margin) {
    reset(resolution, sigma, coarse_factor, margin);
    slack_ = 0;
    insert(points);
    slack_ = kGrowthSlack;
  }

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
  double squaredDistance(const Eigen::Vector2d& p, Eigen::Vector2d* gradient) const;
  double squaredDistanceCap() const { return cap_; }

 private:
  bool inside(int ix, int iy) const {
    return static_cast<unsigned>(ix) < static_cast<unsigned>(width_) &&
           static_cast<unsigned>(iy) < static_cast<unsigned>(height_);
  }

  // Makes the grid cover [lo, hi] (metres), keeping what it holds.
  void cover(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi);

  double resolution_ = 0.05, inv_res_ = 20.0;
  double sigma_ = 0.05, margin_ = 1.0;
  int coarse_ = 1;
  int width_ = 0, height_ = 0;
  Eigen::Vector2d origin_ = Eigen::Vector2d::Zero();
  double interpolateTable(const std::vector<float>& table, float outside, const Eigen::Vector2d& p,
                          Eigen::Vector2d* gradient) const;

  double cap_ = 9.0 * 0.05 * 0.05;
  // Cells added on every side when the field grows, so that a map that keeps growing does not
  // copy the grid on every insertion.
  static constexpr int kGrowthSlack = 64;
  int slack_ = kGrowthSlack;
  std::vector<float> fine_;
  std::vector<float> pooled_;
  std::vector<float> sq_dist_;
};

}  // namespace strata::slam
