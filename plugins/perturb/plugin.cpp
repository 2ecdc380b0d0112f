// The "perturb" plugin: stages that perturb recorded logs for robustness tests.
#include "strata/plugin.h"

#include "laser_odom_perturb.h"

STRATA_PLUGIN("perturb", "0.1.0", strata::perturb::LaserOdomPerturb)
