// The "mapping" plugin: stages that build maps from placed sensor data (map.grid2d,
// map.stereo_grid2d, map.octomap3d), fuse them (map.max_fuse) and project the octree
// (map.octomap_project). Each stage's spec sits beside its class.
#include "strata/plugin.h"

#include "grid2d_mapper.h"
#include "max_fuse.h"
#include "octomap3d_mapper.h"
#include "octomap_project.h"
#include "stereo_grid2d_mapper.h"

STRATA_PLUGIN("mapping", "0.1.0", strata::mapping::Grid2DMapper,
              strata::mapping::StereoGrid2DMapper, strata::mapping::MaxFuse,
              strata::mapping::Octomap3DMapper, strata::mapping::OctomapProject)
