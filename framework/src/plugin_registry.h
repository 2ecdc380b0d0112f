// PluginRegistry: finds, checks and loads plugin libraries, and maps stage type
// names to their specs and factories.
//
// Search path (DESIGN.md): the plugin directory next to the running binary
// (<prefix>/lib/strata/plugins, the same layout in the build tree and the
// install tree), then each directory of STRATA_PLUGIN_PATH (colon-separated).
// Nothing else is loaded. Every `*.so` in those directories (not recursive) is
// examined in name order. Before a library is loaded, its file is inspected:
// no `strata_plugin_descriptor` symbol, or an ABI marker section of another
// version, and it is refused with the reason, none of its code having run.
// A refused library does not stop the others from loading.
//
// Libraries stay loaded as long as any StageType (and so any stage made from
// it) refers to them.
#pragma once

#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "param_schema.h"
#include "strata/plugin.h"

namespace boost::dll {
class shared_library;
}

namespace strata::runtime {

struct StageType {
  StageSpec spec;
  std::shared_ptr<const ParamSchema> schema;  // never null; {} schema accepts only {}
  std::unique_ptr<Stage> (*create)() = nullptr;
  std::shared_ptr<boost::dll::shared_library> library;  // null for in-process types
  std::filesystem::path file;                           // the library it came from
  std::string plugin_name;
  std::string plugin_version;
};

struct RefusedLibrary {
  std::filesystem::path file;
  std::string reason;
};

class PluginRegistry {
 public:
  // <dir of the running executable>/../lib/strata/plugins, then STRATA_PLUGIN_PATH.
  static std::vector<std::filesystem::path> defaultSearchPath();

  // Examines and loads every *.so in each directory. Missing directories are skipped.
  void loadDirectories(const std::vector<std::filesystem::path>& dirs);
  // Examines and loads one library; on refusal records why and returns false.
  bool loadLibrary(const std::filesystem::path& file);
  // Registers stage types linked into the process (tests, built-ins).
  void addBuiltin(const StrataPluginDescriptor& descriptor);

  const StageType* find(const std::string& type) const;
  std::vector<std::string> types() const;  // sorted
  // Up to `n` registered types closest to `type` by edit distance (for "did you mean").
  std::vector<std::string> closest(const std::string& type, std::size_t n = 3) const;
  const std::vector<RefusedLibrary>& refused() const { return refused_; }
  const std::vector<std::filesystem::path>& loaded() const { return loaded_; }

 private:
  // Registers the descriptor's stage types; returns an error text or "".
  std::string addDescriptor(const StrataPluginDescriptor& d,
                            const std::shared_ptr<boost::dll::shared_library>& lib,
                            const std::filesystem::path& file);

  std::map<std::string, StageType> types_;
  std::vector<RefusedLibrary> refused_;
  std::vector<std::filesystem::path> loaded_;
};

// Levenshtein distance, for suggestions.
std::size_t editDistance(const std::string& a, const std::string& b);

}  // namespace strata::runtime
