// The "io" plugin: stages that write pipeline results to files.
#include "strata/plugin.h"

#include "map_writer.h"
#include "octomap_writer.h"
#include "strata_io_schemas.h"
#include "trajectory_writer.h"

namespace strata::io {

StageSpec TrajectoryWriter::spec() {
  StageSpec s;
  s.type = "io.trajectory_writer";
  s.summary = "Writes a pose or odometry stream as a TUM trajectory (t x y z qx qy qz qw)";
  s.inputs = {
      {"pose", msg::Pose2D::kTypeName, false, "poses to write (wire this or odom)"},
      {"odom", msg::Odometry::kTypeName, false, "odometry to write (wire this or pose)"},
  };
  s.params_schema = strata_schemas::io_trajectory_writer;
  return s;
}

StageSpec MapWriter::spec() {
  StageSpec s;
  s.type = "io.map_writer";
  s.summary = "Writes an occupancy grid as a map_server map (PGM + YAML) and a PNG render";
  s.inputs = {
      {"map", msg::OccupancyGrid2D::kTypeName, true, "the map to write (the last one received)"},
      {"laser", msg::OccupancyGrid2D::kTypeName, false,
       "laser-only map: obstacles of `map` not in it are green in the PNG"},
  };
  s.params_schema = strata_schemas::io_map_writer;
  return s;
}

StageSpec OctomapWriter::spec() {
  StageSpec s;
  s.type = "io.octomap_writer";
  s.summary = "Writes an OcTree as an OctoMap .bt (binary) or .ot (full) file";
  s.inputs = {{"octree", msg::OcTree::kTypeName, true, "the tree to write (the last received)"}};
  s.params_schema = strata_schemas::io_octomap_writer;
  return s;
}

}  // namespace strata::io

STRATA_PLUGIN("io", "0.1.0", strata::io::TrajectoryWriter, strata::io::MapWriter,
              strata::io::OctomapWriter)
