// PluginRegistry: finds, checks and loads plugin libraries, and maps stage type
// names to their specs and factories.
//
// Search path (DESIGN.md): the plugin directory next to the running binary
// (<prefix>/lib/strata/plugins, the same layout in the build tree and the
// install tree), then each directory of STRATA_PLUGIN_PATH (colon-separated).
// Nothing else is loaded. Every `*.so` in those directories (not recursive) is
// examined in name order, from the file alone: its `strata_plugin_descriptor`
// symbol, its ABI marker section, its toolchain fingerprint (strata/toolchain.h)
// and its manifest (the stage specs stored by strata_add_plugin). A library that
// fails one is refused with the reason; one that passes has its stage types
// registered from the manifest. Neither runs any of the library's code, so
// listing, describing and validating never execute a plugin. A refused library
// does not stop the others.
//
// A library's code runs only when a stage of it is made (StageType::make(), the
// executor) or its cross-param checks run: it is first loaded in a child process
// (PluginLibrary::load), so that a library that crashes or aborts while loading
// is refused instead of taking `strata` down, and the params checks always run
// in a child process. Libraries stay loaded as long as any StageType (and so any
// stage made from it) refers to them.
#pragma once

#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "edit_distance.h"
#include "param_schema.h"
#include "strata/plugin.h"

namespace boost::dll {
class shared_library;
}

namespace strata::runtime {

// One plugin library whose manifest was accepted; its code is loaded on first use.
class PluginLibrary {
 public:
  PluginLibrary(std::filesystem::path file, std::vector<std::string> types);
  ~PluginLibrary();
  const std::filesystem::path& file() const { return file_; }

  // Loads the library into this process, once: first in a child process, so that a library
  // that crashes, aborts or hangs while loading, or whose stages differ from its manifest, is
  // refused with the reason instead of taking the process down; then here. Returns "" or why
  // it was refused (the same answer on every later call). Thread-safe.
  std::string load();
  // A new stage of `type` (load() first). Throws std::runtime_error naming the library if it
  // was refused.
  std::unique_ptr<Stage> create(const std::string& type);
  // The stage type's StageSpec::check_params on `params`, run in a child process (in this one
  // if the library is already loaded here). A hook that crashes is reported as one problem
  // with an empty key.
  StageSpec::ParamProblems checkParams(const std::string& type,
                                       const nlohmann::json& params) const;

 private:
  std::filesystem::path file_;
  std::vector<std::string> types_;  // from the manifest, sorted
  mutable std::mutex mutex_;
  bool tried_ = false;
  std::string refused_;
  std::shared_ptr<boost::dll::shared_library> lib_;
  std::map<std::string, StageFactory> factories_;
};

struct StageType {
  // From the library's manifest (check_params then null: see has_check_params), or, for a
  // built-in, the class's spec().
  StageSpec spec;
  std::shared_ptr<const ParamSchema> schema;  // never null; {} schema accepts only {}
  bool has_check_params = false;
  std::unique_ptr<Stage> (*create)() = nullptr;  // built-ins only
  std::shared_ptr<PluginLibrary> library;        // null for built-ins
  std::filesystem::path file;                    // the library it came from
  std::string plugin_name;
  std::string plugin_version;

  // A new stage; for a library type, loads the library first (PluginLibrary::load). Throws
  // std::runtime_error naming the library if it cannot be loaded.
  std::unique_ptr<Stage> make() const;
  // The stage's cross-param checks on schema-valid, default-filled params (empty if none).
  StageSpec::ParamProblems checkParams(const nlohmann::json& params) const;
};

struct RefusedLibrary {
  std::filesystem::path file;
  std::string reason;
  std::vector<std::string> types;  // the stage types its manifest declares, if it was readable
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
  // The refused library whose manifest declares `type`, or null.
  const RefusedLibrary* refusedFor(const std::string& type) const;
  const std::vector<std::filesystem::path>& loaded() const { return loaded_; }

 private:
  // Registers stage types, all or none; returns an error text or "".
  std::string addTypes(std::vector<StageType> pending, const std::filesystem::path& file);

  std::map<std::string, StageType> types_;
  std::vector<RefusedLibrary> refused_;
  std::vector<std::filesystem::path> loaded_;
};

// The fields of two toolchain fingerprints (strata/toolchain.h) that differ, as a sentence
// ("built with C++ string ABI 0 (...), this strata with 1"); "" if they are compatible.
std::string toolchainMismatch(const std::string& plugin, const std::string& runtime);


}  // namespace strata::runtime
