// PluginRegistry: loading the test plugins, refusing broken libraries before
// any of their code runs, the search path, duplicates and suggestions.
#include "plugin_registry.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>

namespace strata::runtime {
namespace {

namespace fs = std::filesystem;
using ::testing::Contains;
using ::testing::HasSubstr;
using ::testing::IsEmpty;
using ::testing::Not;

const fs::path kTestDir = STRATA_TEST_PLUGIN_DIR;
const fs::path kBrokenDir = STRATA_BROKEN_PLUGIN_DIR;

const RefusedLibrary* refusal(const PluginRegistry& r, const std::string& filename) {
  for (const auto& x : r.refused()) {
    if (x.file.filename() == filename) return &x;
  }
  return nullptr;
}

// Sets or unsets STRATA_PLUGIN_PATH for one test and restores it after.
class ScopedPluginPath {
 public:
  explicit ScopedPluginPath(const char* value) {
    if (const char* old = std::getenv("STRATA_PLUGIN_PATH")) old_ = old;
    if (value != nullptr) {
      setenv("STRATA_PLUGIN_PATH", value, 1);
    } else {
      unsetenv("STRATA_PLUGIN_PATH");
    }
  }
  ~ScopedPluginPath() {
    if (old_) {
      setenv("STRATA_PLUGIN_PATH", old_->c_str(), 1);
    } else {
      unsetenv("STRATA_PLUGIN_PATH");
    }
  }

 private:
  std::optional<std::string> old_;
};

TEST(PluginRegistry, LoadsTestPluginsWithSpecsAndPorts) {
  PluginRegistry r;
  r.loadDirectories({kTestDir});
  EXPECT_THAT(r.refused(), IsEmpty());
  ASSERT_EQ(r.loaded().size(), 1u);
  EXPECT_EQ(r.loaded()[0].filename(), "strata_test_plugins.so");

  const auto types = r.types();
  for (const char* t : {"test.source", "test.scale", "test.merge", "test.sink", "test.pose_source",
                        "test.throwing_configure"}) {
    EXPECT_THAT(types, Contains(t));
  }
  EXPECT_TRUE(std::is_sorted(types.begin(), types.end()));

  // A file probe crosses the manifest whole, magic bytes that are not UTF-8 included.
  const StageType* lines = r.find("test.lines");
  ASSERT_NE(lines, nullptr);
  EXPECT_EQ(lines->spec.probe.param, "path");
  EXPECT_EQ(lines->spec.probe.magic, std::vector<std::string>{"\x89TLG"});
  EXPECT_EQ(lines->spec.probe.line_prefixes, std::vector<std::string>{"TESTLOG"});
  EXPECT_EQ(lines->spec.probe.extensions, std::vector<std::string>{".testlog"});
  EXPECT_TRUE(lines->spec.probe.folder_entries.empty());
  EXPECT_TRUE(r.find("test.scale")->spec.probe.param.empty());

  const StageType* scale = r.find("test.scale");
  ASSERT_NE(scale, nullptr);
  EXPECT_EQ(scale->plugin_name, "test");
  EXPECT_EQ(scale->plugin_version, "0.1.0");
  EXPECT_EQ(scale->file.filename(), "strata_test_plugins.so");
  EXPECT_NE(scale->library, nullptr);
  EXPECT_EQ(scale->create, nullptr);  // a library type is made through its library (make())
  ASSERT_EQ(scale->spec.inputs.size(), 1u);
  EXPECT_EQ(scale->spec.inputs[0].name, "odom");
  EXPECT_EQ(scale->spec.inputs[0].type, "Odometry");
  EXPECT_TRUE(scale->spec.inputs[0].required);
  ASSERT_EQ(scale->spec.outputs.size(), 1u);
  EXPECT_EQ(scale->spec.outputs[0].type, "Odometry");

  const StageType* merge = r.find("test.merge");
  ASSERT_NE(merge, nullptr);
  ASSERT_EQ(merge->spec.inputs.size(), 2u);
  EXPECT_TRUE(merge->spec.inputs[0].required);
  EXPECT_FALSE(merge->spec.inputs[1].required);

  const StageType* pose = r.find("test.pose_source");
  ASSERT_NE(pose, nullptr);
  EXPECT_THAT(pose->spec.inputs, IsEmpty());
  ASSERT_EQ(pose->spec.outputs.size(), 1u);
  EXPECT_EQ(pose->spec.outputs[0].type, "Pose2D");

  // The factory really builds a stage, and it is a Source.
  const StageType* source = r.find("test.source");
  ASSERT_NE(source, nullptr);
  auto stage = source->make();
  ASSERT_NE(stage, nullptr);
  EXPECT_NE(dynamic_cast<Source*>(stage.get()), nullptr);

  EXPECT_EQ(r.find("test.nope"), nullptr);
}

TEST(PluginRegistry, SchemaDeclaresDefaults) {
  PluginRegistry r;
  r.loadDirectories({kTestDir});
  const StageType* source = r.find("test.source");
  ASSERT_NE(source, nullptr);
  ASSERT_NE(source->schema, nullptr);
  const auto& props = source->schema->json().at("properties");
  EXPECT_EQ(props.at("count").at("default"), 10);
  EXPECT_EQ(props.at("period_ms").at("default"), 100);
  EXPECT_EQ(props.at("start_ms").at("default"), 0);
  EXPECT_EQ(props.at("frame_id").at("default"), "odom");
  EXPECT_EQ(props.at("fail_at").at("default"), -1);

  const StageType* scale = r.find("test.scale");
  ASSERT_NE(scale, nullptr);
  EXPECT_EQ(scale->schema->json().at("properties").at("factor").at("default"), 1);

  const StageType* sink = r.find("test.sink");
  ASSERT_NE(sink, nullptr);
  EXPECT_THAT(sink->schema->json().at("required"), Contains("path"));
}

TEST(PluginRegistry, RefusesWrongAbiBeforeRunningAnyOfItsCode) {
  PluginRegistry r;
  // wrong_abi_plugin.so aborts in a static constructor: reaching the next line
  // proves it was never loaded.
  EXPECT_FALSE(r.loadLibrary(kBrokenDir / "wrong_abi_plugin.so"));
  ASSERT_EQ(r.refused().size(), 1u);
  const RefusedLibrary& x = r.refused()[0];
  EXPECT_EQ(x.file.filename(), "wrong_abi_plugin.so");
  EXPECT_THAT(x.reason, HasSubstr("built for plugin ABI 99"));
  EXPECT_THAT(x.reason, HasSubstr("this strata has ABI " + std::to_string(kPluginAbiVersion)));
  EXPECT_THAT(x.reason, HasSubstr("rebuild the plugin"));
  EXPECT_EQ(r.find("broken.wrong_abi"), nullptr);
  EXPECT_THAT(r.loaded(), IsEmpty());
}

TEST(PluginRegistry, RefusesLibraryWithoutDescriptor) {
  PluginRegistry r;
  EXPECT_FALSE(r.loadLibrary(kBrokenDir / "no_descriptor_plugin.so"));
  const RefusedLibrary* x = refusal(r, "no_descriptor_plugin.so");
  ASSERT_NE(x, nullptr);
  EXPECT_THAT(x->reason, HasSubstr("no strata_plugin_descriptor symbol (not a Strata plugin)"));
}

TEST(PluginRegistry, InspectsStrippedLibrariesToo) {
  // `strip` removes .symtab; the check must read the dynamic symbol table.
  const fs::path dir = kBrokenDir / "stripped";
  if (!fs::exists(dir)) GTEST_SKIP() << "no strip tool at build time";
  PluginRegistry r;
  EXPECT_TRUE(r.loadLibrary(dir / "zz_ok_plugin.so"));
  EXPECT_NE(r.find("broken_dir.ok"), nullptr);
  EXPECT_FALSE(r.loadLibrary(dir / "no_descriptor_plugin.so"));
  const RefusedLibrary* x = refusal(r, "no_descriptor_plugin.so");
  ASSERT_NE(x, nullptr);
  EXPECT_THAT(x->reason, HasSubstr("no strata_plugin_descriptor symbol"));
}

TEST(PluginRegistry, RefusesFileThatIsNotALibrary) {
  PluginRegistry r;
  EXPECT_FALSE(r.loadLibrary(kBrokenDir / "not_a_library.so"));
  const RefusedLibrary* x = refusal(r, "not_a_library.so");
  ASSERT_NE(x, nullptr);
  EXPECT_THAT(x->reason, HasSubstr("not a shared library"));
}

TEST(PluginRegistry, RefusesMissingFile) {
  PluginRegistry r;
  EXPECT_FALSE(r.loadLibrary(kBrokenDir / "does_not_exist.so"));
  ASSERT_EQ(r.refused().size(), 1u);
  EXPECT_THAT(r.refused()[0].reason, HasSubstr("not a shared library"));
}

TEST(PluginRegistry, RefusalsDoNotStopTheRestOfTheDirectory) {
  PluginRegistry r;
  r.loadDirectories({kBrokenDir, kTestDir});
  EXPECT_NE(refusal(r, "wrong_abi_plugin.so"), nullptr);
  EXPECT_NE(refusal(r, "no_descriptor_plugin.so"), nullptr);
  EXPECT_NE(refusal(r, "not_a_library.so"), nullptr);
  EXPECT_EQ(r.refused().size(), 3u);
  // zz_ok_plugin.so sorts after every refused file in the same directory.
  EXPECT_NE(r.find("broken_dir.ok"), nullptr);
  EXPECT_NE(r.find("test.source"), nullptr);
  EXPECT_EQ(r.loaded().size(), 2u);
}

TEST(PluginRegistry, MissingDirectoriesAreSkippedAndFilesLoadOnce) {
  PluginRegistry r;
  r.loadDirectories({"/nonexistent/strata/plugins", kTestDir, kTestDir / "."});
  EXPECT_TRUE(r.loadLibrary(kTestDir / ".." / "plugins" / "strata_test_plugins.so"));
  EXPECT_THAT(r.refused(), IsEmpty());
  EXPECT_EQ(r.loaded().size(), 1u);
}

TEST(PluginRegistry, DefaultSearchPathIsExeDirThenEnvironment) {
  {
    ScopedPluginPath env(nullptr);
    const auto path = PluginRegistry::defaultSearchPath();
    ASSERT_EQ(path.size(), 1u);
    // Next to the running binary: <build>/bin/framework_tests -> <build>/lib/strata/plugins.
    EXPECT_EQ(path[0].filename(), "plugins");
    EXPECT_EQ(path[0].parent_path().filename(), "strata");
    EXPECT_THAT(path, Not(Contains(kTestDir)));

    PluginRegistry r;
    r.loadDirectories(path);
    EXPECT_EQ(r.find("test.source"), nullptr);
    EXPECT_THAT(r.types(), Not(Contains("test.scale")));
  }
  {
    const std::string value = "::" + kTestDir.string() + ":/nonexistent:";
    ScopedPluginPath env(value.c_str());
    const auto path = PluginRegistry::defaultSearchPath();
    ASSERT_EQ(path.size(), 3u);  // empty entries skipped
    EXPECT_EQ(path[1], kTestDir);
    EXPECT_EQ(path[2], fs::path("/nonexistent"));

    PluginRegistry r;
    r.loadDirectories(path);
    EXPECT_NE(r.find("test.source"), nullptr);
  }
}

TEST(PluginRegistry, DuplicateTypeFromAnotherFileIsRefusedNamingBoth) {
  // A copy of the test plugin under another name declares the same types.
  const fs::path dir = fs::temp_directory_path() / ("strata_dup_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const fs::path copy = dir / "copy_of_test_plugins.so";
  fs::copy_file(kTestDir / "strata_test_plugins.so", copy, fs::copy_options::overwrite_existing);

  PluginRegistry r;
  EXPECT_TRUE(r.loadLibrary(kTestDir / "strata_test_plugins.so"));
  EXPECT_FALSE(r.loadLibrary(copy));
  const RefusedLibrary* x = refusal(r, "copy_of_test_plugins.so");
  ASSERT_NE(x, nullptr);
  EXPECT_THAT(x->reason, HasSubstr("already registered"));
  EXPECT_THAT(x->reason, HasSubstr("strata_test_plugins.so"));
  EXPECT_THAT(x->reason, HasSubstr("copy_of_test_plugins.so"));
  // The first registration stands.
  ASSERT_NE(r.find("test.source"), nullptr);
  EXPECT_EQ(r.find("test.source")->file.filename(), "strata_test_plugins.so");
  fs::remove_all(dir);
}

// In-process stage types, for addBuiltin.
class Builtin : public Stage {
 public:
  static StageSpec spec() {
    StageSpec s;
    s.type = "builtin.echo";
    s.summary = "in-process";
    return s;
  }
};
class ClashesWithTestSource : public Stage {
 public:
  static StageSpec spec() {
    StageSpec s;
    s.type = "test.source";
    return s;
  }
};
class BadName : public Stage {
 public:
  static StageSpec spec() {
    StageSpec s;
    s.type = "NoFamily";
    return s;
  }
};

template <class... S>
StrataPluginDescriptor descriptorOf(const char* name) {
  return {kPluginAbiVersion, name, "1.0", detail::StageFactories<S...>::kList,
          sizeof(detail::StageFactories<S...>::kList) / sizeof(StageFactory)};
}

TEST(PluginRegistry, AddBuiltinRegistersInProcessTypes) {
  PluginRegistry r;
  r.addBuiltin(descriptorOf<Builtin>("builtin"));
  const StageType* t = r.find("builtin.echo");
  ASSERT_NE(t, nullptr);
  EXPECT_EQ(t->library, nullptr);
  EXPECT_TRUE(t->file.empty());
  EXPECT_EQ(t->plugin_name, "builtin");
  // No params schema: an object without keys.
  ASSERT_NE(t->schema, nullptr);
  EXPECT_EQ(t->schema->json().at("type"), "object");
  EXPECT_EQ(t->schema->json().at("additionalProperties"), false);
  EXPECT_NE(t->make(), nullptr);
}

TEST(PluginRegistry, AddBuiltinRejectsDuplicateAndInvalidNames) {
  PluginRegistry r;
  r.loadDirectories({kTestDir});
  try {
    r.addBuiltin(descriptorOf<ClashesWithTestSource>("clash"));
    FAIL() << "duplicate type accepted";
  } catch (const std::logic_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("test.source"));
    EXPECT_THAT(e.what(), HasSubstr("strata_test_plugins.so"));
  }
  EXPECT_EQ(r.find("test.source")->plugin_name, "test");
  EXPECT_THROW(r.addBuiltin(descriptorOf<BadName>("bad")), std::logic_error);
  EXPECT_EQ(r.find("NoFamily"), nullptr);
  // A plugin is taken whole or not at all.
  EXPECT_THROW(r.addBuiltin(descriptorOf<Builtin, BadName>("half")), std::logic_error);
  EXPECT_EQ(r.find("builtin.echo"), nullptr);
}

const fs::path kFixtureDir = STRATA_FIXTURE_DIR;

TEST(PluginRegistry, ListsALibraryFromItsManifestAndRefusesItWhenItAbortsOnLoad) {
  PluginRegistry r;
  // The library aborts as soon as it is loaded: it is registered from its manifest alone.
  ASSERT_TRUE(r.loadLibrary(kFixtureDir / "fixture_abort_on_load.so"));
  const StageType* t = r.find("fixture.abort_on_load");
  ASSERT_NE(t, nullptr);
  EXPECT_EQ(t->plugin_name, "fixture");
  ASSERT_EQ(t->spec.outputs.size(), 1u);
  EXPECT_EQ(t->spec.outputs[0].name, "odom");
  EXPECT_EQ(t->spec.outputs[0].type, "Odometry");
  // Making a stage loads it in a child first: the abort stays there.
  try {
    (void)t->make();
    FAIL() << "a library that aborts on load was loaded";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("fixture_abort_on_load.so"));
    EXPECT_THAT(e.what(), HasSubstr("crashed (signal 6, SIGABRT)"));
  }
  EXPECT_THAT(t->library->load(), HasSubstr("SIGABRT"));  // the same answer, not a retry
}

TEST(PluginRegistry, RefusesAnotherToolchainFromTheFileNamingTheField) {
  PluginRegistry r;
  EXPECT_FALSE(r.loadLibrary(kFixtureDir / "fixture_string_abi.so"));
  EXPECT_FALSE(r.loadLibrary(kFixtureDir / "fixture_other_abi.so"));
  EXPECT_FALSE(r.loadLibrary(kFixtureDir / "fixture_bad_schema.so"));
  const RefusedLibrary* abi = refusal(r, "fixture_string_abi.so");
  ASSERT_NE(abi, nullptr);
  EXPECT_THAT(abi->reason, HasSubstr("built with C++ string ABI 0"));
  EXPECT_THAT(abi->reason, HasSubstr("this strata with 1"));
  EXPECT_THAT(refusal(r, "fixture_other_abi.so")->reason, HasSubstr("built for plugin ABI 2"));
  EXPECT_THAT(refusal(r, "fixture_bad_schema.so")->reason,
              HasSubstr("\"fixture.bad_schema\" has an unusable params schema"));
  // Each refused library's types are known, to name the library when a pipeline asks for one.
  for (const char* type : {"fixture.string_abi", "fixture.other_abi", "fixture.bad_schema"}) {
    SCOPED_TRACE(type);
    EXPECT_EQ(r.find(type), nullptr);
    ASSERT_NE(r.refusedFor(type), nullptr);
  }
  EXPECT_EQ(r.refusedFor("fixture.string_abi")->file.filename(), "fixture_string_abi.so");
}

TEST(ToolchainMismatch, NamesEachDifferingFieldAndIgnoresABoostFreePlugin) {
  const std::string ours = "cxx11_abi=1;compiler=gcc-12;eigen=3.4.0;spdlog=1.10.0;fmt=90100;boost=1_74";
  EXPECT_EQ(toolchainMismatch(ours, ours), "");
  EXPECT_EQ(toolchainMismatch("cxx11_abi=1;compiler=gcc-12;eigen=3.4.0;spdlog=1.10.0;fmt=90100;boost=none",
                              ours),
            "");
  const std::string other = toolchainMismatch(
      "cxx11_abi=1;compiler=clang-15;eigen=3.3.9;spdlog=1.10.0;fmt=90100;boost=1_74", ours);
  EXPECT_THAT(other, HasSubstr("compiler clang-15, this strata with gcc-12"));
  EXPECT_THAT(other, HasSubstr("Eigen 3.3.9, this strata with 3.4.0"));
  EXPECT_THAT(other, Not(HasSubstr("spdlog")));
  EXPECT_THAT(toolchainMismatch("garbage", ours), HasSubstr("C++ string ABI (unknown)"));
}

TEST(PluginRegistry, CrossParamChecksOfALibraryRunInAChildProcess) {
  PluginRegistry r;
  r.loadDirectories({kTestDir});
  const StageType* t = r.find("test.window");
  ASSERT_NE(t, nullptr);
  ASSERT_TRUE(t->has_check_params);
  EXPECT_EQ(t->spec.check_params, nullptr);  // not this process's code
  const auto bad = t->checkParams({{"lo", 2.0}, {"hi", 1.0}, {"crash_check", false}});
  ASSERT_EQ(bad.size(), 1u);
  EXPECT_EQ(bad[0].first, "hi");
  EXPECT_EQ(bad[0].second, "must be above lo (2.0)");
  EXPECT_TRUE(t->checkParams({{"lo", 0.0}, {"hi", 1.0}, {"crash_check", false}}).empty());
  // A hook that aborts is one problem with no key, and this process goes on.
  const auto crashed = t->checkParams({{"lo", 0.0}, {"hi", 1.0}, {"crash_check", true}});
  ASSERT_EQ(crashed.size(), 1u);
  EXPECT_EQ(crashed[0].first, "");
  EXPECT_THAT(crashed[0].second, HasSubstr("SIGABRT"));
  EXPECT_THAT(crashed[0].second, HasSubstr("strata_test_plugins.so"));
}

TEST(PluginRegistry, ClosestSuggestsNearbyTypes) {
  PluginRegistry r;
  r.loadDirectories({kTestDir});
  const auto s = r.closest("test.sorce");
  ASSERT_FALSE(s.empty());
  EXPECT_EQ(s[0], "test.source");
  EXPECT_LE(s.size(), 3u);
  EXPECT_EQ(r.closest("test.sorce", 1), std::vector<std::string>{"test.source"});
  EXPECT_THAT(r.closest("tset.scale"), Contains("test.scale"));
  // Nothing resembles this: no suggestion rather than a random one.
  EXPECT_THAT(r.closest("lidar.voxel_grid_filter"), IsEmpty());
  // The right family is a good hint even when the name is far off.
  EXPECT_THAT(r.closest("test.completely_different"), Not(IsEmpty()));
}

TEST(EditDistance, Levenshtein) {
  EXPECT_EQ(editDistance("", ""), 0u);
  EXPECT_EQ(editDistance("abc", ""), 3u);
  EXPECT_EQ(editDistance("", "abc"), 3u);
  EXPECT_EQ(editDistance("kitten", "sitting"), 3u);
  EXPECT_EQ(editDistance("test.sorce", "test.source"), 1u);
  EXPECT_EQ(editDistance("flaw", "lawn"), 2u);
  EXPECT_EQ(editDistance("same", "same"), 0u);
}

}  // namespace
}  // namespace strata::runtime
