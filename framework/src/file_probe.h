// Which driver reads a file: the stage specs' file probes (StageSpec::probe) matched against a
// path, for `strata info FILE`. Reads at most the first 64 KiB of the file and runs no plugin
// code (the probes come from the manifests).
#pragma once

#include <filesystem>
#include <string>

#include "plugin_registry.h"
#include "strata/stage.h"

namespace strata::runtime {

// How strongly `path` matches `probe`: 0 no match, 1 by file name extension, 2 a folder holding
// one of the named entries, 3 by content (magic bytes or a line prefix). `head`: the file's
// first bytes (empty for a folder).
int probeStrength(const FileProbe& probe, const std::filesystem::path& path, bool is_folder,
                  const std::string& head);

// The one stage type whose probe matches `path` most strongly. Throws InputError naming the
// path when none does (listing what each driver reads) or when two match equally (asking for
// --driver), or when the path does not exist.
std::string detectDriver(const std::filesystem::path& path, const PluginRegistry& registry);

}  // namespace strata::runtime
