// eval.detection through a fake StageContext: the figures of the last map, the JSON file, bad
// ground truth, no map.
#include "detection_stage.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "fake_stage_context.h"

namespace strata::evalstage {
namespace {

namespace fs = std::filesystem;
using strata::testing::FakeStageContext;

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
  std::unique_ptr<FakeStageContext> context(nlohmann::json params) {
    auto ctx = std::make_unique<FakeStageContext>(std::move(params));
    ctx->declareInput("map", msg::OccupancyGrid2D::kTypeName, true);
    ctx->declareInput("mask", msg::OccupancyGrid2D::kTypeName, mask_wired_);
    ctx->out_dir = dir_;
    return ctx;
  }
  static Input mapInput(const FakeStageContext& ctx, std::vector<float> cells,
                        const char* port = "map") {
    auto m = std::make_shared<msg::OccupancyGrid2D>();
    m->resolution = 1.0;
    m->width = static_cast<std::uint32_t>(cells.size());
    m->height = 1;
    m->probability = std::move(cells);
    return Input(ctx.inputIndex(port), std::move(m));
  }
  static nlohmann::json readJson(const fs::path& p) {
    std::ifstream in(p);
    return nlohmann::json::parse(in);
  }
  fs::path dir_;
  bool mask_wired_ = false;
};

TEST_F(DetectionEvalTest, ScoresTheLastMapAndWritesJson) {
  auto ctx = context({{"ground_truth", (dir_ / "gt.yaml").string()},
                      {"path", "eval/fused.json"},
                      {"label", "fused"}});
  DetectionEval s;
  s.configure(*ctx);
  s.process(mapInput(*ctx, {0.1f, 0.1f, 0.1f, 0.1f}));
  // The last map: one of two obstacles found, one free cell wrongly marked, one unknown.
  s.process(mapInput(*ctx, {0.9f, 0.2f, 0.8f, msg::OccupancyGrid2D::kUnknown}));
  s.finish();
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
  EXPECT_NE(ctx->logText().find("detection rate 50.00 %"), std::string::npos) << ctx->logText();
  EXPECT_EQ(ctx->counterValue("maps_evaluated"), 1);
  // Atomic: no temporary left beside it.
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir_ / "eval")) files += e.is_regular_file() ? 1 : 0;
  EXPECT_EQ(files, 1u);
}

TEST_F(DetectionEvalTest, AMaskInputScoresOverItsKnownCellsAndKeepsTheOwnFigures) {
  mask_wired_ = true;
  auto ctx = context({{"ground_truth", (dir_ / "gt.yaml").string()}, {"path", "stereo.json"}});
  DetectionEval s;
  s.configure(*ctx);
  constexpr float kU = msg::OccupancyGrid2D::kUnknown;
  // The map knows only its one hit (own cells: 100 %); the mask (e.g. the fused map) knows all
  // four cells, so the second obstacle, unknown in the map, counts as missed.
  s.process(mapInput(*ctx, {0.9f, kU, kU, kU}));
  s.process(mapInput(*ctx, {0.9f, 0.1f, 0.1f, 0.1f}, "mask"));
  s.finish();
  const nlohmann::json j = readJson(dir_ / "stereo.json");
  EXPECT_EQ(j["mask"], "mask map");
  EXPECT_EQ(j["evaluated_cells"], 4);
  EXPECT_EQ(j["unknown_in_mask_cells"], 3);
  EXPECT_DOUBLE_EQ(j["detection_rate"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(j["false_obstacle_rate"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(j["own_mask"]["detection_rate"].get<double>(), 1.0);
  EXPECT_EQ(j["own_mask"]["evaluated_cells"], 1);
  EXPECT_NE(ctx->logText().find("over its own 1 known cells"), std::string::npos) << ctx->logText();
}

TEST_F(DetectionEvalTest, AWiredMaskThatNeverArrivesWarnsAndScoresTheOwnCells) {
  mask_wired_ = true;
  auto ctx = context({{"ground_truth", (dir_ / "gt.yaml").string()}, {"path", "laser.json"}});
  DetectionEval s;
  s.configure(*ctx);
  s.process(mapInput(*ctx, {0.9f, msg::OccupancyGrid2D::kUnknown, 0.1f, 0.1f}));
  s.finish();
  const nlohmann::json j = readJson(dir_ / "laser.json");
  EXPECT_EQ(j["mask"], "own known cells");
  EXPECT_EQ(j["evaluated_cells"], 3);
  EXPECT_FALSE(j.contains("own_mask"));
  EXPECT_NE(ctx->logText().find("received no map"), std::string::npos) << ctx->logText();
}

TEST_F(DetectionEvalTest, MissingGroundTruthIsAnInputErrorAndNoMapOnlyWarns) {
  auto bad = context({{"ground_truth", (dir_ / "none.yaml").string()}});
  DetectionEval s;
  EXPECT_THROW(s.configure(*bad), InputError);
  auto ctx = context({{"ground_truth", (dir_ / "gt.yaml").string()}, {"path", "x.json"}});
  DetectionEval t;
  t.configure(*ctx);
  t.finish();
  EXPECT_FALSE(fs::exists(dir_ / "x.json"));
  EXPECT_NE(ctx->logText().find("no map received"), std::string::npos);
}

}  // namespace
}  // namespace strata::evalstage
