// A sweep file (schemas/sweep.schema.json, docs/sweeps.md): a base pipeline, the datasets it
// runs on, and axes of named variants, each a list of `--set` overrides. Loaded with every
// override's place in the file, so that a pipeline error an override causes is reported at
// that line and column of the sweep file.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "pipeline.h"

namespace strata::sweep {

using runtime::Override;
using runtime::SourceLocation;

struct Dataset {
  std::string name;
  std::string path;   // a recorded log or folder ...
  std::string scene;  // ... or a scene rendered at each seed
  std::vector<int> seeds;
  std::vector<std::string> sim_set;  // `strata sim --set` lines
  std::vector<Override> set;         // may hold {data}
  SourceLocation where;
};

struct Variant {
  std::string name;
  std::vector<Override> set;
  SourceLocation where;
};

struct Axis {
  std::string name;
  std::vector<Variant> variants;
  SourceLocation where;
};

struct SweepFile {
  std::string file;
  std::string name;
  std::string pipeline;
  SourceLocation pipeline_where;
  std::vector<Dataset> datasets;
  std::vector<Axis> axes;
  // The points to run, each the index of its variant on every axis, in run order.
  std::vector<std::vector<int>> points;
};

// Reads and checks a sweep file against the schema and itself (duplicate names, a point
// naming an unknown axis or variant, a dataset with neither or both of path and scene).
// Throws runtime::PipelineError with every problem, each at its file:line:col.
SweepFile loadSweepFile(const std::filesystem::path& file);

// "{data}" in every override value replaced by `data`.
std::vector<Override> substituteData(const std::vector<Override>& set, const std::string& data);

// "axis=variant,axis=variant" (axis order); "base" when the sweep has no axes.
std::string pointName(const SweepFile& sweep, const std::vector<int>& point);

}  // namespace strata::sweep
