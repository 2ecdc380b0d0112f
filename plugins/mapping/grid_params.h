// What map.grid2d and map.stereo_grid2d read and take in alike: the log-odds grid params
// (resolution, l_occ, l_free, l_min, l_max), read from validated Params and checked for what
// their schemas cannot say, how the values relate; and the laser's pose in base_link. (The robot
// poses they insert at come through strata/pose_sync.h.)
#pragma once

#include <memory>
#include <string>

#include "log_odds_grid_2d.h"
#include "strata/geometry.h"
#include "strata/messages.h"
#include "strata/params.h"
#include "strata/stage.h"

namespace strata::mapping {

// Throws InputError naming the param (and `stage_type` for the grid's own checks).
std::unique_ptr<LogOddsGrid2D> makeGridFromParams(const Params& p, const std::string& stage_type);

// Param laser_pose, [x, y, theta] (its default is the schema's); throws InputError unless 3
// numbers.
Pose2d laserPoseFromParams(const Params& p);

}  // namespace strata::mapping
