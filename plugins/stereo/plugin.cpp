// The "stereo" plugin: the depth path of Lin et al. (JISE 2012), section 3.1 — stereo.bm and
// stereo.sgbm (disparity and depth from a rectified pair), depth.median_downsample and
// depth.height_filter (noise filters). The stages and their specs live in stereo_stages.h/.cpp.
#include "strata/plugin.h"

#include "stereo_stages.h"

STRATA_PLUGIN("stereo", "0.1.0", strata::stereo::StereoBMStage, strata::stereo::StereoSGBMStage,
              strata::stereo::MedianDownsampleStage, strata::stereo::HeightFilterStage)
