// The "calib" plugin: laser-camera calibration stages (paper section 2.3).
#include "strata/plugin.h"

#include "triangle_stage.h"

STRATA_PLUGIN("calib", "0.1.0", strata::calib::TriangleCalibrationStage)
