// depth.median_downsample and depth.height_filter cores (paper section 3.1): median squares
// remove injected outliers, the height band keeps the wall and drops floor and ceiling.
#include "depth_filters.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "stereo_test_util.h"

namespace strata::stereo {
namespace {

msg::DepthImage constantDepth(std::uint32_t w, std::uint32_t h, float z) {
  msg::DepthImage d;
  d.width = w;
  d.height = h;
  d.depth.assign(static_cast<std::size_t>(w) * h, z);
  d.calibration = testing::paperCalibration(w, h);
  d.intrinsics = d.calibration.left;
  return d;
}

TEST(MedianDownsample, SquaresRemoveSaltOutliers) {
  // A plane at 2 m, 12 % of its pixels replaced by outliers (near, far, NaN, zero, negative).
  msg::DepthImage d = constantDepth(640, 480, 2.0f);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> uni(0.f, 1.f);
  const float outliers[] = {0.3f, 9.5f, NAN, 0.f, -1.f, INFINITY};
  std::size_t injected = 0;
  for (float& z : d.depth) {
    if (uni(rng) < 0.12f) {
      z = outliers[rng() % 6];
      ++injected;
    }
  }
  ASSERT_GT(injected, 30000u);
  msg::DepthImage out;
  EXPECT_EQ(medianDownsample(d, 8, defaultMinValid(8), &out), 80u * 60u);
  ASSERT_EQ(out.width, 80u);
  ASSERT_EQ(out.height, 60u);
  ASSERT_EQ(out.depth.size(), 80u * 60u);
  for (float z : out.depth) ASSERT_EQ(z, 2.0f);  // exactly the plane: a median, not a mean
}

TEST(MedianDownsample, MedianIsAMeasuredDepthAtAnEdge) {
  // Left half of each square at 1 m, right half at 3 m: a blend (2 m) would be a phantom.
  msg::DepthImage d = constantDepth(16, 8, 1.0f);
  for (std::uint32_t v = 0; v < 8; ++v) {
    for (std::uint32_t u = 0; u < 16; ++u) d.depth[v * 16 + u] = (u % 8) < 4 ? 1.f : 3.f;
  }
  msg::DepthImage out;
  medianDownsample(d, 8, 1, &out);
  EXPECT_EQ(out.depth[0], 1.f);
  EXPECT_EQ(out.depth[1], 1.f);
}

TEST(MedianDownsample, SquaresWithTooFewValidDepthsAreNaN) {
  msg::DepthImage d = constantDepth(16, 8, NAN);
  for (int i = 0; i < 15; ++i) d.depth[(i / 8) * 16 + i % 8] = 1.5f;      // 15 valid in square 0
  for (int i = 0; i < 16; ++i) d.depth[(i / 8) * 16 + 8 + i % 8] = 2.5f;  // 16 in square 1
  msg::DepthImage out;
  EXPECT_EQ(defaultMinValid(8), 16);
  EXPECT_EQ(medianDownsample(d, 8, 16, &out), 1u);
  EXPECT_TRUE(std::isnan(out.depth[0]));
  EXPECT_EQ(out.depth[1], 2.5f);
}

TEST(MedianDownsample, PartialSquaresAreDroppedAndIntrinsicsFollowPixelCentres) {
  msg::DepthImage d = constantDepth(70, 50, 2.f);
  msg::DepthImage out;
  medianDownsample(d, 8, 16, &out);
  EXPECT_EQ(out.width, 8u);
  EXPECT_EQ(out.height, 6u);
  EXPECT_EQ(out.intrinsics.width, 8u);
  EXPECT_EQ(out.intrinsics.height, 6u);
  EXPECT_FALSE(checkDepthImage(out).has_value());
  // A point seen at the centre of square (U, V), full-resolution pixel a*U + (a-1)/2, projects
  // to the integer pixel (U, V) with the scaled intrinsics.
  const msg::CameraIntrinsics& k = d.intrinsics;
  const msg::CameraIntrinsics& s = out.intrinsics;
  EXPECT_DOUBLE_EQ(s.fx, k.fx / 8);
  for (int U : {0, 3, 7}) {
    const double u_full = 8 * U + 3.5;
    const double x_over_z = (u_full - k.cx) / k.fx;
    EXPECT_NEAR(x_over_z * s.fx + s.cx, U, 1e-9);
  }
  for (int V : {0, 5}) {
    const double v_full = 8 * V + 3.5;
    EXPECT_NEAR((v_full - k.cy) / k.fy * s.fy + s.cy, V, 1e-9);
  }
  // Square 1: the identity.
  const msg::CameraIntrinsics same = downsampleIntrinsics(k, 1);
  EXPECT_DOUBLE_EQ(same.cx, k.cx);
  EXPECT_DOUBLE_EQ(same.cy, k.cy);
}

TEST(CheckDepthImage, SizeMismatchesAreNamed) {
  msg::DepthImage d = constantDepth(64, 48, 2.f);
  EXPECT_FALSE(checkDepthImage(d).has_value());
  d.intrinsics.width = 640;
  ASSERT_TRUE(checkDepthImage(d).has_value());
  EXPECT_NE(checkDepthImage(d)->find("intrinsics"), std::string::npos);
  d = constantDepth(64, 48, 2.f);
  d.depth.pop_back();
  ASSERT_TRUE(checkDepthImage(d).has_value());
  EXPECT_NE(checkDepthImage(d)->find("values"), std::string::npos);
}

// Ray-cast depth of a room seen by the paper's rig (camera 0.43 m above the floor, looking
// along the laser's x axis): floor at height 0, a wall 4 m ahead, a ceiling at 1.6 m. `surface`
// receives 0 floor, 1 wall, 2 ceiling and `height` the true height of each pixel's point.
struct Room {
  msg::DepthImage depth;
  std::vector<int> surface;
  std::vector<double> height;
};

Room renderRoom(std::uint32_t w, std::uint32_t h) {
  constexpr double kWall = 4.0, kCeiling = 1.6;
  Room room;
  room.depth = constantDepth(w, h, NAN);
  const msg::StereoCalibration& c = room.depth.calibration;
  const Eigen::Matrix3d R = c.laser_to_camera.linear();
  const double cam_h = c.laser_height + c.laser_to_camera.translation().z();
  for (std::uint32_t v = 0; v < h; ++v) {
    for (std::uint32_t u = 0; u < w; ++u) {
      const Eigen::Vector3d ray_cam((u - c.left.cx) / c.left.fx, (v - c.left.cy) / c.left.fy, 1);
      const Eigen::Vector3d ray = R * ray_cam;  // laser frame, z up
      double t = kWall / ray.x();
      int surface = 1;
      if (ray.z() < 0 && -cam_h / ray.z() < t) {
        t = -cam_h / ray.z();
        surface = 0;
      }
      if (ray.z() > 0 && (kCeiling - cam_h) / ray.z() < t) {
        t = (kCeiling - cam_h) / ray.z();
        surface = 2;
      }
      room.depth.depth[v * w + u] = static_cast<float>(t * ray_cam.z());
      room.surface.push_back(surface);
      room.height.push_back(cam_h + t * ray.z());
    }
  }
  return room;
}

TEST(HeightFilter, OnlyTheWallBandSurvives) {
  const Room room = renderRoom(160, 120);
  std::size_t floor = 0, ceiling = 0, band = 0;
  for (std::size_t i = 0; i < room.surface.size(); ++i) {
    floor += room.surface[i] == 0;
    ceiling += room.surface[i] == 2;
    band += room.surface[i] == 1 && room.height[i] >= 0.05 && room.height[i] <= 1.2;
  }
  ASSERT_GT(floor, 1000u);  // the scene shows all three surfaces and wall outside the band
  ASSERT_GT(ceiling, 1000u);
  ASSERT_LT(band + floor + ceiling, room.surface.size());

  msg::DepthImage out;
  std::vector<Eigen::Vector3f> points;
  const HeightFilterStats s = heightFilter(room.depth, HeightFilterOptions{}, &out, &points);
  ASSERT_EQ(out.depth.size(), room.depth.depth.size());
  EXPECT_EQ(out.width, room.depth.width);
  EXPECT_EQ(out.intrinsics.fx, room.depth.intrinsics.fx);
  std::size_t kept = 0;
  for (std::size_t i = 0; i < room.surface.size(); ++i) {
    const double hgt = room.height[i];
    if (room.surface[i] != 1) {
      EXPECT_TRUE(std::isnan(out.depth[i])) << "floor or ceiling pixel " << i << " kept";
    } else if (hgt > 0.06 && hgt < 1.19) {
      EXPECT_EQ(out.depth[i], room.depth.depth[i]) << "wall pixel " << i << " at " << hgt;
    } else if (hgt < 0.04 || hgt > 1.21) {
      EXPECT_TRUE(std::isnan(out.depth[i])) << "wall pixel " << i << " at " << hgt;
    }
    kept += !std::isnan(out.depth[i]);
  }
  EXPECT_EQ(kept, s.kept);
  EXPECT_NEAR(static_cast<double>(s.kept), static_cast<double>(band), band * 0.02);
  EXPECT_EQ(s.kept + s.below + s.above, room.surface.size());
  // The points are the wall, in the laser frame (x ahead, z up from the laser).
  ASSERT_EQ(points.size(), s.kept);
  for (const Eigen::Vector3f& p : points) {
    ASSERT_NEAR(p.x(), 4.0f, 1e-3f);
    ASSERT_GE(p.z() + 0.2f, 0.05f - 1e-4f);
    ASSERT_LE(p.z() + 0.2f, 1.2f + 1e-4f);
  }
}

TEST(HeightFilter, BandFollowsTheParams) {
  const Room room = renderRoom(160, 120);
  msg::DepthImage out;
  HeightFilterOptions o;
  o.floor_clearance = -10;  // keep everything up to the robot's height, floor included
  o.robot_height = 10;
  const HeightFilterStats s = heightFilter(room.depth, o, &out, nullptr);
  EXPECT_EQ(s.kept, room.surface.size());
  EXPECT_EQ(s.below + s.above, 0u);
}

}  // namespace
}  // namespace strata::stereo
