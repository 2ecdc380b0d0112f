// The "eval" plugin: stages that score a run's results against ground truth (eval.detection and
// eval.trajectory, whose specs sit beside their classes in detection_stage.cpp and
// trajectory_stage.cpp).
#include "strata/plugin.h"

#include "detection_stage.h"
#include "trajectory_stage.h"

STRATA_PLUGIN("eval", "0.1.0", strata::evalstage::DetectionEval, strata::evalstage::TrajectoryEval)
