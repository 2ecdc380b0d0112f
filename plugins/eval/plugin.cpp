// The "eval" plugin: stages that score a run's results against ground truth (eval.detection).
#include "strata/plugin.h"

#include "detection_stage.h"
#include "strata_eval_plugin_schemas.h"

namespace strata::evalstage {

StageSpec DetectionEval::spec() {
  StageSpec s;
  s.type = "eval.detection";
  s.summary =
      "Obstacle detection rate, false-obstacle rate and IoU of a map against a map_server ground "
      "truth (paper Table 1)";
  s.inputs = {
      {"map", msg::OccupancyGrid2D::kTypeName, true, "the map to score (the last one received)"},
      {"mask", msg::OccupancyGrid2D::kTypeName, false,
       "count the cells known in this map instead of the map's own (e.g. the fused map, to rank "
       "the maps of one run over the same cells)"},
  };
  s.params_schema = strata_schemas::eval_detection;
  return s;
}

}  // namespace strata::evalstage

STRATA_PLUGIN("eval", "0.1.0", strata::evalstage::DetectionEval)
