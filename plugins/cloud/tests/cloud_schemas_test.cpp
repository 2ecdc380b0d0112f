// The cloud plugin's params as `strata` applies them: the schema files (draft 7, closed, every
// param with a default and a description, the limits the brief sets; each stage's embedded
// schema is its file), checked and default-filled as StageRunner and the runtime do, and what
// each stage reads from {} (the schema's defaults, nothing of its own). That the built library
// is accepted with these schemas is tests/built_plugins_test.cpp's (every plugin of the build).
#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <string>

#include "cloud_filters.h"
#include "cloud_test_util.h"
#include "cloud_writer.h"
#include "depth_to_cloud.h"
#include "strata/error.h"
#include "strata/testing.h"

namespace strata::cloud {
namespace {

using nlohmann::json;
using strata::testing::filledParams;
using strata::testing::StageRunner;

const char* const kTypes[] = {"depth.to_cloud", "cloud.voxel_grid", "cloud.outlier_removal",
                              "io.cloud_writer"};

json readSchema(const std::string& type) {
  std::ifstream in(std::string(STRATA_CLOUD_SCHEMA_DIR) + "/" + type + ".json");
  EXPECT_TRUE(in.good()) << type;
  return json::parse(in);
}

StageSpec specOf(const std::string& type) {
  for (const StageSpec& s : {DepthToCloudStage::spec(), VoxelGridStage::spec(),
                             OutlierRemovalStage::spec(), CloudWriterStage::spec()}) {
    if (s.type == type) return s;
  }
  ADD_FAILURE() << "no stage " << type;
  return {};
}

json defaultsOf(const std::string& type) { return filledParams(specOf(type)); }

bool accepts(const std::string& type, const json& params) {
  try {
    filledParams(specOf(type), params);
    return true;
  } catch (const InputError&) {
    return false;
  }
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
    EXPECT_EQ(json::parse(specOf(type).params_schema), schema);  // embedded = the file
    EXPECT_TRUE(accepts(type, json::object()));
    EXPECT_TRUE(accepts(type, defaultsOf(type)));
    EXPECT_FALSE(accepts(type, {{"no_such_param", 1}}));
  }
}

// Each stage configured on {} reads exactly its schema's defaults (the stages have no fallback
// values of their own): compared through what each exposes of its resolved params.
TEST(CloudStages, EverySchemaDefaultIsWhatTheStageReadsFromEmptyParams) {
  {
    const json d = defaultsOf("depth.to_cloud");
    auto runner = StageRunner::of<DepthToCloudStage>();
    const DepthToCloudOptions& o = runner.as<DepthToCloudStage>().options();
    EXPECT_EQ(o.laser_frame, d["frame"] == "laser");
    EXPECT_EQ(o.camera_frame, d["camera_frame"]);
    EXPECT_EQ(o.laser_frame_id, d["laser_frame"]);
    EXPECT_EQ(o.max_depth, d["max_depth"].get<double>());
  }
  {
    const json d = defaultsOf("cloud.voxel_grid");
    auto runner = StageRunner::of<VoxelGridStage>();
    EXPECT_EQ(runner.as<VoxelGridStage>().leafSize(), d["leaf_size"].get<double>());
    EXPECT_EQ(runner.as<VoxelGridStage>().minPointsPerVoxel(), d["min_points_per_voxel"]);
  }
  {
    const json d = defaultsOf("cloud.outlier_removal");
    auto runner = StageRunner::of<OutlierRemovalStage>();
    EXPECT_EQ(runner.as<OutlierRemovalStage>().meanK(), d["mean_k"]);
    EXPECT_EQ(runner.as<OutlierRemovalStage>().stddevMul(), d["stddev_mul"].get<double>());
  }
  {
    const json d = defaultsOf("io.cloud_writer");
    auto runner = StageRunner::of<CloudWriterStage>();
    const CloudWriterStage& w = runner.as<CloudWriterStage>();
    EXPECT_EQ(w.folder(), runner.outDir() / d["path"].get<std::string>());
    EXPECT_EQ(w.fileOptions().format == CloudFormat::kPly ? "ply" : "pcd", d["format"]);
    EXPECT_EQ(w.fileOptions().binary, d["binary"]);
    EXPECT_EQ(w.every(), d["every"]);
  }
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

}  // namespace
}  // namespace strata::cloud
