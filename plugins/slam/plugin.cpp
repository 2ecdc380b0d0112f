// The "slam" plugin: scan matchers that estimate the robot's pose at every laser scan. Each
// stage's spec() sits beside its class (scan_matching_stage.cpp).
#include "strata/plugin.h"

#include "pose_graph_stage.h"
#include "scan_matching_stage.h"

STRATA_PLUGIN("slam", "0.1.0", strata::slam::CorrelativeStage, strata::slam::IcpStage,
              strata::slam::PoseGraphStage)
