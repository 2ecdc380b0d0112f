// Every io writer reads its params from the schema's defaults alone: configured on its required
// params only, each stage starts, and its schema declares a default for every other param. What
// io.map_writer writes on {} shows its defaults and is compared with the schema's.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <string>

#include "map_writer.h"
#include "octomap_writer.h"
#include "strata/testing.h"
#include "test_dir.h"
#include "trajectory_writer.h"

namespace strata::io {
namespace {

namespace fs = std::filesystem;
using strata::testing::StageRunner;
using testing::TestDir;

// The schema's non-required properties that declare no default.
std::vector<std::string> optionalsWithoutDefault(const StageSpec& spec) {
  const nlohmann::json schema = nlohmann::json::parse(spec.params_schema);
  const nlohmann::json required = schema.value("required", nlohmann::json::array());
  std::vector<std::string> out;
  for (const auto& [key, property] : schema.at("properties").items()) {
    const bool is_required = std::find(required.begin(), required.end(), key) != required.end();
    if (!is_required && !property.contains("default")) out.push_back(key);
  }
  return out;
}

nlohmann::json schemaDefault(const StageSpec& spec, const std::string& key) {
  return nlohmann::json::parse(spec.params_schema).at("properties").at(key).at("default");
}

TEST(IoStages, EverySchemaDefaultIsWhatTheStageReadsFromEmptyParams) {
  TestDir dir;
  {
    EXPECT_TRUE(optionalsWithoutDefault(TrajectoryWriter::spec()).empty());
    StageRunner::Options options;
    options.unconnected = {TrajectoryWriter::kOdom.name, TrajectoryWriter::kTrajectory.name};
    auto runner = StageRunner::of<TrajectoryWriter>({{"path", (dir.path() / "traj.tum").string()}},
                                                    std::move(options));
    runner.finish();
    EXPECT_TRUE(fs::exists(dir.path() / "traj.tum"));
  }
  {
    const StageSpec spec = MapWriter::spec();
    EXPECT_TRUE(optionalsWithoutDefault(spec).empty());
    StageRunner::Options options;
    options.unconnected = {MapWriter::kLaser.name};
    auto runner =
        StageRunner::of<MapWriter>({{"path", (dir.path() / "map").string()}}, std::move(options));
    auto map = std::make_shared<msg::OccupancyGrid2D>();
    map->resolution = 0.1;
    map->width = 1;
    map->height = 1;
    map->probability = {0.9f};
    runner.push(MapWriter::kMap, map);
    runner.finish();
    const YAML::Node yaml = YAML::LoadFile((dir.path() / "map.yaml").string());
    EXPECT_DOUBLE_EQ(yaml["occupied_thresh"].as<double>(),
                     schemaDefault(spec, "occupied_thresh").get<double>());
    EXPECT_DOUBLE_EQ(yaml["free_thresh"].as<double>(),
                     schemaDefault(spec, "free_thresh").get<double>());
    EXPECT_EQ(fs::exists(dir.path() / "map.png"), schemaDefault(spec, "png").get<bool>());
  }
  {
    EXPECT_TRUE(optionalsWithoutDefault(OctomapWriter::spec()).empty());
    auto runner = StageRunner::of<OctomapWriter>({{"path", (dir.path() / "tree.bt").string()}});
    runner.finish();  // no tree: nothing written, a warning
    EXPECT_EQ(runner.warnings().size(), 1u);
  }
}

}  // namespace
}  // namespace strata::io
