// Tests of the loop-closure pieces: BranchAndBoundMatcher against an exhaustive search, and
// PoseGraph2D with true and injected false closures.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "branch_and_bound_matcher.h"
#include "pose_graph_2d.h"
#include "slam_test_util.h"

namespace strata::slam {
namespace {

using testing::castScan;
using testing::roomWorld;

// The room's walls sampled every 2 cm, in the world frame.
Points2d roomPoints() {
  Points2d out;
  for (const auto& s : roomWorld()) {
    const double len = (s.b - s.a).norm();
    const int n = static_cast<int>(len / 0.02);
    for (int i = 0; i <= n; ++i) out.push_back(s.a + (s.b - s.a) * (i / static_cast<double>(n)));
  }
  return out;
}

Points2d scanPoints(const Pose2d& pose) {
  const msg::LaserScan scan = castScan(roomWorld(), pose, 361, M_PI, 20.0);
  ScanPointsOptions o;
  return voxelFilter(scanToPoints(scan, o), 0.05);
}

double meanLikelihood(const LikelihoodField2D& f, const Points2d& pts, const Pose2d& pose) {
  double s = 0;
  for (const auto& p : pts) {
    const Eigen::Vector2d q = pose * p;
    s += std::lround(std::clamp(f.at(f.cellX(q.x()), f.cellY(q.y())), 0.f, 1.f) * 255.f);
  }
  return s / (255.0 * pts.size());
}

TEST(BranchAndBound, FindsThePoseOfAScanFromAGuessMetresOff) {
  LikelihoodField2D field;
  field.build(roomPoints(), 0.05, 0.05, 1, 0.5);
  const PrecomputationStack stack(field, 7);
  const Pose2d truth{1.0, -0.5, 0.4};
  const Points2d pts = scanPoints(truth);
  BranchAndBoundOptions o;
  o.linear_window = 3.0;
  o.angular_window = 0.6;
  o.min_score = 0.3;
  const Pose2d guess{truth.x - 1.7, truth.y + 1.2, truth.theta - 0.45};
  const auto r = branchAndBoundMatch(pts, guess, stack, o);
  ASSERT_TRUE(r.has_value());
  EXPECT_NEAR(r->pose.x, truth.x, 0.051);
  EXPECT_NEAR(r->pose.y, truth.y, 0.051);
  EXPECT_NEAR(normalizeAngle(r->pose.theta - truth.theta), 0.0, 0.015);  // the step: 0.01 rad
  EXPECT_GT(r->score, 0.8);
}

// The pruned search returns the exhaustive search's best score, having scored a small part of
// the window.
TEST(BranchAndBound, IsExactAgainstTheExhaustiveSearch) {
  LikelihoodField2D field;
  field.build(roomPoints(), 0.05, 0.05, 1, 0.5);
  for (int depth : {0, 3, 6}) {
    const PrecomputationStack stack(field, depth + 1);
    const Pose2d truth{-2.0, 0.3, -0.2};
    const Points2d pts = scanPoints(truth);
    BranchAndBoundOptions o;
    o.linear_window = 0.5;
    o.angular_window = 0.1;
    o.min_score = 0.0;
    const Pose2d guess{truth.x + 0.31, truth.y - 0.22, truth.theta + 0.05};
    const auto r = branchAndBoundMatch(pts, guess, stack, o);
    ASSERT_TRUE(r.has_value());
    // Exhaustive: the same angles and translations.
    std::vector<double> ranges;
    for (const auto& p : pts) ranges.push_back(p.norm());
    std::sort(ranges.begin(), ranges.end());
    const double d_max = ranges[ranges.size() * 9 / 10];
    const double step = std::acos(1.0 - 0.05 * 0.05 / (2 * d_max * d_max));
    const int na = static_cast<int>(std::ceil(0.1 / step));
    const int lim = static_cast<int>(std::ceil(0.5 / 0.05));
    double best = 0;
    for (int k = -na; k <= na; ++k) {
      for (int u = -lim; u <= lim; ++u) {
        for (int v = -lim; v <= lim; ++v) {
          best = std::max(best, meanLikelihood(field, pts,
                                               {guess.x + u * 0.05, guess.y + v * 0.05,
                                                guess.theta + k * step}));
        }
      }
    }
    EXPECT_NEAR(r->score, best, 1e-9) << "depth " << depth;
    const long window = static_cast<long>(2 * na + 1) * (2 * lim + 1) * (2 * lim + 1);
    if (depth == 6) {
      EXPECT_LT(r->nodes_visited, window / 4) << "depth " << depth;
    }
  }
}

TEST(BranchAndBound, NothingAboveMinScoreIsNothing) {
  LikelihoodField2D field;
  field.build(roomPoints(), 0.05, 0.05, 1, 0.5);
  const PrecomputationStack stack(field, 5);
  Points2d far;  // a scan of a place 40 m away: nothing of it lands on the room
  for (int i = 0; i < 100; ++i) far.emplace_back(40.0 + 0.05 * i, 40.0);
  EXPECT_FALSE(branchAndBoundMatch(far, {}, stack, {}).has_value());
}

// A robot drives a 6 m x 4 m rectangle three times, a node every 0.2 m. The sequential edges
// drift (a small heading bias per node); true closures join each lap to the first one at the
// rectangle's corners.
struct LoopWorld {
  std::vector<Pose2d> truth;
  PoseGraph2D graph;
};

LoopWorld loopWorld(unsigned seed) {
  LoopWorld w;
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  const double side[4] = {6.0, 4.0, 6.0, 4.0};
  Pose2d p;
  for (int lap = 0; lap < 3; ++lap) {
    for (int s = 0; s < 4; ++s) {
      const int steps = static_cast<int>(side[s] / 0.2);
      for (int i = 0; i < steps; ++i) {
        w.truth.push_back(p);
        p = p * Pose2d{0.2, 0.0, i == steps - 1 ? M_PI / 2 : 0.0};
      }
    }
  }
  w.graph.addNode(w.truth[0]);
  Pose2d est = w.truth[0];
  for (std::size_t i = 1; i < w.truth.size(); ++i) {
    const Pose2d rel = w.truth[i - 1].inverse() * w.truth[i];
    const Pose2d measured{rel.x + 0.003 * noise(rng), rel.y + 0.003 * noise(rng),
                          rel.theta + 0.002 + 0.001 * noise(rng)};
    est = est * measured;
    w.graph.addNode(est);
    PoseGraphEdge e;
    e.a = static_cast<int>(i) - 1;
    e.b = static_cast<int>(i);
    e.relative = measured;
    e.sigma_xy = 0.005;
    e.sigma_theta = 0.003;
    w.graph.addEdge(e);
  }
  const int lap_nodes = static_cast<int>(w.truth.size()) / 3;
  for (int lap = 1; lap < 3; ++lap) {
    for (int i = 0; i < lap_nodes; i += 5) {
      const int a = i, b = lap * lap_nodes + i;
      PoseGraphEdge e;
      e.a = a;
      e.b = b;
      e.relative = w.truth[a].inverse() * w.truth[b];
      e.relative.x += 0.01 * noise(rng);
      e.relative.y += 0.01 * noise(rng);
      e.kind = EdgeKind::kLoopClosure;
      e.sigma_xy = 0.02;
      e.sigma_theta = 0.01;
      w.graph.addEdge(e);
    }
  }
  return w;
}

double rmse(const LoopWorld& w) {
  double s = 0;
  for (std::size_t i = 0; i < w.truth.size(); ++i) {
    const Pose2d& e = w.graph.node(static_cast<int>(i));
    s += std::pow(e.x - w.truth[i].x, 2) + std::pow(e.y - w.truth[i].y, 2);
  }
  return std::sqrt(s / w.truth.size());
}

TEST(PoseGraph2D, TrueClosuresUndoTheDrift) {
  LoopWorld w = loopWorld(7);
  const double before = rmse(w);
  const PoseGraphOptimizeResult r = w.graph.optimize({});
  EXPECT_GT(before, 0.5);  // the heading bias bends three laps by metres
  EXPECT_LT(rmse(w), 0.03) << "before " << before;
  EXPECT_EQ(r.rejected, 0);
}

// Closures between two places that look alike (a corridor's two ends, a row of identical
// doors): each claims the robot is where it is not. The optimisation must reject every one of
// them and end where the graph without them ends.
TEST(PoseGraph2D, InjectedFalseClosuresAreRejectedAndChangeNothing) {
  LoopWorld clean = loopWorld(11);
  clean.graph.optimize({});
  LoopWorld w = loopWorld(11);
  const int n = static_cast<int>(w.truth.size());
  std::vector<int> false_edges;
  for (int k = 0; k < 6; ++k) {
    const int a = 5 + 9 * k, b = n / 3 + 40 + 13 * k;  // places metres apart
    PoseGraphEdge e;
    e.a = a;
    e.b = b;
    e.relative = {0.0, 0.0, 0.0};  // "b is where a was": they look alike
    e.kind = EdgeKind::kLoopClosure;
    e.sigma_xy = 0.02;
    e.sigma_theta = 0.01;
    ASSERT_GT(std::hypot(w.truth[a].x - w.truth[b].x, w.truth[a].y - w.truth[b].y), 1.0);
    false_edges.push_back(w.graph.addEdge(e));
  }
  const PoseGraphOptimizeResult r = w.graph.optimize({});
  for (int e : false_edges) EXPECT_FALSE(w.graph.edges()[static_cast<std::size_t>(e)].active);
  int true_rejected = 0;
  for (std::size_t i = 0; i < w.graph.edges().size(); ++i) {
    const PoseGraphEdge& e = w.graph.edges()[i];
    if (e.kind == EdgeKind::kLoopClosure && !e.active &&
        std::find(false_edges.begin(), false_edges.end(), static_cast<int>(i)) ==
            false_edges.end()) {
      ++true_rejected;
    }
  }
  EXPECT_EQ(true_rejected, 0);
  EXPECT_EQ(r.rejected, 6);
  EXPECT_NEAR(rmse(w), rmse(clean), 0.01);
  EXPECT_LT(rmse(w), 0.05);
}

}  // namespace
}  // namespace strata::slam
