// depth.to_cloud under StageRunner: the pinhole model pixel by pixel in both frames,
// frame ids and sensor origins, pixels without depth counted and never points, max_depth, and
// malformed images dropped and counted.
#include "depth_to_cloud.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "strata/testing.h"

namespace strata::cloud {
namespace {

using strata::testing::StageRunner;

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

// 4 x 3, fx 100, fy 120, principal point (1.5, 1.0); depth 1 + 0.25 u + 0.5 v, except row 0,
// which holds NaN, +inf, 0 and -1: 8 pixels with depth. The camera sits at (0.1, -0.05, 0.3) in
// the laser frame looking along the laser's x axis (optical z = laser x, optical x = laser -y,
// optical y = laser -z).
std::shared_ptr<msg::DepthImage> makeImage() {
  auto d = std::make_shared<msg::DepthImage>();
  d->header.stamp = 7'250'000'000;
  d->header.frame_id = "left_camera";
  d->width = 4;
  d->height = 3;
  d->intrinsics = {100.0, 120.0, 1.5, 1.0, 4, 3};
  d->calibration.left = d->intrinsics;
  d->depth.resize(12);
  for (std::uint32_t v = 0; v < 3; ++v) {
    for (std::uint32_t u = 0; u < 4; ++u) d->depth[v * 4 + u] = 1.f + 0.25f * u + 0.5f * v;
  }
  d->depth[0] = kNaN;
  d->depth[1] = kInf;
  d->depth[2] = 0.f;
  d->depth[3] = -1.f;
  Eigen::Matrix3d r;
  r << 0, 0, 1,  //
      -1, 0, 0,  //
      0, -1, 0;
  d->calibration.laser_to_camera = Eigen::Isometry3d::Identity();
  d->calibration.laser_to_camera.linear() = r;
  d->calibration.laser_to_camera.translation() = Eigen::Vector3d(0.1, -0.05, 0.3);
  return d;
}

struct Outcome {
  std::unique_ptr<StageRunner> runner;
  std::vector<Ptr<msg::PointCloud>> clouds;
};

Outcome run(nlohmann::json params, const std::vector<std::shared_ptr<msg::DepthImage>>& images) {
  Outcome r;
  r.runner = std::make_unique<StageRunner>(StageRunner::of<DepthToCloudStage>(std::move(params)));
  for (const auto& image : images) r.runner->push(DepthToCloudStage::kDepth, image);
  r.clouds = r.runner->outputs(DepthToCloudStage::kCloud);
  return r;
}

// The optical-frame point of pixel (u, v) at depth z, by the pinhole model.
Eigen::Vector3d pinhole(double u, double v, double z) {
  return {(u - 1.5) / 100.0 * z, (v - 1.0) / 120.0 * z, z};
}

TEST(DepthToCloud, CameraFramePointsFollowThePinholeModel) {
  const Outcome r = run({}, {makeImage()});
  ASSERT_EQ(r.clouds.size(), 1u);
  const msg::PointCloud& c = *r.clouds[0];
  EXPECT_EQ(c.header.frame_id, "left_camera");
  EXPECT_EQ(c.header.stamp, 7'250'000'000);
  EXPECT_EQ(c.sensor_origin, Eigen::Vector3f::Zero());
  ASSERT_EQ(c.points.size(), 8u);
  // Pixel (3, 2): z = 1 + 0.75 + 1.0 = 2.75, x = 1.5 / 100 * 2.75, y = 1 / 120 * 2.75. The last
  // point (row-major order).
  EXPECT_NEAR(c.points[7].x(), 0.04125, 1e-7);
  EXPECT_NEAR(c.points[7].y(), 2.75 / 120.0, 1e-7);
  EXPECT_EQ(c.points[7].z(), 2.75f);
  // Pixel (0, 1): left of the principal point, on its row: x < 0, y = 0.
  EXPECT_NEAR(c.points[0].x(), -1.5 / 100.0 * 1.5, 1e-7);
  EXPECT_EQ(c.points[0].y(), 0.f);
  EXPECT_EQ(c.points[0].z(), 1.5f);
  // Every point, in row-major pixel order.
  std::size_t i = 0;
  for (std::uint32_t v = 1; v < 3; ++v) {
    for (std::uint32_t u = 0; u < 4; ++u, ++i) {
      const Eigen::Vector3d want = pinhole(u, v, 1.0 + 0.25 * u + 0.5 * v);
      EXPECT_LT((c.points[i].cast<double>() - want).norm(), 1e-6) << "pixel " << u << ", " << v;
    }
  }
  EXPECT_EQ(r.runner->counter("pixels_without_depth"), 4);
  EXPECT_EQ(r.runner->counter("points"), 8);
  EXPECT_EQ(r.runner->counter("frames_rejected"), 0);
}

TEST(DepthToCloud, LaserFramePointsAreMovedByTheCalibration) {
  const Outcome r = run({{"frame", "laser"}}, {makeImage()});
  ASSERT_EQ(r.clouds.size(), 1u);
  const msg::PointCloud& c = *r.clouds[0];
  EXPECT_EQ(c.header.frame_id, "base_laser");
  EXPECT_EQ(c.header.stamp, 7'250'000'000);
  EXPECT_EQ(c.sensor_origin, Eigen::Vector3f(0.1f, -0.05f, 0.3f));
  ASSERT_EQ(c.points.size(), 8u);
  // Pixel (3, 2) by hand: laser x = 0.1 + z, y = -0.05 - x_cam, z = 0.3 - y_cam.
  EXPECT_NEAR(c.points[7].x(), 0.1 + 2.75, 1e-6);
  EXPECT_NEAR(c.points[7].y(), -0.05 - 0.04125, 1e-6);
  EXPECT_NEAR(c.points[7].z(), 0.3 - 2.75 / 120.0, 1e-6);
  const Eigen::Isometry3d t = makeImage()->calibration.laser_to_camera;
  std::size_t i = 0;
  for (std::uint32_t v = 1; v < 3; ++v) {
    for (std::uint32_t u = 0; u < 4; ++u, ++i) {
      const Eigen::Vector3d want = t * pinhole(u, v, 1.0 + 0.25 * u + 0.5 * v);
      EXPECT_LT((c.points[i].cast<double>() - want).norm(), 1e-6) << "pixel " << u << ", " << v;
    }
  }
  EXPECT_EQ(r.runner->counter("pixels_without_depth"), 4);

  const Outcome named = run({{"frame", "laser"}, {"laser_frame", "laser"}}, {makeImage()});
  ASSERT_EQ(named.clouds.size(), 1u);
  EXPECT_EQ(named.clouds[0]->header.frame_id, "laser");
}

TEST(DepthToCloud, ImageWithoutFrameIdTakesCameraFrameParam) {
  auto image = makeImage();
  image->header.frame_id.clear();
  EXPECT_EQ(run({}, {image}).clouds.at(0)->header.frame_id, "camera");
  EXPECT_EQ(run({{"camera_frame", "cam0"}}, {image}).clouds.at(0)->header.frame_id, "cam0");
}

TEST(DepthToCloud, PixelsWithoutDepthAreCountedAndNeverPoints) {
  auto image = makeImage();
  image->depth[5] = kNaN;   // (1, 1)
  image->depth[6] = -kInf;  // (2, 1)
  image->depth[11] = 0.f;   // (3, 2)
  const Outcome r = run({}, {image, image});
  ASSERT_EQ(r.clouds.size(), 2u);
  EXPECT_EQ(r.clouds[1]->points.size(), 5u);
  for (const auto& p : r.clouds[1]->points) {
    EXPECT_TRUE(p.allFinite());
    EXPECT_GT(p.z(), 0.f);
  }
  EXPECT_EQ(r.runner->counter("pixels_without_depth"), 2 * 7);
  EXPECT_EQ(r.runner->counter("points"), 2 * 5);

  // No depth at all: an empty cloud, still emitted with its header.
  auto none = makeImage();
  none->depth.assign(12, kNaN);
  const Outcome empty = run({{"frame", "laser"}}, {none});
  ASSERT_EQ(empty.clouds.size(), 1u);
  EXPECT_TRUE(empty.clouds[0]->points.empty());
  EXPECT_EQ(empty.clouds[0]->sensor_origin, Eigen::Vector3f(0.1f, -0.05f, 0.3f));
  EXPECT_EQ(empty.runner->counter("pixels_without_depth"), 12);
}

TEST(DepthToCloud, MaxDepthDropsDeeperPixels) {
  // Depths of rows 1 and 2: 1.5 1.75 2 2.25 / 2 2.25 2.5 2.75; at most 2 m keeps four.
  const Outcome r = run({{"max_depth", 2.0}}, {makeImage()});
  ASSERT_EQ(r.clouds.size(), 1u);
  ASSERT_EQ(r.clouds[0]->points.size(), 4u);
  for (const auto& p : r.clouds[0]->points) EXPECT_LE(p.z(), 2.f);
  EXPECT_EQ(r.runner->counter("pixels_beyond_max_depth"), 4);
  EXPECT_EQ(r.runner->counter("pixels_without_depth"), 4);
}

TEST(DepthToCloud, MalformedImagesAreCountedAndEmitNothing) {
  auto short_buffer = makeImage();
  short_buffer->depth.pop_back();
  auto wrong_size = makeImage();
  wrong_size->intrinsics.width = 8;
  auto zero_fx = makeImage();
  zero_fx->intrinsics.fx = 0.0;
  auto negative_fy = makeImage();
  negative_fy->intrinsics.fy = -120.0;
  auto nan_fx = makeImage();
  nan_fx->intrinsics.fx = std::nan("");
  const Outcome r = run({}, {short_buffer, wrong_size, zero_fx, negative_fy, nan_fx});
  EXPECT_TRUE(r.clouds.empty());
  EXPECT_EQ(r.runner->counter("frames_rejected"), 5);
  EXPECT_EQ(r.runner->counter("points"), 0);
  EXPECT_EQ(r.runner->counter("pixels_without_depth"), 0);
  const std::string log = r.runner->log();
  const auto first = log.find("frames_rejected");
  ASSERT_NE(first, std::string::npos) << log;
  EXPECT_NE(log.find("holds 11 values"), std::string::npos) << log;
  EXPECT_EQ(log.find("frames_rejected", first + 1), std::string::npos) << "warned once: " << log;

  // Each reason on its own.
  EXPECT_NE(checkDepthImage(*wrong_size).value_or("").find("intrinsics are for 8 x 3"),
            std::string::npos);
  EXPECT_TRUE(checkDepthImage(*zero_fx).has_value());
  EXPECT_TRUE(checkDepthImage(*negative_fy).has_value());
  EXPECT_FALSE(checkDepthImage(*makeImage()).has_value());

  // A good image after the bad ones still gets through.
  const Outcome mixed = run({}, {zero_fx, makeImage()});
  EXPECT_EQ(mixed.clouds.size(), 1u);
  EXPECT_EQ(mixed.runner->counter("frames_rejected"), 1);
}

}  // namespace
}  // namespace strata::cloud
