#include "likelihood_field_2d.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace strata::slam {
namespace {

TEST(LikelihoodField2D, PeaksAtPointsAndFallsOffAsAGaussian) {
  LikelihoodField2D f;
  f.build({{1.025, 2.025}}, 0.05, 0.05, 4, 0.5);
  const int cx = f.cellX(1.025), cy = f.cellY(2.025);
  EXPECT_NEAR(f.at(cx, cy), 1.0, 1e-3);
  EXPECT_NEAR(f.at(cx + 1, cy), std::exp(-0.5), 2e-2);  // one sigma away
  EXPECT_EQ(f.at(cx + 10, cy), 0.f);                    // beyond 3 sigma
  EXPECT_EQ(f.at(-5, -5), 0.f);                         // outside the grid
  Eigen::Vector2d g;
  EXPECT_NEAR(f.interpolate({1.025, 2.025}, &g), f.at(cx, cy), 1e-3);
  f.interpolate({1.05, 2.025}, &g);
  EXPECT_LT(g.x(), 0.0);  // downhill away from the point
}

TEST(LikelihoodField2D, PooledCellsBoundTheFineCellsTheyCover) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  std::vector<Eigen::Vector2d> pts;
  for (int i = 0; i < 200; ++i) pts.emplace_back(u(rng), u(rng));
  LikelihoodField2D f;
  f.build(pts, 0.05, 0.05, 4, 0.5);
  for (int iy = -2; iy < f.height(); iy += 3) {
    for (int ix = -2; ix < f.width(); ix += 3) {
      float m = 0.f;
      for (int dy = 0; dy < 4; ++dy) {
        for (int dx = 0; dx < 4; ++dx) m = std::max(m, f.at(ix + dx, iy + dy));
      }
      ASSERT_EQ(f.pooled(ix, iy), m) << ix << "," << iy;
    }
  }
}

}  // namespace
}  // namespace strata::slam
