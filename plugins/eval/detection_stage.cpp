#include "detection_stage.h"

#include <spdlog/spdlog.h>

#include <cmath>

#include "map_eval.h"
#include "eval_output.h"
#include "strata/formats/map_server.h"
#include "strata_eval_plugin_schemas.h"

namespace strata::evalstage {

StageSpec DetectionEval::spec() {
  StageSpec s;
  s.type = "eval.detection";
  s.summary =
      "Obstacle detection rate, false-obstacle rate and IoU of a map against a map_server ground "
      "truth (paper Table 1)";
  s.inputs = {
      portSpec(kMap, true, "the map to score (the last one received)"),
      portSpec(kMask, false,
               "count the cells known in this map instead of the map's own (e.g. the fused map, "
               "to rank the maps of one run over the same cells)"),
  };
  s.params_schema = strata_schemas::eval_detection;
  return s;
}

void DetectionEval::configure(StageContext& ctx) {
  ctx_ = &ctx;
  map_in_ = ctx.input(kMap);
  mask_in_ = ctx.input(kMask);
  const Params& p = ctx.params();
  truth_path_ = ctx.inputPath(p.get<std::string>("ground_truth")).string();
  try {
    truth_ = formats::loadMapServerMap(truth_path_).grid;
  } catch (const InputError& e) {
    throw InputError(std::string("param 'ground_truth': ") + e.what());
  }
  const EvalOutput output = readEvalOutput(ctx);
  out_path_ = output.path;
  label_ = output.label;
  ctx.counter("maps_evaluated");
}

void DetectionEval::process(const Input& input) {
  if (Ptr<msg::OccupancyGrid2D> m = input.get(map_in_)) map_ = std::move(m);
  if (Ptr<msg::OccupancyGrid2D> m = input.get(mask_in_)) mask_ = std::move(m);
}

void DetectionEval::finish() {
  if (ctx_ == nullptr) return;
  if (!map_) {
    ctx_->log().warn("no map received: nothing evaluated");
    return;
  }
  if (mask_in_.connected() && !mask_) {
    ctx_->log().warn(
        "input 'mask' is wired but received no map: scored over the map's own "
        "known cells");
  }
  const eval::MapEvalResult own = eval::evaluateMap(*map_, truth_);
  const eval::MapEvalResult r = mask_ ? eval::evaluateMap(*map_, truth_, mask_.get()) : own;
  auto pct = [](double v) {
    return std::isnan(v) ? std::string("n/a") : fmt::format("{:.2f} %", 100 * v);
  };
  ctx_->log().info(
      "{}: detection rate {} ({} of {} true obstacle cells), false-obstacle rate {} ({} of {}), "
      "IoU {}; {} of {} ground-truth cells {}",
      label_, pct(r.detection_rate), r.detected_obstacle_cells, r.true_obstacle_cells,
      pct(r.false_obstacle_rate), r.false_obstacle_cells, r.true_free_cells, pct(r.iou),
      r.evaluated_cells, r.ground_truth_cells, r.masked ? "known in the mask" : "discovered");
  if (r.masked) {
    ctx_->log().info("{}: over its own {} known cells: detection rate {}, false-obstacle rate {}",
                     label_, own.evaluated_cells, pct(own.detection_rate),
                     pct(own.false_obstacle_rate));
  }
  ctx_->counter("maps_evaluated").add();
  // The run's metrics (strata run --metrics, strata sweep): the figures over the scored cells;
  // a rate with nothing to count (NaN) is left out rather than written as a number.
  auto metric = [&](const char* name, double v) {
    if (!std::isnan(v)) ctx_->metric(name, v);
  };
  metric("detection_rate", r.detection_rate);
  metric("false_obstacle_rate", r.false_obstacle_rate);
  metric("iou", r.iou);
  metric("evaluated_cells", static_cast<double>(r.evaluated_cells));
  metric("known_fraction", r.ground_truth_cells > 0 ? static_cast<double>(r.evaluated_cells) /
                                                          static_cast<double>(r.ground_truth_cells)
                                                    : std::nan(""));
  if (out_path_.empty()) return;
  nlohmann::json out = {{"metric", "detection"},
                        {"label", label_},
                        {"ground_truth", truth_path_},
                        {"partial", ctx_->partial()}};
  out.update(eval::mapEvalJson(r));
  if (r.masked) out["own_mask"] = eval::mapEvalJson(own);
  writeEvalJson(*ctx_, {out_path_, label_}, out);
}

}  // namespace strata::evalstage
