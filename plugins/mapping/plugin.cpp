// The "mapping" plugin: stages that build maps from placed sensor data (map.grid2d).
#include "strata/plugin.h"

#include "grid2d_mapper.h"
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

}  // namespace strata::mapping

STRATA_PLUGIN("mapping", "0.1.0", strata::mapping::Grid2DMapper)
