// cloud.voxel_grid and cloud.outlier_removal: PCL's VoxelGrid and StatisticalOutlierRemoval
// filters (pcl::PointXYZ) as stages. PCL is an implementation detail: this header includes
// Strata's headers only.
//
// Contract (both)
// - Input `cloud`, output `cloud` (PointCloud), one output per input, with the input's stamp,
//   frame_id and sensor_origin.
// - NaN or infinite points are dropped before PCL sees them, counted (points_not_finite) and
//   warned about the first time. An empty cloud (or one with no finite point) passes through
//   empty, without calling PCL.
// - cloud.voxel_grid: params leaf_size (metres, > 0) and min_points_per_voxel (>= 1). One point
//   per occupied voxel (a voxel is [i, i + 1) * leaf_size along each axis), the centroid of its
//   points, in PCL's order (by voxel index); voxels holding fewer than min_points_per_voxel
//   points yield none. A cloud whose extent in voxels overflows PCL's 32-bit voxel index (PCL
//   would print a warning and return its input) passes through with only its finite points,
//   counted in clouds_leaf_too_small and warned about once. Counters: points_not_finite,
//   clouds_leaf_too_small.
// - cloud.outlier_removal: params mean_k (>= 1) and stddev_mul (> 0). Per point, the mean
//   distance to its mean_k nearest neighbours; points above the cloud's mean of those plus
//   stddev_mul standard deviations are removed; the others keep their order. A cloud of mean_k
//   points or fewer (no point has mean_k neighbours) passes unfiltered, counted in
//   clouds_too_small and warned about once. Counters: points_not_finite, points_removed,
//   clouds_too_small.
#pragma once

#include <Eigen/Core>

#include "strata/messages.h"
#include "strata/stage.h"

namespace strata::cloud {

// Whether PCL's VoxelGrid can index the finite box [lo, hi] with voxels of `leaf_size` without
// overflowing its 32-bit voxel index: PCL's own test and its index range, in its float
// arithmetic.
bool voxelIndexFits(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, double leaf_size);

class VoxelGridStage : public Stage {
 public:
  static constexpr Port<msg::PointCloud> kIn{"cloud"};
  static constexpr Port<msg::PointCloud> kOut{"cloud"};

  static StageSpec spec();

  void configure(StageContext& ctx) override;
  void process(const Input& input) override;

  // The params configure() read.
  double leafSize() const { return leaf_size_; }
  int minPointsPerVoxel() const { return min_points_; }

 private:
  StageContext* ctx_ = nullptr;
  double leaf_size_ = 0.0;  // params leaf_size, min_points_per_voxel (set by configure())
  int min_points_ = 0;
  InputPort<msg::PointCloud> in_;
  OutputPort<msg::PointCloud> out_;
  Counter* not_finite_ = nullptr;
  Counter* too_large_ = nullptr;
};

class OutlierRemovalStage : public Stage {
 public:
  static constexpr Port<msg::PointCloud> kIn{"cloud"};
  static constexpr Port<msg::PointCloud> kOut{"cloud"};

  static StageSpec spec();

  void configure(StageContext& ctx) override;
  void process(const Input& input) override;

  // The params configure() read.
  int meanK() const { return mean_k_; }
  double stddevMul() const { return stddev_mul_; }

 private:
  StageContext* ctx_ = nullptr;
  int mean_k_ = 0;  // params mean_k, stddev_mul (set by configure())
  double stddev_mul_ = 0.0;
  InputPort<msg::PointCloud> in_;
  OutputPort<msg::PointCloud> out_;
  Counter* not_finite_ = nullptr;
  Counter* removed_ = nullptr;
  Counter* too_small_ = nullptr;
};

}  // namespace strata::cloud
