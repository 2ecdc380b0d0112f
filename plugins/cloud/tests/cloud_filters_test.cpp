// cloud.voxel_grid and cloud.outlier_removal under StageRunner: one point per occupied
// voxel of a known lattice, min_points_per_voxel, the header and sensor origin kept, non-finite
// points counted and dropped, an isolated point removed from a dense cluster.
#include "cloud_filters.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>
#include <string>
#include <tuple>

#include "cloud_test_util.h"
#include "strata/testing.h"

namespace strata::cloud {
namespace {

using strata::testing::StageRunner;
using testing::makeCloud;

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

struct Outcome {
  std::unique_ptr<StageRunner> runner;
  std::vector<Ptr<msg::PointCloud>> clouds;
};

template <class S>
Outcome run(nlohmann::json params, const std::vector<std::shared_ptr<msg::PointCloud>>& in) {
  Outcome r;
  r.runner = std::make_unique<StageRunner>(StageRunner::of<S>(std::move(params)));
  for (const auto& c : in) r.runner->push(S::kIn, c);
  r.clouds = r.runner->outputs(S::kOut);
  return r;
}

// 20 x 20 x 20 points 1 cm apart, at cell centres from -0.095 to 0.095 m on each axis: with a
// 5 cm leaf, 4 x 4 x 4 voxels of 125 points each, none near a voxel boundary.
std::vector<Eigen::Vector3f> lattice() {
  std::vector<Eigen::Vector3f> out;
  for (int i = 0; i < 20; ++i) {
    for (int j = 0; j < 20; ++j) {
      for (int k = 0; k < 20; ++k) {
        out.emplace_back(-0.095f + 0.01f * i, -0.095f + 0.01f * j, -0.095f + 0.01f * k);
      }
    }
  }
  return out;
}

void expectSameHeader(const msg::PointCloud& out, const msg::PointCloud& in) {
  EXPECT_EQ(out.header.frame_id, in.header.frame_id);
  EXPECT_EQ(out.header.stamp, in.header.stamp);
  EXPECT_EQ(out.sensor_origin, in.sensor_origin);
}

TEST(VoxelGrid, OnePointPerOccupiedVoxel) {
  const auto in = makeCloud(lattice());
  const auto r = run<VoxelGridStage>({{"leaf_size", 0.05}}, {in});
  ASSERT_EQ(r.clouds.size(), 1u);
  const msg::PointCloud& out = *r.clouds[0];
  expectSameHeader(out, *in);
  ASSERT_EQ(out.points.size(), 64u);
  // Each point is the centroid of its voxel's 5 x 5 x 5 points: the voxel's centre,
  // -0.075, -0.025, 0.025 or 0.075 on each axis; every voxel appears once.
  std::set<std::tuple<int, int, int>> voxels;
  for (const Eigen::Vector3f& p : out.points) {
    Eigen::Vector3i v;
    for (int a = 0; a < 3; ++a) {
      v[a] = static_cast<int>(std::floor(p[a] / 0.05f));
      EXPECT_NEAR(p[a], 0.05 * v[a] + 0.025, 1e-5) << p.transpose();
    }
    voxels.insert({v.x(), v.y(), v.z()});
  }
  EXPECT_EQ(voxels.size(), 64u);
  EXPECT_EQ(r.runner->counter("points_not_finite"), 0);

  // A coarser leaf: 2 x 2 x 2 voxels of 10 cm.
  const auto coarse = run<VoxelGridStage>({{"leaf_size", 0.1}}, {in});
  EXPECT_EQ(coarse.clouds.at(0)->points.size(), 8u);
}

TEST(VoxelGrid, MinPointsPerVoxelDropsSparseVoxels) {
  std::vector<Eigen::Vector3f> points = lattice();
  points.emplace_back(1.02f, 1.02f, 1.02f);  // alone in its voxel
  const auto in = makeCloud(points);
  EXPECT_EQ(run<VoxelGridStage>({}, {in}).clouds.at(0)->points.size(), 65u);  // default 1
  const auto r = run<VoxelGridStage>({{"min_points_per_voxel", 2}}, {in});
  ASSERT_EQ(r.clouds.at(0)->points.size(), 64u);
  for (const auto& p : r.clouds[0]->points) EXPECT_LT(p.norm(), 0.2f);
  // 125 points per lattice voxel: asking for 126 leaves nothing.
  EXPECT_TRUE(
      run<VoxelGridStage>({{"min_points_per_voxel", 126}}, {in}).clouds.at(0)->points.empty());
}

TEST(VoxelGrid, NonFinitePointsAreCountedAndDropped) {
  std::vector<Eigen::Vector3f> points = lattice();
  points.insert(points.begin() + 10, Eigen::Vector3f(kNaN, 0.f, 0.f));
  points.emplace_back(0.f, kInf, 0.f);
  points.emplace_back(0.f, 0.f, -kInf);
  const auto in = makeCloud(points);
  const auto r = run<VoxelGridStage>({}, {in, in});
  ASSERT_EQ(r.clouds.size(), 2u);
  EXPECT_EQ(r.clouds[1]->points.size(), 64u);
  for (const auto& p : r.clouds[1]->points) EXPECT_TRUE(p.allFinite());
  expectSameHeader(*r.clouds[1], *in);
  EXPECT_EQ(r.runner->counter("points_not_finite"), 6);
  const std::string log = r.runner->log();
  const auto first = log.find("points_not_finite");
  ASSERT_NE(first, std::string::npos) << log;
  EXPECT_EQ(log.find("points_not_finite", first + 1), std::string::npos) << "warned once: " << log;
}

TEST(VoxelGrid, EmptyCloudPassesThroughEmpty) {
  const auto in = makeCloud({});
  const auto only_nan = makeCloud({Eigen::Vector3f(kNaN, kNaN, kNaN)});
  const auto r = run<VoxelGridStage>({}, {in, only_nan});
  ASSERT_EQ(r.clouds.size(), 2u);
  EXPECT_TRUE(r.clouds[0]->points.empty());
  EXPECT_TRUE(r.clouds[1]->points.empty());
  expectSameHeader(*r.clouds[0], *in);
  EXPECT_EQ(r.runner->counter("points_not_finite"), 1);
}

TEST(VoxelGrid, LeafTooSmallForTheExtentPassesThroughCounted) {
  // 10 m along each axis in 1 um voxels: 1e21 voxels, far past PCL's 32-bit index.
  EXPECT_FALSE(voxelIndexFits(Eigen::Vector3f::Zero(), Eigen::Vector3f::Constant(10.f), 1e-6));
  EXPECT_TRUE(voxelIndexFits(Eigen::Vector3f::Zero(), Eigen::Vector3f::Constant(10.f), 0.05));
  // 1290^3 < 2^31 - 1 < 1291^3 voxels of 1 cm.
  EXPECT_TRUE(
      voxelIndexFits(Eigen::Vector3f::Constant(0.005f), Eigen::Vector3f::Constant(12.895f), 0.01));
  EXPECT_FALSE(
      voxelIndexFits(Eigen::Vector3f::Constant(0.005f), Eigen::Vector3f::Constant(12.905f), 0.01));
  const auto in = makeCloud({{0.f, 0.f, 0.f}, {10.f, 10.f, 10.f}, {kNaN, 0.f, 0.f}});
  const auto r = run<VoxelGridStage>({{"leaf_size", 1e-6}}, {in});
  ASSERT_EQ(r.clouds.size(), 1u);
  EXPECT_EQ(r.clouds[0]->points.size(), 2u);
  EXPECT_EQ(r.runner->counter("clouds_leaf_too_small"), 1);
  EXPECT_EQ(r.runner->counter("points_not_finite"), 1);
}

TEST(VoxelGrid, ConfigureRejectsWhatTheSchemaRulesOut) {
  for (const nlohmann::json& params :
       {nlohmann::json{{"leaf_size", 0.0}}, nlohmann::json{{"min_points_per_voxel", 0}}}) {
    EXPECT_THROW(StageRunner::of<VoxelGridStage>(params), InputError) << params.dump();
  }
}

// 500 points uniform in a 20 cm cube around (2, 0, 0), and one point 10 m beyond it.
std::vector<Eigen::Vector3f> clusterWithOutlier(std::vector<Eigen::Vector3f>* cluster) {
  *cluster = testing::uniformCube(500, Eigen::Vector3f(2.f, 0.f, 0.f), 0.1f, 42);
  std::vector<Eigen::Vector3f> points = *cluster;
  points.insert(points.begin() + 250, Eigen::Vector3f(12.f, 0.f, 0.f));
  return points;
}

TEST(OutlierRemoval, RemovesAFarIsolatedPointAndKeepsTheCluster) {
  std::vector<Eigen::Vector3f> cluster;
  const auto in = makeCloud(clusterWithOutlier(&cluster));
  const auto r = run<OutlierRemovalStage>({}, {in});  // mean_k 8, stddev_mul 1
  ASSERT_EQ(r.clouds.size(), 1u);
  const msg::PointCloud& out = *r.clouds[0];
  expectSameHeader(out, *in);
  // The cluster, whole and in order, without the outlier.
  ASSERT_EQ(out.points.size(), cluster.size());
  for (std::size_t i = 0; i < cluster.size(); ++i) ASSERT_EQ(out.points[i], cluster[i]) << i;
  EXPECT_EQ(r.runner->counter("points_removed"), 1);
  EXPECT_EQ(r.runner->counter("clouds_too_small"), 0);
}

TEST(OutlierRemoval, NonFinitePointsAreCountedAndDropped) {
  std::vector<Eigen::Vector3f> cluster;
  std::vector<Eigen::Vector3f> points = clusterWithOutlier(&cluster);
  points.insert(points.begin(), Eigen::Vector3f(kNaN, 1.f, 1.f));
  points.emplace_back(kInf, kInf, kInf);
  const auto r = run<OutlierRemovalStage>({}, {makeCloud(points)});
  ASSERT_EQ(r.clouds.size(), 1u);
  EXPECT_EQ(r.clouds[0]->points.size(), cluster.size());
  for (const auto& p : r.clouds[0]->points) EXPECT_TRUE(p.allFinite());
  EXPECT_EQ(r.runner->counter("points_not_finite"), 2);
  EXPECT_EQ(r.runner->counter("points_removed"), 1);
  EXPECT_NE(r.runner->log().find("points_not_finite"), std::string::npos);
}

TEST(OutlierRemoval, EmptyAndTooSmallCloudsPassThrough) {
  const auto empty = makeCloud({});
  // Five points and mean_k 8: no point has 8 neighbours, the cloud passes unfiltered.
  const auto small = makeCloud(
      {{0.f, 0.f, 0.f}, {0.01f, 0.f, 0.f}, {0.f, 0.01f, 0.f}, {0.f, 0.f, 0.01f}, {50.f, 0.f, 0.f}});
  const auto r = run<OutlierRemovalStage>({}, {empty, small});
  ASSERT_EQ(r.clouds.size(), 2u);
  EXPECT_TRUE(r.clouds[0]->points.empty());
  expectSameHeader(*r.clouds[0], *empty);
  EXPECT_EQ(r.clouds[1]->points, small->points);
  EXPECT_EQ(r.runner->counter("clouds_too_small"), 1);
  EXPECT_EQ(r.runner->counter("points_removed"), 0);
  // With mean_k 3 the same five points are filtered: the one 50 m away goes.
  const auto k3 = run<OutlierRemovalStage>({{"mean_k", 3}}, {small});
  ASSERT_EQ(k3.clouds.at(0)->points.size(), 4u);
  for (const auto& p : k3.clouds[0]->points) EXPECT_LT(p.norm(), 1.f);
}

TEST(OutlierRemoval, ConfigureRejectsWhatTheSchemaRulesOut) {
  for (const nlohmann::json& params :
       {nlohmann::json{{"mean_k", 0}}, nlohmann::json{{"stddev_mul", 0.0}}}) {
    EXPECT_THROW(StageRunner::of<OutlierRemovalStage>(params), InputError) << params.dump();
  }
}

}  // namespace
}  // namespace strata::cloud
