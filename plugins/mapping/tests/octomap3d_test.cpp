// The 3D backend: the octree inserter against OctoMap's own insertPointCloud, the projection's
// column rules, and map.octomap3d placing laser and stereo rays (table top occupied, the space
// under it free, the unobserved unknown; bad input counted), under strata::testing::StageRunner.
#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <cmath>
#include <optional>
#include <random>
#include <sstream>

#include "mapping_test_util.h"
#include "octomap3d_mapper.h"
#include "octomap_project.h"
#include "octree_inserter_3d.h"
#include "strata/error.h"

namespace strata::mapping {
namespace {

using strata::testing::StageRunner;

// Known voxels of a and b that agree in state, over the union of both trees' known voxels.
double agreement(const octomap::OcTree& a, const octomap::OcTree& b) {
  std::size_t known = 0, same = 0;
  auto count = [&](const octomap::OcTree& x, const octomap::OcTree& y, bool both_counted) {
    for (auto it = x.begin_leafs(x.getTreeDepth()), end = x.end_leafs(); it != end; ++it) {
      const octomap::OcTreeNode* n = y.search(it.getKey());
      if (n != nullptr && both_counted) continue;  // counted from the other side
      ++known;
      if (n != nullptr && x.isNodeOccupied(*it) == y.isNodeOccupied(n)) ++same;
    }
  };
  count(a, b, false);
  count(b, a, true);
  return known == 0 ? 1.0 : static_cast<double>(same) / known;
}

octomap::Pointcloud randomCloud(std::mt19937& rng, int n) {
  std::uniform_real_distribution<float> u(-1.f, 1.f), r(1.f, 6.f);
  octomap::Pointcloud pc;
  for (int i = 0; i < n; ++i) {
    octomap::point3d d(1.f, 0.6f * u(rng), 0.4f * u(rng));
    pc.push_back(d.normalized() * r(rng) + octomap::point3d(0.f, 0.f, 0.43f));
  }
  return pc;
}

TEST(FrameUpdate, EndpointRaysBuildTheTreeOfOctomapsInsertPointCloud) {
  std::mt19937 rng(7);
  octomap::OcTree raw(0.05), ours(0.05), lazy(0.05);
  for (int frame = 0; frame < 5; ++frame) {
    const octomap::point3d origin(0.1f * frame, 0.05f * frame, 0.43f);
    octomap::Pointcloud pc = randomCloud(rng, 800);
    for (auto& p : pc) p += octomap::point3d(0.1f * frame, 0.05f * frame, 0.f);
    raw.insertPointCloud(pc, origin, 4.5);
    FrameUpdate update(ours, 4.5);
    for (const auto& p : pc) update.addEndpointRay(origin, p);
    const FrameUpdateStats s = update.apply(&ours);
    EXPECT_EQ(s.rays, 800u);
    EXPECT_GT(s.free_voxels, 1000u);
    FrameUpdate later(lazy, 4.5);
    for (const auto& p : pc) later.addEndpointRay(origin, p);
    later.apply(&lazy, true);
  }
  EXPECT_EQ(raw.size(), ours.size());
  EXPECT_DOUBLE_EQ(agreement(raw, ours), 1.0);
  // Leaves only, then the inner nodes and the pruning once: the same tree.
  finishLazyUpdates(&lazy);
  EXPECT_EQ(raw.size(), lazy.size());
  EXPECT_DOUBLE_EQ(agreement(raw, lazy), 1.0);
  EXPECT_EQ(raw.memoryUsage(), lazy.memoryUsage());
  // The same values, not only the same states.
  for (auto it = raw.begin_leafs(), end = raw.end_leafs(); it != end; ++it) {
    const octomap::OcTreeNode* n = ours.search(it.getKey(), it.getDepth());
    ASSERT_NE(n, nullptr);
    ASSERT_FLOAT_EQ(n->getLogOdds(), it->getLogOdds());
  }
}

TEST(FrameUpdate, GaussianRaysFreeTheSpaceBeforeTheSurfaceAndWeighItsVoxels) {
  const octomap::point3d o(0.01f, 0.01f, 0.51f), toward(3.01f, 0.01f, 0.51f);
  auto value = [](const octomap::OcTree& t, double x) {
    const octomap::OcTreeNode* n = t.search(x, 0.01, 0.51);
    return n == nullptr ? std::nan("") : static_cast<double>(n->getLogOdds());
  };
  // eq. (8)'s sigma 0.1 m along the ray, the surface 3.0 m from the origin (x = 3.01).
  octomap::OcTree tree(0.05);
  FrameUpdate update(tree);
  update.addGaussianRay(o, toward, 3.0, 0.1, 2.0);
  update.apply(&tree);
  const float l_miss = tree.getProbMissLog(), l_hit = tree.getProbHitLog();
  EXPECT_FLOAT_EQ(value(tree, 1.0), l_miss);  // before the band
  EXPECT_LT(value(tree, 2.9), 0.0);           // in front of the surface: mostly free
  // The voxel [3.0, 3.05): P(inside) = Phi(0.4) - Phi(-0.1), P(beyond) = 1 - Phi(0.4).
  auto phi = [](double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); };
  EXPECT_NEAR(value(tree, 3.025),
              (phi(0.4) - phi(-0.1)) * l_hit + (1 - phi(0.4)) * l_miss, 1e-5);
  EXPECT_GT(value(tree, 3.025), 0.0);
  EXPECT_GT(value(tree, 3.125), 0.0);    // behind it: where the surface may be, nothing proves free
  EXPECT_TRUE(std::isnan(value(tree, 3.3)));  // past the band: never observed
  // A precise range (the laser's 5 mm) is OctoMap's endpoint model: the surface's voxel l_hit.
  octomap::OcTree sharp(0.05);
  FrameUpdate u2(sharp);
  u2.addGaussianRay(o, toward, 3.01, 0.005, 2.0);
  u2.apply(&sharp);
  EXPECT_NEAR(value(sharp, 3.025), l_hit, 1e-4);
  EXPECT_FLOAT_EQ(value(sharp, 2.975), l_miss);
  EXPECT_TRUE(std::isnan(value(sharp, 3.075)));
  // A voxel that another ray of the round sees free keeps the occupied update (hits win).
  octomap::OcTree both(0.05);
  FrameUpdate u3(both);
  u3.addEndpointRay(o, octomap::point3d(3.01f, 0.01f, 0.51f));
  u3.addEndpointRay(o, octomap::point3d(5.01f, 0.01f, 0.51f));
  u3.apply(&both);
  EXPECT_FLOAT_EQ(value(both, 3.025), l_hit);
  EXPECT_FLOAT_EQ(value(both, 4.0), l_miss);
}

TEST(FrameUpdate, ATooNoisyRayOnlyFreesTheSpaceBeforeItsBand) {
  octomap::OcTree tree(0.05);
  FrameUpdate update(tree);
  const octomap::point3d o(0.01f, 0.01f, 0.51f);
  update.addGaussianRay(o, octomap::point3d(5.01f, 0.01f, 0.51f), 5.0, 0.2, 2.0, 0.1);
  update.apply(&tree);
  EXPECT_FALSE(tree.isNodeOccupied(tree.search(4.5, 0.01, 0.51)));  // before 5 - 2 x 0.2
  EXPECT_EQ(tree.search(4.7, 0.01, 0.51), nullptr);                 // the band: no update
  EXPECT_EQ(tree.search(5.025, 0.01, 0.51), nullptr);
}

TEST(FrameUpdate, ARangeRayHitsTheFirstVoxelBehindTheSurfaceWhateverItsNoise) {
  // A wall face on a voxel border (x = 3.0), ranges 1 cm either side of it, from x = 0.01.
  auto occupied = [](double range) {
    octomap::OcTree t(0.05);
    FrameUpdate u(t);
    const octomap::point3d o(0.01f, 0.01f, 0.51f);
    u.addRangeRay(o, octomap::point3d(3.5f, 0.01f, 0.51f), range, 0.02);
    u.apply(&t);
    const octomap::OcTreeNode* front = t.search(2.975, 0.01, 0.51);
    const octomap::OcTreeNode* wall = t.search(3.025, 0.01, 0.51);
    return std::pair<int, int>{front == nullptr ? -1 : t.isNodeOccupied(front),
                               wall == nullptr ? -1 : t.isNodeOccupied(wall)};
  };
  // Measured 1 cm short or long of the face: the wall's voxel is hit, the one in front never.
  for (double err : {-0.01, 0.0, 0.01}) {
    const auto [front, wall] = occupied(2.99 + err);
    EXPECT_NE(front, 1) << err;
    EXPECT_EQ(wall, 1) << err;
  }
  // Far from the surface the free space is carved as before.
  octomap::OcTree t(0.05);
  FrameUpdate u(t);
  u.addRangeRay(octomap::point3d(0.01f, 0.01f, 0.51f), octomap::point3d(3.0f, 0.01f, 0.51f),
                2.99, 0.02);
  u.apply(&t);
  EXPECT_FALSE(t.isNodeOccupied(t.search(2.0, 0.01, 0.51)));
}

TEST(FlatKeySet, InsertsEachKeyOnceAndClears) {
  FlatKeySet s;
  for (int round = 0; round < 2; ++round) {
    for (std::uint64_t k = 0; k < 20000; ++k) EXPECT_TRUE(s.insert(k * 7919));
    for (std::uint64_t k = 0; k < 20000; ++k) EXPECT_FALSE(s.insert(k * 7919));
    EXPECT_TRUE(s.contains(7919 * 5));
    EXPECT_FALSE(s.contains(3));
    EXPECT_EQ(s.size(), 20000u);
    s.clear();
    EXPECT_FALSE(s.contains(7919 * 5));
  }
  const octomap::OcTreeKey k(1, 65535, 32768);
  EXPECT_EQ(FlatKeySet::unpack(FlatKeySet::pack(k)), k);
}

// A tree of four adjacent columns: A (x = 0.025) free over the band but for a voxel at 0.775
// occupied; B (x = 0.075) free over the whole band; C (x = 0.125) free only at the laser's height;
// D (x = 0.175) free over 9 of the band's 23 voxels, and occupied at 1.5 m.
octomap::OcTree columns() {
  octomap::OcTree t(0.05);
  for (double z = 0.075; z < 1.2; z += 0.05) {
    t.updateNode(0.025, 0.025, z, false);
    t.updateNode(0.075, 0.025, z, false);
  }
  t.updateNode(0.025, 0.025, 0.775, true);
  t.updateNode(0.025, 0.025, 0.775, true);
  t.updateNode(0.125, 0.025, 0.225, false);
  for (int i = 0; i < 9; ++i) t.updateNode(0.175, 0.025, 0.075 + 0.05 * i, false);
  t.updateNode(0.175, 0.025, 1.525, true);  // above the band: not an obstacle for the robot
  return t;
}

TEST(OctomapProject, AColumnIsFreeOnlyWhereMostOfTheBandWasSeenFree) {
  const octomap::OcTree t = columns();
  const auto g = projectOctree(t, ProjectOptions{});
  ASSERT_EQ(g->width, 4u);
  ASSERT_EQ(g->height, 1u);
  EXPECT_NEAR(g->origin.x, 0.0, 1e-9);
  EXPECT_GT(g->at(0, 0), 0.5f);   // the table top
  EXPECT_GE(g->at(1, 0), 0.f);    // seen free from floor to robot height
  EXPECT_LT(g->at(1, 0), 0.5f);
  EXPECT_LT(g->at(2, 0), 0.f);    // the laser's plane alone: unknown
  EXPECT_LT(g->at(3, 0), 0.f);    // 9 of 23 band voxels: unknown at 50 %
  ProjectOptions lenient;
  lenient.min_free_fraction = 0.35;
  const auto g2 = projectOctree(t, lenient);
  EXPECT_GE(g2->at(3, 0), 0.f);
  EXPECT_LT(g2->at(3, 0), 0.5f);  // the voxel at 1.5 m is above the band
  ProjectOptions high;
  high.z_max = 2.0;
  EXPECT_GT(projectOctree(t, high)->at(3, 0), 0.5f);
}

TEST(OctomapProject, AnUnseenLevelBetweenSeenFreeOnesIsNotFree) {
  // Seen free from 0.05 to 1.2 m but for the level of a table top (0.70-0.75 m) that no ray hit
  // or crossed: the rays went under and over it.
  octomap::OcTree t(0.05);
  for (double z = 0.075; z < 1.2; z += 0.05) {
    if (std::fabs(z - 0.725) > 0.01) t.updateNode(0.025, 0.025, z, false);
  }
  EXPECT_LT(projectOctree(t, ProjectOptions{})->at(0, 0), 0.f);
  ProjectOptions one;
  one.max_holes = 1;
  EXPECT_GE(projectOctree(t, one)->at(0, 0), 0.f);
}

TEST(OctomapProject, TheStageRefusesAnEmptyBand) {
  EXPECT_THROW(StageRunner::of<OctomapProject>({{"z_min", 1.0}, {"z_max", 0.5}}), InputError);
}

// A laser scan of 181 beams over +-90 deg, every beam at `range`.
std::shared_ptr<msg::LaserScan> scanAt(Time stamp, float range) {
  auto s = std::make_shared<msg::LaserScan>();
  s->header.stamp = stamp;
  s->header.frame_id = "base_laser";
  s->angle_min = static_cast<float>(-M_PI / 2);
  s->angle_increment = static_cast<float>(M_PI / 180);
  s->range_min = 0.1f;
  s->range_max = 30.f;
  s->ranges.assign(181, range);
  return s;
}

class Octomap3DStage : public ::testing::Test {
 protected:
  // Clouds, tf and trajectory (unless `trajectory` is false) wired, depth not (so laser_height
  // is a param).
  void make(nlohmann::json params, bool trajectory = true) {
    params["laser_height"] = 0.2;
    if (!params.contains("cloud_focal")) {
      params["cloud_focal"] = 400.0;
      params["cloud_baseline"] = 0.12;
    }
    StageRunner::Options options;
    options.unconnected = {Octomap3DMapper::kDepth.name};
    if (!trajectory) options.unconnected.insert(Octomap3DMapper::kTrajectory.name);
    runner.emplace(StageRunner::of<Octomap3DMapper>(params, options));
  }
  void pose(Time t, Pose2d p) { testing::pushPose(*runner, Octomap3DMapper::kPose, t, p); }
  void scan(Time t, float r) { runner->push(Octomap3DMapper::kScan, scanAt(t, r)); }
  // A table top 0.55 m above the laser (0.75 m above the floor), 1.5-2.5 m ahead, seen from the
  // camera 0.23 m above the laser: a grid of points on its underside.
  void table(Time t, std::string frame = "base_laser") {
    auto c = std::make_shared<msg::PointCloud>();
    c->header.stamp = t;
    c->header.frame_id = std::move(frame);
    c->sensor_origin = Eigen::Vector3f(0.f, 0.f, 0.23f);
    for (float x = 1.5f; x <= 2.5f; x += 0.02f) {
      for (float y = -0.3f; y <= 0.3f; y += 0.02f) c->points.emplace_back(x, y, 0.55f);
    }
    runner->push(Octomap3DMapper::kCloud, c);
  }
  int state(double x, double y, double z) {
    const octomap::OcTree* t = runner->as<Octomap3DMapper>().tree();
    const octomap::OcTreeNode* n = t->search(x, y, z);
    return n == nullptr ? -1 : t->isNodeOccupied(n) ? 1 : 0;
  }
  std::int64_t counter(const std::string& name) const { return runner->counter(name); }
  // The same for the last octree emitted (finish() hands the stage's own tree on).
  int emittedState(double x, double y, double z) const {
    const auto trees = runner->outputs(Octomap3DMapper::kOctree);
    if (trees.empty()) return -2;
    const octomap::OcTree& t = *trees.back()->tree;
    const octomap::OcTreeNode* n = t.search(x, y, z);
    return n == nullptr ? -1 : t.isNodeOccupied(n) ? 1 : 0;
  }
  // TableTopOccupiedSpaceUnderItFreeUnobservedUnknown's scene: the robot at the origin from 0
  // to 0.3 s, a wall 4 m around, the table top 1.5-2.5 m ahead (the second cloud in a "camera"
  // frame that tf places at the laser's origin).
  void tableScene() {
    auto tf = std::make_shared<msg::Transform>();
    tf->header.frame_id = "base_laser";
    tf->child_frame_id = "camera";
    runner->push(Octomap3DMapper::kTf, tf);
    pose(0, Pose2d{});
    scan(50'000'000, 4.01f);
    table(100'000'000);
    table(101'000'000, "camera");
    table(102'000'000);
    scan(200'000'000, 4.01f);
    pose(300'000'000, Pose2d{});
  }
  std::optional<StageRunner> runner;
};

TEST_F(Octomap3DStage, TableTopOccupiedSpaceUnderItFreeUnobservedUnknown) {
  make({});
  pose(0, Pose2d{});
  scan(50'000'000, 4.01f);  // a wall 4 m around, in the laser plane
  for (int i = 0; i < 3; ++i) table(100'000'000 + i * 1'000'000);
  scan(200'000'000, 4.01f);
  pose(300'000'000, Pose2d{});
  EXPECT_EQ(counter("scans_inserted"), 2);
  EXPECT_EQ(counter("clouds_inserted"), 3);
  EXPECT_EQ(state(2.0, 0.0, 0.775), 1);   // inside the table top (0.75 m)
  EXPECT_EQ(state(1.0, 0.0, 0.6), 0);     // on the rays, before the table
  EXPECT_EQ(state(2.0, 0.0, 0.225), 0);   // under it, in the laser's plane
  // The wall the laser hit (the beam at 0 deg ends at y = +-1e-8: either voxel row).
  EXPECT_EQ(std::max(state(4.025, 0.001, 0.225), state(4.025, -0.001, 0.225)), 1);
  EXPECT_EQ(state(2.0, 0.0, 1.5), -1);    // above the table: never observed
  EXPECT_EQ(state(-2.0, 0.0, 0.6), -1);   // behind the camera
}

TEST_F(Octomap3DStage, BadInputIsSkippedAndCounted) {
  make({});
  pose(1'000'000'000, Pose2d{});
  scan(1'000'000'000, 4.f);
  // Older than every pose.
  table(500'000'000);
  // In a frame nothing placed.
  table(1'000'000'000, "camera");
  // NaN and infinite points among good ones.
  auto c = std::make_shared<msg::PointCloud>();
  c->header.stamp = 1'000'000'000;
  c->header.frame_id = "base_laser";
  c->sensor_origin = Eigen::Vector3f(0.f, 0.f, 0.23f);
  c->points = {Eigen::Vector3f(2.f, 0.f, 0.55f), Eigen::Vector3f(NAN, 0.f, 0.5f),
               Eigen::Vector3f(INFINITY, 1.f, 0.5f)};
  runner->push(Octomap3DMapper::kCloud, c);
  pose(2'000'000'000, Pose2d{});
  EXPECT_EQ(counter("clouds_too_old"), 1);
  EXPECT_EQ(counter("clouds_unknown_frame"), 1);
  EXPECT_EQ(counter("points_not_finite"), 2);
  EXPECT_EQ(counter("clouds_inserted"), 1);
  EXPECT_NE(runner->log().find("older than every pose"), std::string::npos);
  EXPECT_NE(runner->log().find("frame 'camera'"), std::string::npos);
  // The camera frame, once tf places it, is accepted.
  auto tf = std::make_shared<msg::Transform>();
  tf->header.frame_id = "base_laser";
  tf->child_frame_id = "camera";
  runner->push(Octomap3DMapper::kTf, tf);
  table(1'500'000'000, "camera");
  scan(1'600'000'000, 4.f);
  EXPECT_EQ(counter("clouds_inserted"), 2);
}

// A back end's trajectory over the scene's 0-0.3 s: the robot `shift` metres along x, with a
// repeated stamp at the end (a jittered log) that must be skipped.
std::shared_ptr<msg::Trajectory2D> trajectory(std::uint64_t revision, double shift) {
  auto t = std::make_shared<msg::Trajectory2D>();
  t->revision = revision;
  t->nodes = {{0, {shift, 0.0, 0.0}},
              {300'000'000, {shift, 0.0, 0.0}},
              {300'000'000, {9.0, 9.0, 1.0}}};
  return t;
}

// A back end moved the robot after everything was inserted: the octree emitted at finish() is
// drawn from the newest trajectory; an older revision that comes later is ignored.
TEST_F(Octomap3DStage, RedrawsFromTheNewestTrajectory) {
  make({});
  tableScene();
  ASSERT_EQ(counter("scans_inserted"), 2);
  ASSERT_EQ(counter("clouds_inserted"), 3);
  EXPECT_EQ(state(2.0, 0.0, 0.775), 1);
  const std::int64_t free = counter("voxel_updates_free");
  const std::int64_t occupied = counter("voxel_updates_occupied");
  const std::int64_t projected = counter("points_projected");
  runner->push(Octomap3DMapper::kTrajectory, trajectory(2, 1.0));
  runner->push(Octomap3DMapper::kTrajectory, trajectory(1, 5.0));  // older: ignored
  EXPECT_EQ(counter("rebuilds"), 0);  // redrawn when the tree is emitted
  runner->finish();
  EXPECT_EQ(counter("rebuilds"), 1);
  // The live insertion's counters only.
  EXPECT_EQ(counter("scans_inserted"), 2);
  EXPECT_EQ(counter("clouds_inserted"), 3);
  EXPECT_EQ(counter("voxel_updates_free"), free);
  EXPECT_EQ(counter("voxel_updates_occupied"), occupied);
  EXPECT_EQ(counter("points_projected"), projected);
  ASSERT_EQ(runner->count(Octomap3DMapper::kOctree.name), 1u);
  // The table top moved 1 m along x with the trajectory (the repeated stamp's node, which would
  // have pulled it towards (9, 9), was skipped); where it was is unknown now: no ray from the
  // camera at x = 1 passes there.
  EXPECT_EQ(emittedState(3.0, 0.0, 0.775), 1);
  EXPECT_EQ(emittedState(2.0, 0.0, 0.775), -1);
  EXPECT_EQ(emittedState(2.0, 0.0, 0.6), 0);  // on the moved rays, before the table
  // The wall, 4 m from the moved laser.
  EXPECT_EQ(std::max(emittedState(5.025, 0.001, 0.225), emittedState(5.025, -0.001, 0.225)), 1);
  // Where the wall was, the moved rays pass: free.
  EXPECT_EQ(std::max(emittedState(4.025, 0.001, 0.225), emittedState(4.025, -0.001, 0.225)), 0);
  EXPECT_EQ(emittedState(7.0, 0.0, 0.775), -1);   // revision 1 came late and lost
}

// Without `trajectory` wired nothing is kept, and the tree is the one a wired stage that never
// receives a trajectory builds.
TEST_F(Octomap3DStage, WithoutTrajectoryNothingIsKeptNorChanged) {
  std::string trees[2];
  for (int wired = 0; wired < 2; ++wired) {
    make({}, wired == 1);
    tableScene();
    runner->finish();
    EXPECT_EQ(runner->as<Octomap3DMapper>().keptForRedraw(), wired == 1 ? 5u : 0u);
    EXPECT_EQ(counter("rebuilds"), 0);
    EXPECT_EQ(counter("clouds_inserted"), 3);
    const auto emitted = runner->outputs(Octomap3DMapper::kOctree);
    ASSERT_EQ(emitted.size(), 1u);
    std::ostringstream out;
    ASSERT_TRUE(emitted.front()->tree->write(out));
    trees[wired] = out.str();
  }
  EXPECT_FALSE(trees[0].empty());
  EXPECT_EQ(trees[0], trees[1]);
}

TEST_F(Octomap3DStage, ConfigureRefusesWhatTheSchemaCannotSay) {
  StageRunner::Options options;
  options.unconnected = {Octomap3DMapper::kDepth.name, Octomap3DMapper::kTf.name};
  // Input cloud wired, paper band, no focal length.
  EXPECT_THROW(StageRunner::of<Octomap3DMapper>({{"laser_height", 0.2}}, options), InputError);
}

}  // namespace
}  // namespace strata::mapping
