// Shared fixtures of the cloud plugin's tests: clouds with known points, and a fresh folder.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "strata/messages.h"
#include "test_support.h"

namespace strata::cloud::testing {

// A cloud in "base_laser" at 12.5 s whose sensor is at (0.1, -0.05, 0.3).
inline std::shared_ptr<msg::PointCloud> makeCloud(std::vector<Eigen::Vector3f> points) {
  auto c = std::make_shared<msg::PointCloud>();
  c->header.stamp = 12'500'000'000;
  c->header.frame_id = "base_laser";
  c->sensor_origin = Eigen::Vector3f(0.1f, -0.05f, 0.3f);
  c->points = std::move(points);
  return c;
}

// n points uniform in the cube [centre - half, centre + half]^3, seeded.
inline std::vector<Eigen::Vector3f> uniformCube(std::size_t n, const Eigen::Vector3f& centre,
                                                float half, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> d(-half, half);
  std::vector<Eigen::Vector3f> out;
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i)
    out.push_back(centre + Eigen::Vector3f(d(rng), d(rng), d(rng)));
  return out;
}

// A fresh temporary directory per test, removed afterwards (tests/support's TempDir).
class TestDir : public strata::testing::TempDir {
 public:
  TestDir() : TempDir("strata_cloud_test") {}
};

}  // namespace strata::cloud::testing
