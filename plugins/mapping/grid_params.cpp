#include "grid_params.h"

#include <stdexcept>
#include <vector>

#include "strata/error.h"

namespace strata::mapping {

std::unique_ptr<LogOddsGrid2D> makeGridFromParams(const Params& p, const std::string& stage_type) {
  LogOddsGrid2D::Options options;
  options.resolution = p.get<double>("resolution");
  options.l_occ = p.get<float>("l_occ");
  options.l_free = p.get<float>("l_free");
  options.l_min = p.get<float>("l_min");
  options.l_max = p.get<float>("l_max");
  // The schema bounds each value; what it cannot say is how they relate.
  if (options.l_free <= options.l_min) {
    throw InputError("param 'l_free' (" + std::to_string(options.l_free) +
                     ") must be above 'l_min' (" + std::to_string(options.l_min) +
                     "), or one miss would saturate a cell");
  }
  if (options.l_occ >= options.l_max) {
    throw InputError("param 'l_occ' (" + std::to_string(options.l_occ) +
                     ") must be below 'l_max' (" + std::to_string(options.l_max) +
                     "), or one hit would saturate a cell");
  }
  try {
    return std::make_unique<LogOddsGrid2D>(options);
  } catch (const std::invalid_argument& e) {
    throw InputError(stage_type + " params: " + e.what());
  }
}

Pose2d laserPoseFromParams(const Params& p) {
  const auto lp = p.get<std::vector<double>>("laser_pose");
  if (lp.size() != 3) {
    throw InputError("param 'laser_pose' must be [x, y, theta], got " + std::to_string(lp.size()) +
                     " numbers");
  }
  return {lp[0], lp[1], normalizeAngle(lp[2])};
}

}  // namespace strata::mapping
