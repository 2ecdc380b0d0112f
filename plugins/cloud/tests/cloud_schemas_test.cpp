// The cloud plugin as `strata` sees it: the schema files (draft 7, closed, every param with a
// default and a description, the limits the brief sets), the built plugin library loaded
// through the runtime's registry, and every stage configured from its spec's ports and its
// schema's defaults.
#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <string>

#include "cloud_test_util.h"
#include "depth_to_cloud.h"
#include "fake_stage_context.h"
#include "param_schema.h"
#include "plugin_registry.h"

namespace strata::cloud {
namespace {

using nlohmann::json;
using runtime::ParamSchema;
using strata::testing::FakeStageContext;

const char* const kTypes[] = {"depth.to_cloud", "cloud.voxel_grid", "cloud.outlier_removal",
                              "io.cloud_writer"};

json readSchema(const std::string& type) {
  std::ifstream in(std::string(STRATA_CLOUD_SCHEMA_DIR) + "/" + type + ".json");
  EXPECT_TRUE(in.good()) << type;
  return json::parse(in);
}

json defaultsOf(const std::string& type) {
  json params = json::object();
  ParamSchema(readSchema(type)).fillDefaults(params);
  return params;
}

bool accepts(const std::string& type, const json& params) {
  return ParamSchema(readSchema(type)).validate(params).empty();
}

TEST(CloudSchemas, AreClosedDraft7WithADefaultAndDescriptionPerParam) {
  for (const char* type : kTypes) {
    SCOPED_TRACE(type);
    const json schema = readSchema(type);
    EXPECT_EQ(schema["$schema"], "http://json-schema.org/draft-07/schema#");
    EXPECT_EQ(schema["title"], type);
    EXPECT_EQ(schema["type"], "object");
    EXPECT_EQ(schema["additionalProperties"], false);
    EXPECT_FALSE(schema.contains("required"));
    ASSERT_FALSE(schema["properties"].empty());
    for (const auto& [key, prop] : schema["properties"].items()) {
      EXPECT_TRUE(prop.contains("default")) << key;
      EXPECT_TRUE(prop.contains("description")) << key;
    }
    const ParamSchema compiled(schema);
    EXPECT_TRUE(compiled.validate(json::object()).empty());
    EXPECT_TRUE(compiled.validate(defaultsOf(type)).empty());
    EXPECT_FALSE(compiled.validate({{"no_such_param", 1}}).empty());
  }
}

TEST(CloudSchemas, DefaultsAreTheDocumentedOnes) {
  EXPECT_EQ(defaultsOf("depth.to_cloud"), json({{"frame", "camera"},
                                                {"camera_frame", "camera"},
                                                {"laser_frame", "base_laser"},
                                                {"max_depth", 0}}));
  const DepthToCloudOptions code;  // what configure() falls back to
  EXPECT_FALSE(code.laser_frame);
  EXPECT_EQ(code.camera_frame, "camera");
  EXPECT_EQ(code.laser_frame_id, "base_laser");
  EXPECT_EQ(code.max_depth, 0.0);
  EXPECT_EQ(defaultsOf("cloud.voxel_grid"),
            json({{"leaf_size", 0.05}, {"min_points_per_voxel", 1}}));
  EXPECT_EQ(defaultsOf("cloud.outlier_removal"), json({{"mean_k", 8}, {"stddev_mul", 1.0}}));
  EXPECT_EQ(defaultsOf("io.cloud_writer"),
            json({{"path", "clouds"}, {"format", "pcd"}, {"binary", true}, {"every", 1}}));
}

TEST(CloudSchemas, RuleOutWhatTheStagesCannotUse) {
  EXPECT_TRUE(accepts("depth.to_cloud", {{"frame", "laser"}, {"max_depth", 6.5}}));
  EXPECT_FALSE(accepts("depth.to_cloud", {{"frame", "world"}}));
  EXPECT_FALSE(accepts("depth.to_cloud", {{"max_depth", -1}}));
  EXPECT_FALSE(accepts("depth.to_cloud", {{"laser_frame", ""}}));
  EXPECT_TRUE(accepts("cloud.voxel_grid", {{"leaf_size", 0.001}, {"min_points_per_voxel", 3}}));
  EXPECT_FALSE(accepts("cloud.voxel_grid", {{"leaf_size", 0}}));
  EXPECT_FALSE(accepts("cloud.voxel_grid", {{"leaf_size", -0.1}}));
  EXPECT_FALSE(accepts("cloud.voxel_grid", {{"min_points_per_voxel", 0}}));
  EXPECT_FALSE(accepts("cloud.voxel_grid", {{"min_points_per_voxel", 1.5}}));
  EXPECT_TRUE(accepts("cloud.outlier_removal", {{"mean_k", 1}, {"stddev_mul", 0.01}}));
  EXPECT_FALSE(accepts("cloud.outlier_removal", {{"mean_k", 0}}));
  EXPECT_FALSE(accepts("cloud.outlier_removal", {{"stddev_mul", 0}}));
  EXPECT_TRUE(accepts("io.cloud_writer", {{"format", "ply"}, {"binary", false}, {"every", 5}}));
  EXPECT_FALSE(accepts("io.cloud_writer", {{"format", "las"}}));
  EXPECT_FALSE(accepts("io.cloud_writer", {{"every", 0}}));
  EXPECT_FALSE(accepts("io.cloud_writer", {{"path", ""}}));
}

// The plugin library as built: four types with the schemas above (embedded), whose stages
// configure against the ports their specs declare.
TEST(CloudPlugin, LoadsAndEveryStageConfiguresFromItsSpec) {
  runtime::PluginRegistry registry;
  ASSERT_TRUE(registry.loadLibrary(STRATA_CLOUD_PLUGIN_FILE))
      << (registry.refused().empty() ? "" : registry.refused()[0].reason);
  testing::TestDir dir;
  for (const char* type : kTypes) {
    SCOPED_TRACE(type);
    const runtime::StageType* t = registry.find(type);
    ASSERT_NE(t, nullptr);
    EXPECT_EQ(t->plugin_name, "cloud");
    EXPECT_EQ(t->schema->json(), readSchema(type));
    EXPECT_FALSE(t->spec.summary.empty());
    std::set<std::string> names;
    FakeStageContext ctx(defaultsOf(type));
    ctx.out_dir = dir.path();
    for (const PortSpec& p : t->spec.inputs) {
      EXPECT_FALSE(p.description.empty()) << p.name;
      ctx.declareInput(p.name, p.type.c_str(), true);
      names.insert("in " + p.name + ": " + p.type);
    }
    for (const PortSpec& p : t->spec.outputs) {
      EXPECT_FALSE(p.description.empty()) << p.name;
      ctx.declareOutput(p.name, p.type.c_str(), true);
      names.insert("out " + p.name + ": " + p.type);
    }
    const std::string type_name = type;
    if (type_name == "depth.to_cloud") {
      EXPECT_EQ(names, (std::set<std::string>{"in depth: DepthImage", "out cloud: PointCloud"}));
    } else if (type_name == "io.cloud_writer") {
      EXPECT_EQ(names, (std::set<std::string>{"in cloud: PointCloud"}));
    } else {
      EXPECT_EQ(names, (std::set<std::string>{"in cloud: PointCloud", "out cloud: PointCloud"}));
    }
    std::unique_ptr<Stage> stage = t->make();  // loads the library (in a child first)
    EXPECT_NO_THROW(stage->configure(ctx));
  }
  EXPECT_TRUE(std::filesystem::is_directory(dir.path() / "clouds"));
}

}  // namespace
}  // namespace strata::cloud
