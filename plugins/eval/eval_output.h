// What every eval stage shares: its `path` param (a JSON file of its figures, written in
// finish(), or none) and its `label` param (the name in its log lines; default the stage id).
#pragma once

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>
#include <spdlog/logger.h>

#include "strata/error.h"
#include "strata/formats/atomic_file.h"
#include "strata/stage.h"

namespace strata::evalstage {

struct EvalOutput {
  std::filesystem::path path;  // empty: no file
  std::string label;
};

// Reads `path` and `label`. Throws InputError for a path that names a directory.
inline EvalOutput readEvalOutput(StageContext& ctx) {
  EvalOutput out;
  const std::string path = ctx.params().get<std::string>("path");
  if (!path.empty()) {
    if (path.back() == '/') {
      throw InputError("param 'path': '" + path + "' names a directory; give a file name");
    }
    out.path = ctx.outputPath(path);
  }
  out.label = ctx.params().get<std::string>("label");
  if (out.label.empty()) out.label = ctx.id();
  return out;
}

// Writes `figures` to the output file (atomically) if there is one, and says so.
inline void writeEvalJson(StageContext& ctx, const EvalOutput& output,
                          const nlohmann::json& figures) {
  if (output.path.empty()) return;
  formats::AtomicFile file(output.path);
  file.write(figures.dump(2) + "\n");
  file.commit();
  ctx.log().info("wrote {}{}", output.path.string(), ctx.partial() ? " (partial)" : "");
}

}  // namespace strata::evalstage
