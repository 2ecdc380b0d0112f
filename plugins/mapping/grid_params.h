// The log-odds grid params shared by map.grid2d and map.stereo_grid2d
// (resolution, l_occ, l_free, l_min, l_max): read from validated Params and
// checked for what their schemas cannot say, how the values relate.
#pragma once

#include <memory>
#include <string>

#include "log_odds_grid_2d.h"
#include "strata/params.h"

namespace strata::mapping {

// Throws InputError naming the param (and `stage_type` for the grid's own checks).
std::unique_ptr<LogOddsGrid2D> makeGridFromParams(const Params& p, const std::string& stage_type);

}  // namespace strata::mapping
