// eval.detection under strata::testing::StageRunner: the figures of the last map, the JSON file,
// bad ground truth, no map, the schema's defaults.
#include "detection_stage.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "strata/testing.h"

namespace strata::evalstage {
namespace {

namespace fs = std::filesystem;
using strata::testing::StageRunner;

class DetectionEvalTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("strata_detection_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    // GT 4 x 1 at 1 m: obstacles in the two left cells (image row = grid row for one row).
    std::ofstream(dir_ / "gt.pgm", std::ios::binary)
        << std::string("P5\n4 1\n255\n\x00\x00\xfe\xfe", 15);
    std::ofstream(dir_ / "gt.yaml") << "image: gt.pgm\nresolution: 1.0\norigin: [0, 0, 0]\n";
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  StageRunner runner(nlohmann::json params) {
    StageRunner::Options options;
    if (!mask_wired_) options.unconnected = {DetectionEval::kMask.name};
    options.out_dir = dir_;
    return StageRunner::of<DetectionEval>(std::move(params), options);
  }
  static std::shared_ptr<msg::OccupancyGrid2D> grid(std::vector<float> cells) {
    auto m = std::make_shared<msg::OccupancyGrid2D>();
    m->resolution = 1.0;
    m->width = static_cast<std::uint32_t>(cells.size());
    m->height = 1;
    m->probability = std::move(cells);
    return m;
  }
  static nlohmann::json readJson(const fs::path& p) {
    std::ifstream in(p);
    return nlohmann::json::parse(in);
  }
  fs::path dir_;
  bool mask_wired_ = false;
};

TEST_F(DetectionEvalTest, ScoresTheLastMapAndWritesJson) {
  auto r = runner({{"ground_truth", (dir_ / "gt.yaml").string()},
                   {"path", "eval/fused.json"},
                   {"label", "fused"}});
  r.push(DetectionEval::kMap, grid({0.1f, 0.1f, 0.1f, 0.1f}));
  // The last map: one of two obstacles found, one free cell wrongly marked, one unknown.
  r.push(DetectionEval::kMap, grid({0.9f, 0.2f, 0.8f, msg::OccupancyGrid2D::kUnknown}));
  r.finish();
  std::ifstream in(dir_ / "eval/fused.json");
  ASSERT_TRUE(in.good());
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["metric"], "detection");
  EXPECT_EQ(j["label"], "fused");
  EXPECT_EQ(j["partial"], false);
  EXPECT_EQ(j["evaluated_cells"], 3);
  EXPECT_DOUBLE_EQ(j["detection_rate"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(j["false_obstacle_rate"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(j["iou"].get<double>(), 1.0 / 3.0);
  EXPECT_NE(r.log().find("detection rate 50.00 %"), std::string::npos) << r.log();
  EXPECT_EQ(r.counter("maps_evaluated"), 1);
  // Atomic: no temporary left beside it.
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir_ / "eval")) files += e.is_regular_file() ? 1 : 0;
  EXPECT_EQ(files, 1u);
}

TEST_F(DetectionEvalTest, AMaskInputScoresOverItsKnownCellsAndKeepsTheOwnFigures) {
  mask_wired_ = true;
  auto r = runner({{"ground_truth", (dir_ / "gt.yaml").string()}, {"path", "stereo.json"}});
  constexpr float kU = msg::OccupancyGrid2D::kUnknown;
  // The map knows only its one hit (own cells: 100 %); the mask (e.g. the fused map) knows all
  // four cells, so the second obstacle, unknown in the map, counts as missed.
  r.push(DetectionEval::kMap, grid({0.9f, kU, kU, kU}));
  r.push(DetectionEval::kMask, grid({0.9f, 0.1f, 0.1f, 0.1f}));
  r.finish();
  const nlohmann::json j = readJson(dir_ / "stereo.json");
  EXPECT_EQ(j["mask"], "mask map");
  EXPECT_EQ(j["evaluated_cells"], 4);
  EXPECT_EQ(j["unknown_in_mask_cells"], 3);
  EXPECT_DOUBLE_EQ(j["detection_rate"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(j["false_obstacle_rate"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(j["own_mask"]["detection_rate"].get<double>(), 1.0);
  EXPECT_EQ(j["own_mask"]["evaluated_cells"], 1);
  EXPECT_NE(r.log().find("over its own 1 known cells"), std::string::npos) << r.log();
}

TEST_F(DetectionEvalTest, AWiredMaskThatNeverArrivesWarnsAndScoresTheOwnCells) {
  mask_wired_ = true;
  auto r = runner({{"ground_truth", (dir_ / "gt.yaml").string()}, {"path", "laser.json"}});
  r.push(DetectionEval::kMap, grid({0.9f, msg::OccupancyGrid2D::kUnknown, 0.1f, 0.1f}));
  r.finish();
  const nlohmann::json j = readJson(dir_ / "laser.json");
  EXPECT_EQ(j["mask"], "own known cells");
  EXPECT_EQ(j["evaluated_cells"], 3);
  EXPECT_FALSE(j.contains("own_mask"));
  EXPECT_NE(r.log().find("received no map"), std::string::npos) << r.log();
}

TEST_F(DetectionEvalTest, MissingGroundTruthIsAnInputErrorAndNoMapOnlyWarns) {
  EXPECT_THROW(runner({{"ground_truth", (dir_ / "none.yaml").string()}}), InputError);
  auto r = runner({{"ground_truth", (dir_ / "gt.yaml").string()}, {"path", "x.json"}});
  r.finish();
  EXPECT_FALSE(fs::exists(dir_ / "x.json"));
  EXPECT_NE(r.log().find("no map received"), std::string::npos);
}

// eval.detection configures from its one required param (ground_truth); its schema declares a
// default for every other property, and those are what the stage reads: no file, the stage id
// as the label.
TEST_F(DetectionEvalTest, EverySchemaDefaultIsWhatTheStageReadsFromEmptyParams) {
  const StageSpec spec = DetectionEval::spec();
  const nlohmann::json schema = nlohmann::json::parse(spec.params_schema);
  EXPECT_EQ(schema["required"], nlohmann::json::array({"ground_truth"}));
  nlohmann::json defaults = nlohmann::json::object();
  for (const auto& [key, prop] : schema["properties"].items()) {
    if (key == "ground_truth") continue;
    EXPECT_TRUE(prop.contains("default")) << key;
    defaults[key] = prop.value("default", nlohmann::json());
  }
  const nlohmann::json required = {{"ground_truth", (dir_ / "gt.yaml").string()}};
  nlohmann::json filled = defaults;
  filled.update(required);
  EXPECT_EQ(strata::testing::filledParams(spec, required), filled);
  auto r = runner(required);
  EXPECT_EQ(r.params(), filled);
  const DetectionEval& s = r.as<DetectionEval>();
  EXPECT_EQ(defaults["path"], "");
  EXPECT_TRUE(s.outPath().empty());
  EXPECT_EQ(defaults["label"], "");
  EXPECT_EQ(s.label(), "stage");  // the stage id (StageRunner's default id)
}

}  // namespace
}  // namespace strata::evalstage
