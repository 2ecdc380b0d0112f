// Voxel map evaluation: exact counts on hand-made OctoMap trees (a tree against itself, one extra
// voxel, the tolerance, seen-free against unseen ground truth, pruned leaves), the range bins and
// their nearest-camera search, and the .bt reader's errors.
#include "voxel_eval.h"

#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "strata/error.h"
#include "test_support.h"

namespace strata::eval {
namespace {

constexpr double kRes = 0.05;

// Voxel (i, j, k) of the lattice: the cube [i * res, (i + 1) * res) x ..., set occupied or free
// the way a max-likelihood .bt holds it.
void setVoxel(octomap::OcTree& t, int i, int j, int k, bool occupied) {
  const double r = t.getResolution();
  const octomap::OcTreeKey key = t.coordToKey((i + 0.5) * r, (j + 0.5) * r, (k + 0.5) * r);
  t.setNodeValue(key, occupied ? t.getClampingThresMaxLog() : t.getClampingThresMinLog());
}

// A small room: a 20 x 1 x 10 voxel wall at j = 0 and free voxels in front of it (j = 1..10).
octomap::OcTree room() {
  octomap::OcTree t(kRes);
  for (int i = 0; i < 20; ++i) {
    for (int k = 0; k < 10; ++k) {
      setVoxel(t, i, 0, k, true);
      for (int j = 1; j <= 10; ++j) setVoxel(t, i, j, k, false);
    }
  }
  return t;
}

std::string errorOf(const std::string& path) {
  try {
    loadOcTree(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(VoxelEval, ATreeAgainstItselfIsPerfect) {
  octomap::OcTree gt = room();
  gt.prune();
  for (int n : {0, 1, 2}) {
    const VoxelEvalResult r = evaluateVoxels(gt, gt, n);
    EXPECT_EQ(r.counts.map_occupied, 200u);
    EXPECT_EQ(r.gt_occupied, 200u);
    EXPECT_EQ(r.counts.true_positive, 200u);
    EXPECT_EQ(r.counts.gt_occupied_observed, 200u);
    EXPECT_EQ(r.counts.gt_found, 200u);
    EXPECT_EQ(r.counts.gt_occupied_unobserved, 0u);
    EXPECT_DOUBLE_EQ(r.precision, 1.0);
    EXPECT_DOUBLE_EQ(r.recall, 1.0);
    EXPECT_TRUE(r.bins.empty());
  }
}

TEST(VoxelEval, OneExtraVoxelFarFromEveryObstacleCostsExactlyThatVoxel) {
  const octomap::OcTree gt = room();
  octomap::OcTree map = room();
  setVoxel(map, 5, 8, 5, true);  // in the room's free air, 8 voxels from the wall
  const VoxelEvalResult r = evaluateVoxels(map, gt, 1);
  EXPECT_EQ(r.counts.map_occupied, 201u);
  EXPECT_EQ(r.counts.true_positive, 200u);
  EXPECT_DOUBLE_EQ(r.precision, 200.0 / 201.0);
  EXPECT_DOUBLE_EQ(r.recall, 1.0);
  // Outside the GT's extent (unknown there): no obstacle either.
  setVoxel(map, 60, 60, 3, true);
  const VoxelEvalResult outside = evaluateVoxels(map, gt, 1);
  EXPECT_EQ(outside.counts.map_occupied, 202u);
  EXPECT_EQ(outside.counts.true_positive, 200u);
}

TEST(VoxelEval, AVoxelOneOffIsTrueWithToleranceOneAndFalseWithZero) {
  octomap::OcTree gt(kRes), map(kRes);
  setVoxel(gt, 3, 3, 3, true);
  setVoxel(map, 3, 3, 3, false);  // the map saw the GT obstacle's voxel, as free...
  setVoxel(map, 4, 2, 3, true);   // ...and an obstacle one voxel off (diagonally: Chebyshev 1)
  const VoxelEvalResult one = evaluateVoxels(map, gt, 1);
  EXPECT_EQ(one.counts.true_positive, 1u);
  EXPECT_EQ(one.counts.gt_found, 1u);
  EXPECT_DOUBLE_EQ(one.precision, 1.0);
  EXPECT_DOUBLE_EQ(one.recall, 1.0);
  const VoxelEvalResult zero = evaluateVoxels(map, gt, 0);
  EXPECT_EQ(zero.counts.true_positive, 0u);
  EXPECT_EQ(zero.counts.gt_found, 0u);
  EXPECT_DOUBLE_EQ(zero.precision, 0.0);
  EXPECT_DOUBLE_EQ(zero.recall, 0.0);
  // Two voxels off is outside tolerance 1.
  octomap::OcTree far(kRes);
  setVoxel(far, 3, 3, 3, false);
  setVoxel(far, 5, 3, 3, true);
  EXPECT_EQ(evaluateVoxels(far, gt, 1).counts.true_positive, 0u);
  EXPECT_EQ(evaluateVoxels(far, gt, 2).counts.true_positive, 1u);
}

TEST(VoxelEval, SeenFreeIsAMissUnseenIsUnobserved) {
  octomap::OcTree gt(kRes), map(kRes);
  setVoxel(gt, 0, 0, 0, true);
  setVoxel(gt, 10, 0, 0, true);
  setVoxel(map, 0, 0, 0, false);  // seen, and called free: a miss
  // (10, 0, 0): no node in the map, never seen.
  const VoxelEvalResult r = evaluateVoxels(map, gt, 1);
  EXPECT_EQ(r.counts.gt_occupied_observed, 1u);
  EXPECT_EQ(r.counts.gt_found, 0u);
  EXPECT_EQ(r.counts.gt_occupied_unobserved, 1u);
  EXPECT_DOUBLE_EQ(r.recall, 0.0);
  EXPECT_TRUE(std::isnan(r.precision));  // the map has no occupied voxel
  const nlohmann::json j = voxelEvalJson(r);
  EXPECT_TRUE(j["precision"].is_number());  // NaN in the object; dump() writes null
  EXPECT_NE(j.dump().find("\"precision\":null"), std::string::npos) << j.dump();
}

TEST(VoxelEval, PrunedLeavesCountVoxelByVoxel) {
  // A 4 x 4 x 4 block of occupied voxels, aligned to a depth-14 node: pruned to one leaf.
  octomap::OcTree gt(kRes);
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) {
      for (int k = 0; k < 4; ++k) setVoxel(gt, i, j, k, true);
    }
  }
  gt.prune();
  ASSERT_EQ(gt.getNumLeafNodes(), 1u);
  octomap::OcTree map(kRes);
  setVoxel(map, 1, 1, 1, true);  // one voxel inside the block; the rest never seen
  const VoxelEvalResult r = evaluateVoxels(map, gt, 0);
  EXPECT_EQ(r.gt_occupied, 64u);
  EXPECT_EQ(r.counts.true_positive, 1u);
  EXPECT_EQ(r.counts.gt_occupied_observed, 1u);
  EXPECT_EQ(r.counts.gt_found, 1u);
  EXPECT_EQ(r.counts.gt_occupied_unobserved, 63u);
  // The block against itself: a pruned map leaf counts as 64 map voxels.
  EXPECT_EQ(evaluateVoxels(gt, gt, 0).counts.map_occupied, 64u);
}

TEST(VoxelEval, RangeBinsTakeTheNearestCamera) {
  // Cameras at the centres of voxels (0, 0, 0) and (200, 0, 0): 0 and 10 m along x, so voxel
  // (i, 0, 0) is 0.05 i m from the first and |0.05 i - 10| m from the second.
  const std::vector<Eigen::Vector3d> cameras = {{0.025, 0.025, 0.025}, {10.025, 0.025, 0.025}};
  octomap::OcTree gt(kRes), map(kRes);
  // GT obstacles at 1 m (bin 0), 3 m (bin 1), 5 m from both (bin 2), 7.5 m from the first but
  // 2.5 m from the second (bin 1), and 8 m to the side of the first (bin 3).
  for (int i : {20, 60, 100, 150}) setVoxel(gt, i, 0, 0, true);
  setVoxel(gt, 0, 160, 0, true);
  // The map finds the obstacles at 1 m, 7.5 m and 8 m, sees the one at 3 m free, never sees the
  // one at 5 m, and invents one 2.5 m beyond the second camera (bin 1) and one 8.6 m from both.
  for (int i : {20, 150, 250}) setVoxel(map, i, 0, 0, true);
  setVoxel(map, 0, 160, 0, true);
  setVoxel(map, 60, 0, 0, false);
  setVoxel(map, 100, 140, 0, true);
  const VoxelEvalResult r = evaluateVoxels(map, gt, 0, &cameras);
  ASSERT_EQ(r.bins.size(), 4u);
  EXPECT_EQ(r.bins[0].range_min, 0.0);
  EXPECT_EQ(r.bins[0].range_max, 2.0);
  EXPECT_EQ(r.bins[3].range_min, 6.0);
  EXPECT_TRUE(std::isinf(r.bins[3].range_max));
  struct Want {
    std::size_t map_occupied, true_positive, observed, found, unobserved;
  };
  const Want want[4] = {{1, 1, 1, 1, 0}, {2, 1, 2, 1, 0}, {0, 0, 0, 0, 1}, {2, 1, 1, 1, 0}};
  for (int b = 0; b < 4; ++b) {
    const VoxelCounts& c = r.bins[b].counts;
    EXPECT_EQ(c.map_occupied, want[b].map_occupied) << "bin " << b;
    EXPECT_EQ(c.true_positive, want[b].true_positive) << "bin " << b;
    EXPECT_EQ(c.gt_occupied_observed, want[b].observed) << "bin " << b;
    EXPECT_EQ(c.gt_found, want[b].found) << "bin " << b;
    EXPECT_EQ(c.gt_occupied_unobserved, want[b].unobserved) << "bin " << b;
  }
  EXPECT_DOUBLE_EQ(r.bins[1].counts.precision(), 0.5);
  EXPECT_DOUBLE_EQ(r.bins[1].counts.recall(), 0.5);
  EXPECT_TRUE(std::isnan(r.bins[2].counts.precision()));
  EXPECT_TRUE(std::isnan(r.bins[2].counts.recall()));
  // The bins add up to the totals.
  VoxelCounts sum;
  for (const VoxelBin& b : r.bins) {
    sum.map_occupied += b.counts.map_occupied;
    sum.true_positive += b.counts.true_positive;
    sum.gt_occupied_observed += b.counts.gt_occupied_observed;
    sum.gt_found += b.counts.gt_found;
    sum.gt_occupied_unobserved += b.counts.gt_occupied_unobserved;
  }
  EXPECT_EQ(sum.map_occupied, r.counts.map_occupied);
  EXPECT_EQ(sum.true_positive, r.counts.true_positive);
  EXPECT_EQ(sum.gt_occupied_observed, r.counts.gt_occupied_observed);
  EXPECT_EQ(sum.gt_found, r.counts.gt_found);
  EXPECT_EQ(sum.gt_occupied_unobserved, r.counts.gt_occupied_unobserved);
}

TEST(VoxelEval, NearestPointIsExact) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-5.0, 5.0);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 300; ++i) points.emplace_back(u(rng), u(rng), 0.43);  // a camera path
  const NearestPoint nearest(points);
  for (int q = 0; q < 2000; ++q) {
    const Eigen::Vector3d p(2 * u(rng), 2 * u(rng), u(rng));
    double best = INFINITY;
    for (const auto& c : points) best = std::min(best, (c - p).norm());
    ASSERT_DOUBLE_EQ(nearest.distance(p), best) << q;
  }
  EXPECT_TRUE(std::isinf(NearestPoint({}).distance({0, 0, 0})));
  EXPECT_DOUBLE_EQ(NearestPoint({{1, 2, 3}}).distance({1, 2, 5}), 2.0);
}

TEST(VoxelEval, ResolutionsMustMatch) {
  const octomap::OcTree a(0.05), b(0.1);
  try {
    evaluateVoxels(a, b, 1);
    FAIL() << "no error";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("0.05"), std::string::npos) << m;
    EXPECT_NE(m.find("0.1"), std::string::npos) << m;
  }
}

TEST(VoxelEval, ReaderReadsBtFilesAndNamesBadOnes) {
  const strata::testing::TempDir tmp("strata_voxel_eval_test");
  octomap::OcTree gt = room();
  const std::string path = (tmp / "room.bt").string();
  ASSERT_TRUE(gt.writeBinary(path));
  const auto back = loadOcTree(path);
  EXPECT_DOUBLE_EQ(back->getResolution(), kRes);
  EXPECT_DOUBLE_EQ(evaluateVoxels(*back, gt, 0).precision, 1.0);
  // An empty tree is a valid file too.
  octomap::OcTree empty(kRes);
  ASSERT_TRUE(empty.writeBinary((tmp / "empty.bt").string()));
  EXPECT_EQ(loadOcTree((tmp / "empty.bt").string())->size(), 0u);

  const std::string missing = errorOf((tmp / "nothere.bt").string());
  EXPECT_NE(missing.find("nothere.bt"), std::string::npos) << missing;
  tmp.write("text.bt", "hello\n");
  const std::string text = errorOf((tmp / "text.bt").string());
  EXPECT_NE(text.find("text.bt' is not an OctoMap binary tree"), std::string::npos) << text;
  // Truncated: the header and half the data.
  const std::string bytes = strata::testing::readFile(path);
  const std::size_t data = bytes.find("data\n") + 5;
  tmp.write("cut.bt", bytes.substr(0, data + (bytes.size() - data) / 2));
  const std::string cut = errorOf((tmp / "cut.bt").string());
  EXPECT_NE(cut.find("cut.bt"), std::string::npos) << cut;
  EXPECT_NE(cut.find("end early"), std::string::npos) << cut;
  // A node count other than the header's.
  std::string wrong = bytes;
  const std::size_t size_at = wrong.find("size ");
  wrong.replace(size_at, wrong.find('\n', size_at) - size_at, "size 3");
  tmp.write("wrong.bt", wrong);
  const std::string w = errorOf((tmp / "wrong.bt").string());
  EXPECT_NE(w.find("wrong.bt': corrupt OctoMap tree: the header says 3 nodes"), std::string::npos)
      << w;
  // Inner nodes all the way down (every child 11): deeper than a tree can be.
  tmp.write("deep.bt", bytes.substr(0, data) + std::string(64, '\xff'));
  const std::string deep = errorOf((tmp / "deep.bt").string());
  EXPECT_NE(deep.find("deep.bt"), std::string::npos) << deep;
  // The data line last, with no newline: the stream ends on it (the octomap_bt fuzzer's find,
  // whose start offset became SIZE_MAX; metrics/fuzz/octomap_bt/regressions).
  tmp.write("noline.bt", std::string("# Octomap OcTree binary file\nid OcTree\nsize 9\nres 0.05\n"
                                     "data\t\xf9\xc0\x03\x00"));
  const std::string noline = errorOf((tmp / "noline.bt").string());
  EXPECT_NE(noline.find("noline.bt': OctoMap tree data end early"), std::string::npos) << noline;
  tmp.write("nores.bt", "# Octomap OcTree binary file\nid OcTree\nsize 1\ndata\n\x00\x00");
  EXPECT_NE(errorOf((tmp / "nores.bt").string()).find("corrupt OctoMap header"), std::string::npos);
}

TEST(VoxelEval, JsonHasEveryKey) {
  const octomap::OcTree gt = room();
  const std::vector<Eigen::Vector3d> cameras = {{0.5, 0.3, 0.2}};
  const nlohmann::json j = voxelEvalJson(evaluateVoxels(gt, gt, 1, &cameras));
  for (const char* k :
       {"resolution", "tolerance_voxels", "precision", "recall", "map_occupied", "true_positive",
        "gt_occupied_observed", "gt_found", "gt_occupied_unobserved", "bins"}) {
    EXPECT_TRUE(j.contains(k)) << k;
  }
  ASSERT_EQ(j["bins"].size(), 4u);
  for (const char* k :
       {"range_min", "range_max", "precision", "recall", "map_occupied", "true_positive",
        "gt_occupied_observed", "gt_found", "gt_occupied_unobserved"}) {
    EXPECT_TRUE(j["bins"][0].contains(k)) << k;
  }
  EXPECT_EQ(j["tolerance_voxels"], 1);
  EXPECT_EQ(j["bins"][0]["map_occupied"], 200);  // the whole wall is within 1.5 m
  const nlohmann::json back = nlohmann::json::parse(j.dump());
  EXPECT_TRUE(back["bins"][3]["range_max"].is_null());
  EXPECT_TRUE(back["bins"][3]["precision"].is_null());
}

}  // namespace
}  // namespace strata::eval
