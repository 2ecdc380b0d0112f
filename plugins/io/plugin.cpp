// The "io" plugin: stages that write pipeline results to files.
#include "strata/plugin.h"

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

}  // namespace strata::io

STRATA_PLUGIN("io", "0.1.0", strata::io::TrajectoryWriter)
