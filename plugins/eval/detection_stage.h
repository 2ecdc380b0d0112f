// eval.detection: scores the map a pipeline built against a ground-truth map, as Table 1 of Lin
// et al. (JISE 2012) does: the obstacle detection rate (laser 48.45 %, stereo 78.71 %, fused
// 80.12 % in the paper), with the false-obstacle rate and the IoU of the obstacle sets. The
// metric (metrics/map_eval.h has the rules) and the map_server reader
// (strata/formats/map_server.h) are those of `strata eval map MAP GT`, so a run's figures and
// the CLI's on the saved map agree.
//
// Contract
// - Input `map` (OccupancyGrid2D, required): only the last map received is scored, at finish().
// - Input `mask` (OccupancyGrid2D, optional): the cells counted are those known in the last mask
//   received, not those known in `map` (map_eval.h: the map's unknown cells inside the mask score
//   as "not an obstacle"). Table 1 compares the maps of one run over the same cells: wire the
//   fused map here. The JSON's top-level figures are then the masked ones, and "own_mask" holds
//   the figures over the map's own known cells. Wired but nothing received: a warning, and the
//   map's own known cells are used.
// - Param `ground_truth` (required): a map_server YAML (e.g. a simulated dataset's
//   ground_truth.yaml), read in configure(): a missing or malformed file is an InputError.
// - Param `path` (default "": none): a JSON file (through ctx.outputPath()) written atomically at
//   finish(): one object with the figures of map_eval.h's mapEvalJson(), "metric": "detection",
//   "ground_truth", "label" (param `label`, default the stage id), "partial" (the run ended
//   early). With `path` empty the figures are only logged.
// - finish() logs the figures in one line. No map received: a warning, no file.
// - Counter: maps_evaluated (0 or 1).
#pragma once

#include <filesystem>
#include <string>

#include "strata/messages.h"
#include "strata/stage.h"

namespace strata::evalstage {

class DetectionEval : public Stage {
 public:
  static constexpr Port<msg::OccupancyGrid2D> kMap{"map"};
  static constexpr Port<msg::OccupancyGrid2D> kMask{"mask"};
  static StageSpec spec();

  void configure(StageContext& ctx) override;
  void process(const Input& input) override;
  void finish() override;

  // The resolved params (for tests): the JSON file (empty: none) and the label.
  const std::filesystem::path& outPath() const { return out_path_; }
  const std::string& label() const { return label_; }

 private:
  StageContext* ctx_ = nullptr;
  InputPort<msg::OccupancyGrid2D> map_in_;
  InputPort<msg::OccupancyGrid2D> mask_in_;
  msg::OccupancyGrid2D truth_;
  std::string truth_path_;
  std::filesystem::path out_path_;
  std::string label_;
  Ptr<msg::OccupancyGrid2D> map_;
  Ptr<msg::OccupancyGrid2D> mask_;
};

}  // namespace strata::evalstage
