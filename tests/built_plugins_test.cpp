// Every plugin library the build made, as `strata` sees it: accepted from its file (ABI,
// toolchain, manifest), each stage type's schema the very file under plugins/*/schemas/ that
// its family ships, every port described, and every type made once its library is loaded
// (in a child first).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "plugin_registry.h"

namespace strata::runtime {
namespace {

namespace fs = std::filesystem;

// <type>.json of every family, by type.
std::map<std::string, fs::path> schemaFiles() {
  std::map<std::string, fs::path> out;
  for (const auto& family : fs::directory_iterator(fs::path(STRATA_SOURCE_DIR) / "plugins")) {
    const fs::path dir = family.path() / "schemas";
    if (!fs::is_directory(dir)) continue;
    for (const auto& f : fs::directory_iterator(dir)) {
      if (f.path().extension() == ".json") out[f.path().stem().string()] = f.path();
    }
  }
  return out;
}

TEST(BuiltPlugins, EveryLibraryIsAcceptedWithItsShippedSchemasAndEveryTypeIsMade) {
  if (!STRATA_HAVE_PLUGINS) GTEST_SKIP() << "built without plugins";
  PluginRegistry registry;
  registry.loadDirectories({STRATA_PLUGIN_BUILD_DIR});
  for (const auto& r : registry.refused()) ADD_FAILURE() << r.file << ": " << r.reason;
  ASSERT_GE(registry.loaded().size(), 7u);  // drivers, io, mapping, slam, stereo, eval, cloud
  const auto files = schemaFiles();
  std::size_t types = 0;
  for (const auto& name : registry.types()) {
    SCOPED_TRACE(name);
    const StageType* t = registry.find(name);
    ASSERT_NE(t, nullptr);
    ASSERT_NE(t->library, nullptr);
    EXPECT_FALSE(t->spec.summary.empty());
    for (const auto& p : t->spec.inputs) EXPECT_FALSE(p.description.empty()) << p.name;
    for (const auto& p : t->spec.outputs) EXPECT_FALSE(p.description.empty()) << p.name;
    const auto file = files.find(name);
    ASSERT_NE(file, files.end()) << "no plugins/*/schemas/" << name << ".json";
    std::ifstream in(file->second);
    EXPECT_EQ(t->schema->json(), nlohmann::json::parse(in)) << file->second;
    EXPECT_NE(t->make(), nullptr);
    ++types;
  }
  EXPECT_EQ(types, files.size()) << "a schema file without a stage type, or the reverse";
}

}  // namespace
}  // namespace strata::runtime
