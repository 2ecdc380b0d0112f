// The "eval" plugin: stages that score a run's results against ground truth (eval.detection,
// whose spec sits beside its class in detection_stage.cpp).
#include "strata/plugin.h"

#include "detection_stage.h"

STRATA_PLUGIN("eval", "0.1.0", strata::evalstage::DetectionEval)
