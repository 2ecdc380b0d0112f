// The paper's Table 1 (Lin et al., JISE 2012, section 4.2) on the simulated paper room, end to end
// as a user runs it: `strata sim scenes/paper_room.yaml`, then `strata run
// pipelines/paper_2p5d.yaml` (laser SLAM, BM stereo, the stereo grid, max-fuse, eval.detection
// of each map against the simulator's ground truth), and the eval JSON read back.
//
// What must hold (issue 6): the laser alone misses the table tops (detection rate below 60 %),
// the fused map finds at least 90 % of the obstacle cells with at most 5 % of the free cells
// marked obstacle, and the stereo grid lands in between. The three maps are ranked over the same
// cells, those the run discovered (the pipeline wires the fused map into each eval's `mask`);
// the figures over each map's own known cells are checked too, where they are meaningful.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "test_support.h"

namespace {

struct Scores {
  double detection = 0.0;
  double false_obstacle = 0.0;
  double iou = 0.0;
  long evaluated = 0;
  std::string mask;
  double own_detection = 0.0;  // over the map's own known cells
};

// Runs `strata args` with stdout and stderr to files in `dir`; the exit code, or -1.
int strata(const std::string& args, const std::filesystem::path& dir) {
  const std::string cmd = "'" STRATA_BINARY "' " + args + " >'" + (dir / "stdout.txt").string() +
                          "' 2>'" + (dir / "stderr.txt").string() + "'";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

Scores read(const std::filesystem::path& json) {
  std::ifstream in(json);
  const nlohmann::json j = nlohmann::json::parse(in);
  const nlohmann::json& own = j.contains("own_mask") ? j.at("own_mask") : j;
  return {j.at("detection_rate").get<double>(),
          j.at("false_obstacle_rate").get<double>(),
          j.at("iou").get<double>(),
          j.at("evaluated_cells").get<long>(),
          j.at("mask").get<std::string>(),
          own.at("detection_rate").get<double>()};
}

TEST(PaperRoomTable1, LaserBelowStereoBelowFusedAtNinetyPercentWithFewFalseObstacles) {
  if (!STRATA_HAVE_PLUGINS) GTEST_SKIP() << "built without plugins";
  const strata::testing::TempDir tmp("strata_table1");
  const std::string room = (tmp / "room").string();
  ASSERT_EQ(strata("sim '" STRATA_SOURCE_DIR "/scenes/paper_room.yaml' '" + room + "'", tmp.path()),
            0)
      << strata::testing::readFile(tmp / "stderr.txt");
  const std::string out = (tmp / "run").string();
  const std::string gt = room + "/ground_truth.yaml";
  std::string args = "run '" STRATA_SOURCE_DIR "/pipelines/paper_2p5d.yaml' -q --out '" + out +
                     "' --set 'log.path=" + room + "'";
  for (const char* stage : {"eval_laser", "eval_stereo", "eval_fused"}) {
    args += std::string(" --set '") + stage + ".ground_truth=" + gt + "'";
  }
  ASSERT_EQ(strata(args, tmp.path()), 0) << strata::testing::readFile(tmp / "stderr.txt");

  const Scores laser = read(tmp / "run" / "laser_eval.json");
  const Scores stereo = read(tmp / "run" / "stereo_eval.json");
  const Scores fused = read(tmp / "run" / "fused_eval.json");
  std::printf("Table 1 (paper: laser 48.45 %%, stereo 78.71 %%, fused 80.12 %%)\n");
  for (const auto& [name, s] : {std::pair{"laser", laser}, {"stereo", stereo}, {"fused", fused}}) {
    std::printf(
        "  %-6s detection %6.2f %%  false obstacles %5.2f %%  IoU %6.2f %%  (own cells: %6.2f "
        "%%)\n",
        name, 100 * s.detection, 100 * s.false_obstacle, 100 * s.iou, 100 * s.own_detection);
  }
  // One set of cells for all three: the fused map's known cells.
  EXPECT_EQ(laser.mask, "mask map");
  EXPECT_EQ(stereo.mask, "mask map");
  EXPECT_EQ(laser.evaluated, fused.evaluated);
  EXPECT_EQ(stereo.evaluated, fused.evaluated);
  EXPECT_LT(laser.detection, 0.60) << "the laser plane passes under the table tops";
  EXPECT_LT(laser.own_detection, 0.60) << "also over the laser map's own known cells";
  EXPECT_GE(fused.detection, 0.90);
  EXPECT_LE(fused.false_obstacle, 0.05);
  EXPECT_GT(stereo.detection, laser.detection + 0.3) << "the stereo grid sees the table tops";
  EXPECT_LE(stereo.detection, fused.detection) << "max-fuse keeps every stereo obstacle";
  // The fused map is the one to navigate by: its overlap with the truth beats the laser's.
  EXPECT_GT(fused.iou, laser.iou);
}

}  // namespace
