// The "mapping" plugin: stages that build maps from placed sensor data (map.grid2d,
// map.stereo_grid2d) and fuse them (map.max_fuse).
#include "strata/plugin.h"

#include "grid2d_mapper.h"
#include "max_fuse.h"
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

}  // namespace strata::mapping

STRATA_PLUGIN("mapping", "0.1.0", strata::mapping::Grid2DMapper,
              strata::mapping::StereoGrid2DMapper, strata::mapping::MaxFuse)
