// The "cloud" plugin: point clouds from depth images (depth.to_cloud, depth_to_cloud.h), PCL's
// voxel grid and statistical outlier filters (cloud.voxel_grid, cloud.outlier_removal,
// cloud_filters.h) and a PCD/PLY writer (io.cloud_writer, cloud_writer.h). Each stage's spec()
// sits beside its class; PCL is used by the stages' sources only.
#include "strata/plugin.h"

#include "cloud_filters.h"
#include "cloud_writer.h"
#include "depth_to_cloud.h"

STRATA_PLUGIN("cloud", "0.1.0", strata::cloud::DepthToCloudStage, strata::cloud::VoxelGridStage,
              strata::cloud::OutlierRemovalStage, strata::cloud::CloudWriterStage)
