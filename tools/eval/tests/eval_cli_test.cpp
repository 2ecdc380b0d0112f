// `strata eval` as a user runs it: dispatch on file kinds, JSON output, exit codes, and the
// relations metric of MIT CSAIL's odometry from `strata run pipelines/carmen_odometry.yaml`.
#include <gtest/gtest.h>
#include <octomap/OcTree.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>

#include "test_support.h"

namespace {

namespace fs = std::filesystem;

struct Result {
  int exit_code = -1;
  std::string out;
  std::string err;
};

class EvalCli : public ::testing::Test {
 protected:

  // Runs `cd cwd && strata args` through the shell (args already quoted where needed).
  Result strata(const std::string& args, const fs::path& cwd) {
    const fs::path out = dir_ / "stdout.txt", err = dir_ / "stderr.txt";
    const std::string cmd = "cd '" + cwd.string() + "' && '" + STRATA_BINARY + "' " + args + " >'" +
                            out.string() + "' 2>'" + err.string() + "'";
    const int status = std::system(cmd.c_str());
    Result r;
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = read(out);
    r.err = read(err);
    return r;
  }
  static std::string read(const fs::path& p) {
    std::ifstream in(p);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }
  fs::path write(const std::string& name, const std::string& text) {
    std::ofstream(dir_ / name) << text;
    return dir_ / name;
  }

  strata::testing::TempDir tmp_{"strata_eval_test"};
  const fs::path& dir_ = tmp_.path();
};

TEST_F(EvalCli, AteOfAShiftedCopyIsZeroAndTheKindComesFromTheNames) {
  std::string gt, est;
  for (int i = 0; i < 50; ++i) {
    const double x = 0.1 * i, y = 0.02 * i * i;
    char line[128];
    std::snprintf(line, sizeof line, "%d.5 %.9f %.9f 0 0 0 0 1\n", 100 + i, x, y);
    gt += line;
    std::snprintf(line, sizeof line, "%d.505 %.9f %.9f 0 0 0 0 1\n", 100 + i, x + 3.0, y - 1.0);
    est += line;
  }
  write("gt.tum", gt);
  write("est.txt", est);
  for (const std::string& cmd : {"eval traj est.txt gt.tum --json", "eval est.txt gt.tum --json"}) {
    const Result r = strata(cmd, dir_);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["metric"], "ate");
    EXPECT_EQ(j["pairs"], 50);
    EXPECT_EQ(j["alignment"], "SE(2)");
    EXPECT_LT(j["rmse_m"].get<double>(), 1e-6);
  }
  // Pairs need stamps within --max-dt: 5 ms off fails at 1 ms.
  const Result tight = strata("eval traj est.txt gt.tum --max-dt 0.001", dir_);
  EXPECT_EQ(tight.exit_code, 2);
  EXPECT_NE(tight.err.find("at least 2 are needed"), std::string::npos) << tight.err;
  const Result table = strata("eval traj est.txt gt.tum", dir_);
  EXPECT_EQ(table.exit_code, 0);
  EXPECT_NE(table.out.find("absolute trajectory error"), std::string::npos) << table.out;
}

TEST_F(EvalCli, BadOperandsAreInputErrors) {
  write("a.tum", "1 0 0 0 0 0 0 1\n");
  write("m.pgm", "P5\n1 1\n255\n");
  const Result map = strata("eval m.pgm m.pgm", dir_);
  EXPECT_EQ(map.exit_code, 2);
  EXPECT_NE(map.err.find("without a map_server YAML"), std::string::npos) << map.err;
  EXPECT_EQ(strata("eval map m.pgm m.pgm", dir_).exit_code, 2);
  const Result unknown = strata("eval a.tum b.foo", dir_);
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_NE(unknown.err.find("cannot tell what to compare"), std::string::npos) << unknown.err;
  const Result missing = strata("eval traj a.tum nothere.relations", dir_);
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("no such file"), std::string::npos) << missing.err;
  EXPECT_EQ(strata("eval traj a.tum", dir_).exit_code, 2);
  write("bad.tum", "1 2 3\n");
  const Result bad = strata("eval traj bad.tum a.tum", dir_);
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("bad.tum:1: expected 8 fields"), std::string::npos) << bad.err;
}

TEST_F(EvalCli, RelationsWithUnmatchedStamps) {
  write("est.tum",
        "10.0 0 0 0 0 0 0 1\n"
        "11.0 1 0 0 0 0 0 1\n"
        "12.0 2.5 0 0 0 0 0 1\n");
  // True: 1 m per second; the third stamp of the last relation matches no pose.
  write("gt.relations",
        "10.0 11.0 1 0 0 0 0 0\n"
        "11.0005 12.0 1 0 0 0 0 0\n"
        "11.0 12.5 1 0 0 0 0 0\n");
  const Result r = strata("eval est.tum gt.relations --json", dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["metric"], "relations");
  EXPECT_EQ(j["relations"], 3);
  EXPECT_EQ(j["n"], 2);
  EXPECT_EQ(j["unmatched"], 1);
  EXPECT_NEAR(j["trans_mean_m"].get<double>(), 0.25, 1e-9);  // errors 0 and 0.5
  EXPECT_NEAR(j["trans_std_m"].get<double>(), 0.25, 1e-9);
  EXPECT_NEAR(j["rot_mean_deg"].get<double>(), 0.0, 1e-9);
}

TEST_F(EvalCli, MitCsailOdometryOnTheRelations) {
  if (!STRATA_HAVE_PLUGINS) GTEST_SKIP() << "plugins not built";
  if (!fs::exists(STRATA_MIT_CSAIL_CLF) || !fs::exists(STRATA_MIT_CSAIL_RELATIONS)) {
    GTEST_SKIP() << "MIT CSAIL data not found next to the repository";
  }
  // The default pipeline, run as the README says, from the repository root.
  const Result run =
      strata("run pipelines/carmen_odometry.yaml -q --no-progress --out '" + dir_.string() + "'",
             STRATA_SOURCE_DIR);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const fs::path traj = dir_ / "odometry.tum";
  ASSERT_TRUE(fs::exists(traj));
  const Result r = strata(
      "eval traj '" + traj.string() + "' '" + std::string(STRATA_MIT_CSAIL_RELATIONS) + "' --json",
      dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["relations"], 1172);
  EXPECT_EQ(j["n"], 1172);  // every relation stamp is a scan stamp, so every one matches
  EXPECT_EQ(j["unmatched"], 0);
  EXPECT_GT(j["trans_mean_m"].get<double>(), 0.0);  // odometry drifts; no published figure
  std::cout << "MIT CSAIL odometry, relations metric: " << j.dump() << "\n";
  const Result table = strata(
      "eval '" + traj.string() + "' '" + std::string(STRATA_MIT_CSAIL_RELATIONS) + "'", dir_);
  EXPECT_EQ(table.exit_code, 0);
  std::cout << table.out;
}

}  // namespace

TEST_F(EvalCli, MapDetectionRateAsJsonAndAsATable) {
  // GT 2 x 2: obstacles on the bottom row (image row 1), free on top. The map, same lattice:
  // one obstacle found, one free cell marked, the other free cell unknown.
  write("gt.pgm", std::string("P5\n2 2\n255\n\xfe\xfe\x00\x00", 15));
  write("gt.yaml",
        "image: gt.pgm\nresolution: 0.5\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n");
  write("map.pgm", std::string("P5\n2 2\n255\n\x00\xcd\x00\xfe", 15));
  write("map.yaml",
        "image: map.pgm\nresolution: 0.5\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n");
  for (const std::string cmd : {"eval map map.yaml gt.yaml --json", "eval map.yaml gt.yaml --json",
                                "eval map.pgm gt.pgm --json"}) {
    const Result r = strata(cmd, dir_);
    ASSERT_EQ(r.exit_code, 0) << cmd << ": " << r.err;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["metric"], "map");
    EXPECT_EQ(j["evaluated_cells"], 3);
    EXPECT_EQ(j["true_obstacle_cells"], 2);
    EXPECT_DOUBLE_EQ(j["detection_rate"].get<double>(), 0.5);
    EXPECT_DOUBLE_EQ(j["false_obstacle_rate"].get<double>(), 1.0);
    EXPECT_DOUBLE_EQ(j["iou"].get<double>(), 1.0 / 3.0);
  }
  const Result table = strata("eval map map.yaml gt.yaml", dir_);
  ASSERT_EQ(table.exit_code, 0) << table.err;
  EXPECT_NE(table.out.find("detection rate"), std::string::npos) << table.out;
  EXPECT_NE(table.out.find("50.00 %"), std::string::npos) << table.out;
  const Result missing = strata("eval map map.yaml nothere.yaml", dir_);
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("no such file"), std::string::npos) << missing.err;
}

TEST_F(EvalCli, MapWithAMaskCountsTheMasksKnownCells) {
  write("gt.pgm", std::string("P5\n2 2\n255\n\xfe\xfe\x00\x00", 15));
  write("gt.yaml", "image: gt.pgm\nresolution: 0.5\norigin: [0.0, 0.0, 0.0]\n");
  // The map: one obstacle found, one free cell marked, the other free cell unknown.
  write("map.pgm", std::string("P5\n2 2\n255\n\x00\xcd\x00\xfe", 15));
  write("map.yaml", "image: map.pgm\nresolution: 0.5\norigin: [0.0, 0.0, 0.0]\n");
  // The mask knows all four cells: the map's unknown free cell now counts, as correctly free.
  const Result r = strata("eval map map.yaml gt.yaml --mask gt.yaml --json", dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["mask"], "mask map");
  EXPECT_EQ(j["evaluated_cells"], 4);
  EXPECT_EQ(j["unknown_in_mask_cells"], 1);
  EXPECT_DOUBLE_EQ(j["detection_rate"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(j["false_obstacle_rate"].get<double>(), 0.5);
  const Result table = strata("eval map map.yaml gt.yaml --mask gt.pgm", dir_);
  ASSERT_EQ(table.exit_code, 0) << table.err;
  EXPECT_NE(table.out.find("known in the mask"), std::string::npos) << table.out;

  const Result missing = strata("eval map map.yaml gt.yaml --mask nothere.yaml", dir_);
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("nothere.yaml"), std::string::npos) << missing.err;
  write("a.tum", "0 0 0 0 0 0 0 1\n");
  const Result traj = strata("eval traj a.tum a.tum --mask gt.yaml", dir_);
  EXPECT_EQ(traj.exit_code, 2);
  EXPECT_NE(traj.err.find("--mask applies to maps"), std::string::npos) << traj.err;
}

namespace {

// A ground truth of two occupied voxels, (0, 0, 0) and (40, 0, 0) (2 m apart), with free voxels
// between them; and a map that finds the first, sees the second free and invents one at 1 m.
void writeVoxelTrees(const fs::path& dir, double map_resolution) {
  octomap::OcTree gt(0.05), map(map_resolution);
  auto set = [](octomap::OcTree& t, int i, bool occupied) {
    const double r = t.getResolution();
    t.setNodeValue(t.coordToKey((i + 0.5) * r, 0.5 * r, 0.5 * r),
                   occupied ? t.getClampingThresMaxLog() : t.getClampingThresMinLog());
  };
  for (int i = 0; i <= 40; ++i) set(gt, i, i == 0 || i == 40);
  set(map, 0, true);
  set(map, 40, false);
  set(map, 20, true);
  ASSERT_TRUE(gt.writeBinary((dir / "gt.bt").string()));
  ASSERT_TRUE(map.writeBinary((dir / "map.bt").string()));
}

}  // namespace

TEST_F(EvalCli, VoxelsAsJsonAndAsATable) {
  writeVoxelTrees(dir_, 0.05);
  // Without a camera path: no range split, and the table says so.
  const Result plain = strata("eval voxels map.bt gt.bt", dir_);
  ASSERT_EQ(plain.exit_code, 0) << plain.err;
  EXPECT_NE(plain.out.find("no range split"), std::string::npos) << plain.out;
  EXPECT_NE(plain.out.find("50.00 %"), std::string::npos) << plain.out;
  const Result j0 = strata("eval voxels map.bt gt.bt --json", dir_);
  ASSERT_EQ(j0.exit_code, 0) << j0.err;
  const auto a = nlohmann::json::parse(j0.out);
  EXPECT_TRUE(a["camera_path"].is_null());
  EXPECT_TRUE(a["bins"].empty());

  // camera_trajectory.txt beside the ground truth is the default camera path.
  write("camera_trajectory.txt", "1 0.025 0.025 0.025 0 0 0 1\n2 0.525 0.025 0.025 0 0 0 1\n");
  for (const std::string cmd : {"eval voxels map.bt gt.bt --json", "eval map.bt gt.bt --json",
                                "eval voxels map.bt gt.bt --json --camera-path "
                                "camera_trajectory.txt"}) {
    const Result r = strata(cmd, dir_);
    ASSERT_EQ(r.exit_code, 0) << cmd << ": " << r.err;
    const auto j = nlohmann::json::parse(r.out);
    for (const char* k :
         {"metric", "map", "ground_truth", "camera_path", "resolution", "tolerance_voxels",
          "precision", "recall", "map_occupied", "true_positive", "gt_occupied_observed",
          "gt_found", "gt_occupied_unobserved", "bins"}) {
      EXPECT_TRUE(j.contains(k)) << k << " in " << r.out;
    }
    EXPECT_EQ(j["metric"], "voxels");
    EXPECT_DOUBLE_EQ(j["resolution"].get<double>(), 0.05);
    EXPECT_EQ(j["tolerance_voxels"], 1);
    EXPECT_EQ(j["map_occupied"], 2);
    EXPECT_EQ(j["true_positive"], 1);
    EXPECT_EQ(j["gt_occupied_observed"], 2);
    EXPECT_EQ(j["gt_found"], 1);
    EXPECT_EQ(j["gt_occupied_unobserved"], 0);
    EXPECT_DOUBLE_EQ(j["precision"].get<double>(), 0.5);
    EXPECT_DOUBLE_EQ(j["recall"].get<double>(), 0.5);
    ASSERT_EQ(j["bins"].size(), 4u);
    // The voxel at 2 m is 1.5 m from the second camera: everything lies in [0, 2).
    EXPECT_EQ(j["bins"][0]["map_occupied"], 2);
    EXPECT_EQ(j["bins"][0]["gt_occupied_observed"], 2);
    EXPECT_TRUE(j["bins"][1]["precision"].is_null());
    EXPECT_TRUE(j["bins"][3]["range_max"].is_null());
  }
  const Result table = strata("eval voxels map.bt gt.bt --tolerance 0", dir_);
  ASSERT_EQ(table.exit_code, 0) << table.err;
  EXPECT_NE(table.out.find("within 0 voxels"), std::string::npos) << table.out;
  EXPECT_NE(table.out.find("0-2 m"), std::string::npos) << table.out;
  EXPECT_NE(table.out.find("6+ m"), std::string::npos) << table.out;
}

TEST_F(EvalCli, VoxelsRefuseMismatchedResolutionsAndMissingFiles) {
  writeVoxelTrees(dir_, 0.1);
  const Result mismatch = strata("eval voxels map.bt gt.bt", dir_);
  EXPECT_EQ(mismatch.exit_code, 2);
  EXPECT_NE(mismatch.err.find("'map.bt' has resolution 0.1 m, 'gt.bt' 0.05 m"), std::string::npos)
      << mismatch.err;
  const Result missing = strata("eval voxels map.bt nothere.bt", dir_);
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("nothere.bt"), std::string::npos) << missing.err;
  write("corrupt.bt", "# Octomap OcTree binary file\nid OcTree\nsize 9\nres 0.05\ndata\n");
  const Result corrupt = strata("eval voxels corrupt.bt gt.bt", dir_);
  EXPECT_EQ(corrupt.exit_code, 2);
  EXPECT_NE(corrupt.err.find("corrupt.bt"), std::string::npos) << corrupt.err;
  const Result camera = strata("eval voxels gt.bt gt.bt --camera-path nothere.txt", dir_);
  EXPECT_EQ(camera.exit_code, 2);
  EXPECT_NE(camera.err.find("nothere.txt"), std::string::npos) << camera.err;
  write("a.tum", "0 0 0 0 0 0 0 1\n");
  const Result traj = strata("eval traj a.tum a.tum --tolerance 2", dir_);
  EXPECT_EQ(traj.exit_code, 2);
  EXPECT_NE(traj.err.find("apply to voxel maps"), std::string::npos) << traj.err;
}
