// The "cloud" plugin: point clouds from depth images (depth.to_cloud, depth_to_cloud.h), PCL's
// voxel grid and statistical outlier filters (cloud.voxel_grid, cloud.outlier_removal,
// cloud_filters.h) and a PCD/PLY writer (io.cloud_writer, cloud_writer.h). PCL is used by the
// stages' sources only.
#include "strata/plugin.h"

#include "cloud_filters.h"
#include "cloud_writer.h"
#include "depth_to_cloud.h"
#include "strata_cloud_schemas.h"

namespace strata::cloud {
namespace {

StageSpec filterSpec(const char* type, const char* summary, const char* output,
                     const char* schema) {
  StageSpec s;
  s.type = type;
  s.summary = summary;
  s.inputs = {{"cloud", msg::PointCloud::kTypeName, true, "points, any frame"}};
  s.outputs = {{"cloud", msg::PointCloud::kTypeName, false, output}};
  s.params_schema = schema;
  return s;
}

}  // namespace

StageSpec DepthToCloudStage::spec() {
  StageSpec s;
  s.type = "depth.to_cloud";
  s.summary = "Point cloud of a depth image through its pinhole intrinsics (camera or laser frame)";
  s.inputs = {{"depth", msg::DepthImage::kTypeName, true,
               "depth along the optical axis, metres, NaN = none; intrinsics and calibration"}};
  s.outputs = {{"cloud", msg::PointCloud::kTypeName, false,
                "one point per pixel with depth, in param frame; sensor_origin = the camera"}};
  s.params_schema = strata_schemas::depth_to_cloud;
  return s;
}

StageSpec VoxelGridStage::spec() {
  return filterSpec("cloud.voxel_grid", "Downsamples a point cloud with PCL's VoxelGrid",
                    "one centroid per occupied voxel; same frame, stamp and sensor_origin",
                    strata_schemas::cloud_voxel_grid);
}

StageSpec OutlierRemovalStage::spec() {
  return filterSpec("cloud.outlier_removal",
                    "Removes sparse outliers with PCL's StatisticalOutlierRemoval",
                    "the inliers, in input order; same frame, stamp and sensor_origin",
                    strata_schemas::cloud_outlier_removal);
}

StageSpec CloudWriterStage::spec() {
  StageSpec s;
  s.type = "io.cloud_writer";
  s.summary = "Writes point clouds as PCD or PLY files NNNNNN.<format> with PCL, atomically";
  s.inputs = {{"cloud", msg::PointCloud::kTypeName, true,
               "points to write; sensor_origin becomes the file's viewpoint"}};
  s.params_schema = strata_schemas::io_cloud_writer;
  return s;
}

}  // namespace strata::cloud

STRATA_PLUGIN("cloud", "0.1.0", strata::cloud::DepthToCloudStage, strata::cloud::VoxelGridStage,
              strata::cloud::OutlierRemovalStage, strata::cloud::CloudWriterStage)
