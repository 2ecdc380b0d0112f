// The matchers on real benchmark logs, scored with the relations metric (Kummerle et al. 2009)
// against the published ground-truth relations. Without loop closure, each matcher must beat
// the published scan-matching-only figure (../shared/data/README.md).
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "scan_matching_stage.h"
#include "slam_test_util.h"

namespace strata::slam {
namespace {

namespace fs = std::filesystem;
using namespace strata::slam::testing;

#define SKIP_WITHOUT(path) \
  if (!fs::exists(path)) GTEST_SKIP() << "data not found: " << (path)

template <class StageT>
RelationsError runOnCarmen(const char* name, const std::string& clf, const std::string& rel) {
  static const std::vector<Delivery> deliveries = readCarmen(clf);
  auto ctx = stageContext(paramsWithOverrides(nlohmann::json::object()));
  StageT stage;
  const auto t0 = std::chrono::steady_clock::now();
  const auto poses = runStage(stage, *ctx, deliveries);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (const char* dir = std::getenv("SLAM_TEST_DUMP")) {
    // For looking at a run: the trajectory as "t x y theta" lines.
    std::ofstream out(std::string(dir) + "/" + name + ".txt");
    for (const auto& p : poses) {
      out << std::fixed << toSeconds(p->header.stamp) << " " << p->pose.x << " " << p->pose.y << " "
          << p->pose.theta << "\n";
    }
  }
  const RelationsError e = evaluateRelations(trajectoryOf(poses), loadRelations(rel));
  std::printf(
      "%s: %zu poses, relations %zu (missing %zu): translation %.4f +/- %.4f m, rotation "
      "%.3f +/- %.3f deg (local %zu: %.4f m); %.2f s wall; too few points %lld, rejected %lld, "
      "keyframes %lld\n",
      name, poses.size(), e.used, e.missing, e.trans_mean, e.trans_std, e.rot_mean, e.rot_std,
      e.local, e.local_trans_mean, wall,
      static_cast<long long>(ctx->counterValue("scans_too_few_points")),
      static_cast<long long>(ctx->counterValue("matches_rejected")),
      static_cast<long long>(ctx->counterValue("keyframes")));
  EXPECT_EQ(e.missing, 0u);
  return e;
}

TEST(MitCsail, CorrelativeBeatsPublishedScanMatching) {
  SKIP_WITHOUT(STRATA_MIT_CSAIL_CLF);
  const auto e = runOnCarmen<CorrelativeStage>("mit-csail slam.correlative", STRATA_MIT_CSAIL_CLF,
                                               STRATA_MIT_CSAIL_RELATIONS);
  EXPECT_LT(e.trans_mean, 0.106);
}

TEST(MitCsail, IcpBeatsPublishedScanMatching) {
  SKIP_WITHOUT(STRATA_MIT_CSAIL_CLF);
  const auto e =
      runOnCarmen<IcpStage>("mit-csail slam.icp", STRATA_MIT_CSAIL_CLF, STRATA_MIT_CSAIL_RELATIONS);
  EXPECT_LT(e.trans_mean, 0.106);
}

TEST(MitCsail, OdometryAloneIsWorse) {
  SKIP_WITHOUT(STRATA_MIT_CSAIL_CLF);
  std::vector<std::pair<Time, Pose2d>> odom;
  for (const auto& d : readCarmen(STRATA_MIT_CSAIL_CLF)) {
    if (d.port == "odom") {
      odom.emplace_back(d.message->header.stamp,
                        std::static_pointer_cast<const msg::Odometry>(d.message)->pose);
    }
  }
  const auto e = evaluateRelations(odom, loadRelations(STRATA_MIT_CSAIL_RELATIONS));
  std::printf(
      "mit-csail odometry: translation %.4f +/- %.4f m, rotation %.3f +/- %.3f deg (local %zu: "
      "%.4f m)\n",
      e.trans_mean, e.trans_std, e.rot_mean, e.rot_std, e.local, e.local_trans_mean);
  EXPECT_GT(e.trans_mean, 0.106);
}

}  // namespace
}  // namespace strata::slam
