// The "mapping" plugin: stages that build maps from placed sensor data (map.grid2d,
// map.stereo_grid2d) and fuse them (map.max_fuse).
#include "strata/plugin.h"

#include "grid2d_mapper.h"
#include "max_fuse.h"
#include "octomap3d_mapper.h"
#include "octomap_project.h"
#include "stereo_grid2d_mapper.h"
#include "strata_mapping_schemas.h"

namespace strata::mapping {

StageSpec Grid2DMapper::spec() {
  StageSpec s;
  s.type = "map.grid2d";
  s.summary = "Log-odds occupancy grid from laser scans at the robot's pose (paper eq. (2)-(3))";
  s.inputs = {
      {"scan", msg::LaserScan::kTypeName, true, "scans to insert"},
      {"pose", msg::Pose2D::kTypeName, true,
       "robot pose in the map frame; interpolated at each scan's stamp"},
  };
  s.outputs = {
      {"map", msg::OccupancyGrid2D::kTypeName, false,
       "occupancy probability per cell, -1 where unknown; at finish (and every publish_every "
       "scans)"},
  };
  s.params_schema = strata_schemas::map_grid2d;
  return s;
}

StageSpec StereoGrid2DMapper::spec() {
  StageSpec s;
  s.type = "map.stereo_grid2d";
  s.summary =
      "Stereo occupancy grid in the laser plane: error model eq. (8), per-beam laser filter, "
      "eq. (2) on the band of each point";
  s.inputs = {
      {"depth", msg::DepthImage::kTypeName, true, "filtered depth images (NaN = no depth)"},
      {"scan", msg::LaserScan::kTypeName, true,
       "laser scans; the one nearest to each frame's stamp filters its points"},
      {"pose", msg::Pose2D::kTypeName, true,
       "robot pose in the map frame; interpolated at each frame's stamp"},
  };
  s.outputs = {
      {"map", msg::OccupancyGrid2D::kTypeName, false,
       "occupancy probability per cell, -1 where unknown; at finish (and every publish_every "
       "frames)"},
  };
  s.params_schema = strata_schemas::map_stereo_grid2d;
  return s;
}

StageSpec MaxFuse::spec() {
  StageSpec s;
  s.type = "map.max_fuse";
  s.summary = "2.5D map: cell-wise maximum occupancy of two grids over the union of their extents";
  s.inputs = {
      {"a", msg::OccupancyGrid2D::kTypeName, true, "first map (its lattice is the output's)"},
      {"b", msg::OccupancyGrid2D::kTypeName, true, "second map"},
  };
  s.outputs = {
      {"map", msg::OccupancyGrid2D::kTypeName, false,
       "max(P_a, P_b) per cell; unknown only where both are; on every input once both arrived"},
  };
  s.params_schema = strata_schemas::map_max_fuse;
  return s;
}

StageSpec Octomap3DMapper::spec() {
  StageSpec s;
  s.type = "map.octomap3d";
  s.summary =
      "3D occupancy octree (OctoMap) from laser scans and stereo depth, with the stereo grid's "
      "sensor model (eq. (8) band, per-beam laser filter)";
  s.inputs = {
      {"scan", msg::LaserScan::kTypeName, true,
       "laser scans: rays in the laser plane; the one nearest to each frame filters its points"},
      {"pose", msg::Pose2D::kTypeName, true,
       "robot pose in the map frame; interpolated at each scan's, frame's and cloud's stamp"},
      {"depth", msg::DepthImage::kTypeName, false, "depth images (NaN = no depth)"},
      {"cloud", msg::PointCloud::kTypeName, false,
       "camera points with their sensor_origin, in the laser frame or a frame placed by tf"},
      {"tf", msg::Transform::kTypeName, false,
       "static poses of cloud frames in the laser frame (header.frame_id = laser_frame)"},
  };
  s.outputs = {
      {"octree", msg::OcTree::kTypeName, false,
       "the OcTree, z up from the floor; at finish (and every publish_every stereo inserts)"},
  };
  s.params_schema = strata_schemas::map_octomap3d;
  s.check_params = &checkOctomap3DParams;
  return s;
}

StageSpec OctomapProject::spec() {
  StageSpec s;
  s.type = "map.octomap_project";
  s.summary = "OcTree to a 2D occupancy grid over a height band (free only where seen free)";
  s.inputs = {{"octree", msg::OcTree::kTypeName, true, "the 3D map"}};
  s.outputs = {{"map", msg::OccupancyGrid2D::kTypeName, false,
                "occupied / free / unknown per column of the band, one per tree"}};
  s.params_schema = strata_schemas::map_octomap_project;
  s.check_params = &checkProjectParams;
  return s;
}

}  // namespace strata::mapping

STRATA_PLUGIN("mapping", "0.1.0", strata::mapping::Grid2DMapper,
              strata::mapping::StereoGrid2DMapper, strata::mapping::MaxFuse,
              strata::mapping::Octomap3DMapper, strata::mapping::OctomapProject)
