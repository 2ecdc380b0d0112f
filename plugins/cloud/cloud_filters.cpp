#include "cloud_filters.h"

#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <utility>

#include "strata_cloud_schemas.h"

namespace strata::cloud {
namespace {

// The two filters' specs: one cloud in, one cloud out.
template <class S>
StageSpec filterSpec(const char* type, const char* summary, const char* output,
                     const char* schema) {
  StageSpec s;
  s.type = type;
  s.summary = summary;
  s.inputs = {portSpec(S::kIn, true, "points, any frame")};
  s.outputs = {portSpec(S::kOut, false, output)};
  s.params_schema = schema;
  return s;
}

using PclCloud = pcl::PointCloud<pcl::PointXYZ>;

bool finite(const Eigen::Vector3f& p) {
  return std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z());
}

// The finite points of `in` as an unorganized PCL cloud; the others are counted and warned
// about the first time.
PclCloud::Ptr toPcl(const msg::PointCloud& in, StageContext& ctx, Counter& not_finite) {
  auto out = std::make_shared<PclCloud>();
  out->reserve(in.points.size());
  for (const Eigen::Vector3f& p : in.points) {
    if (finite(p)) out->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  }
  const std::size_t dropped = in.points.size() - out->size();
  if (dropped > 0) {
    if (not_finite.value() == 0) {
      ctx.log().warn(
          "cloud at {:.6f} s holds {} NaN or infinite points of {}: dropped (warned once, "
          "counted in points_not_finite)",
          toSeconds(in.header.stamp), dropped, in.points.size());
    }
    not_finite.add(static_cast<std::int64_t>(dropped));
  }
  out->width = static_cast<std::uint32_t>(out->size());
  out->height = 1;
  out->is_dense = true;
  return out;
}

// A cloud with the header and sensor origin of `like` and no points yet.
std::shared_ptr<msg::PointCloud> sameHeader(const msg::PointCloud& like) {
  auto out = std::make_shared<msg::PointCloud>();
  out->header = like.header;
  out->sensor_origin = like.sensor_origin;
  return out;
}

void fromPcl(const PclCloud& in, msg::PointCloud* out) {
  out->points.reserve(in.size());
  for (const pcl::PointXYZ& p : in) out->points.emplace_back(p.x, p.y, p.z);
}

// Voxels spanned by [lo, hi] along one axis, in PCL's float arithmetic, two ways: PCL's own
// overflow test and its bounding-box index range (the larger of the two counts).
double voxelSpan(float lo, float hi, float inverse_leaf) {
  const float by_extent = (hi - lo) * inverse_leaf;
  const float by_index = std::floor(hi * inverse_leaf) - std::floor(lo * inverse_leaf);
  if (!std::isfinite(by_extent) || !std::isfinite(by_index)) {
    return std::numeric_limits<double>::infinity();
  }
  return std::max(std::floor(static_cast<double>(by_extent)), static_cast<double>(by_index)) + 1.0;
}

}  // namespace

bool voxelIndexFits(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, double leaf_size) {
  const float inverse_leaf = 1.0f / static_cast<float>(leaf_size);
  double voxels = 1.0;
  for (int i = 0; i < 3; ++i) voxels *= voxelSpan(lo[i], hi[i], inverse_leaf);
  return voxels <= static_cast<double>(std::numeric_limits<std::int32_t>::max());
}

StageSpec VoxelGridStage::spec() {
  return filterSpec<VoxelGridStage>(
      "cloud.voxel_grid", "Downsamples a point cloud with PCL's VoxelGrid",
      "one centroid per occupied voxel; same frame, stamp and sensor_origin",
      strata_schemas::cloud_voxel_grid);
}

void VoxelGridStage::configure(StageContext& ctx) {
  ctx_ = &ctx;
  in_ = ctx.input(kIn);
  out_ = ctx.output(kOut);
  const Params& p = ctx.params();
  leaf_size_ = p.get<double>("leaf_size");
  min_points_ = p.get<int>("min_points_per_voxel");
  // What the schema says, for callers that bypass it; a float leaf must stay positive too.
  if (!(leaf_size_ > 0.0) || !(static_cast<float>(leaf_size_) > 0.f) ||
      !std::isfinite(static_cast<float>(leaf_size_))) {
    throw InputError("param 'leaf_size' (" + std::to_string(leaf_size_) +
                     ") must be a positive number of metres");
  }
  if (min_points_ < 1) {
    throw InputError("param 'min_points_per_voxel' (" + std::to_string(min_points_) +
                     ") must be >= 1");
  }
  not_finite_ = &ctx.counter("points_not_finite");
  too_large_ = &ctx.counter("clouds_leaf_too_small");
}

void VoxelGridStage::process(const Input& input) {
  const Ptr<msg::PointCloud> in = input.get(in_);
  if (!in) return;
  std::shared_ptr<msg::PointCloud> out = sameHeader(*in);
  const PclCloud::Ptr cloud = toPcl(*in, *ctx_, *not_finite_);
  if (!cloud->empty()) {
    Eigen::Vector3f lo = cloud->front().getVector3fMap(), hi = lo;
    for (const pcl::PointXYZ& p : *cloud) {
      lo = lo.cwiseMin(p.getVector3fMap());
      hi = hi.cwiseMax(p.getVector3fMap());
    }
    if (!voxelIndexFits(lo, hi, leaf_size_)) {
      if (too_large_->value() == 0) {
        ctx_->log().warn(
            "cloud at {:.6f} s spans more voxels of {} m than a 32-bit index holds: passed "
            "through without downsampling (warned once, counted in clouds_leaf_too_small)",
            toSeconds(in->header.stamp), leaf_size_);
      }
      too_large_->add();
      fromPcl(*cloud, out.get());
    } else {
      pcl::VoxelGrid<pcl::PointXYZ> grid;
      grid.setInputCloud(cloud);
      const float leaf = static_cast<float>(leaf_size_);
      grid.setLeafSize(leaf, leaf, leaf);
      grid.setMinimumPointsNumberPerVoxel(static_cast<unsigned int>(min_points_));
      PclCloud filtered;
      grid.filter(filtered);
      fromPcl(filtered, out.get());
    }
  }
  out_.emit(std::move(out));
}

StageSpec OutlierRemovalStage::spec() {
  return filterSpec<OutlierRemovalStage>(
      "cloud.outlier_removal", "Removes sparse outliers with PCL's StatisticalOutlierRemoval",
      "the inliers, in input order; same frame, stamp and sensor_origin",
      strata_schemas::cloud_outlier_removal);
}

void OutlierRemovalStage::configure(StageContext& ctx) {
  ctx_ = &ctx;
  in_ = ctx.input(kIn);
  out_ = ctx.output(kOut);
  const Params& p = ctx.params();
  mean_k_ = p.get<int>("mean_k");
  stddev_mul_ = p.get<double>("stddev_mul");
  if (mean_k_ < 1 || mean_k_ == std::numeric_limits<int>::max()) {
    throw InputError("param 'mean_k' (" + std::to_string(mean_k_) + ") must be >= 1");
  }
  if (!(stddev_mul_ > 0.0) || !std::isfinite(stddev_mul_)) {
    throw InputError("param 'stddev_mul' (" + std::to_string(stddev_mul_) +
                     ") must be a positive number");
  }
  not_finite_ = &ctx.counter("points_not_finite");
  removed_ = &ctx.counter("points_removed");
  too_small_ = &ctx.counter("clouds_too_small");
}

void OutlierRemovalStage::process(const Input& input) {
  const Ptr<msg::PointCloud> in = input.get(in_);
  if (!in) return;
  std::shared_ptr<msg::PointCloud> out = sameHeader(*in);
  const PclCloud::Ptr cloud = toPcl(*in, *ctx_, *not_finite_);
  if (cloud->empty()) {
    // Nothing to filter.
  } else if (cloud->size() <= static_cast<std::size_t>(mean_k_)) {
    // PCL would read past the neighbour lists it got (it asks for mean_k + 1, the point
    // included, and averages over mean_k whatever came back).
    if (too_small_->value() == 0) {
      ctx_->log().warn(
          "cloud at {:.6f} s has {} finite points, not more than mean_k = {}: passed through "
          "unfiltered (warned once, counted in clouds_too_small)",
          toSeconds(in->header.stamp), cloud->size(), mean_k_);
    }
    too_small_->add();
    fromPcl(*cloud, out.get());
  } else {
    pcl::StatisticalOutlierRemoval<pcl::PointXYZ> sor;
    sor.setInputCloud(cloud);
    sor.setMeanK(mean_k_);
    sor.setStddevMulThresh(stddev_mul_);
    PclCloud filtered;
    sor.filter(filtered);
    removed_->add(static_cast<std::int64_t>(cloud->size() - filtered.size()));
    fromPcl(filtered, out.get());
  }
  out_.emit(std::move(out));
}

}  // namespace strata::cloud
