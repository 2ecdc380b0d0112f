// The "io" plugin: stages that write pipeline results to files. Each stage's spec() sits beside
// its class.
#include "strata/plugin.h"

#include "map_writer.h"
#include "octomap_writer.h"
#include "trajectory_writer.h"

STRATA_PLUGIN("io", "0.1.0", strata::io::TrajectoryWriter, strata::io::MapWriter,
              strata::io::OctomapWriter)
