// The simulated stereo camera: a z-buffer rasteriser of the scene's box faces, floor and
// ceiling, with procedural textures fixed in world coordinates.
//
// Contract
// - Cameras are rectified pinholes (CameraConfig: fx = fy = (w/2) / tan(hfov/2), principal
//   point at the image centre, pixel centres at integer coordinates). The left camera's optical
//   frame (z forward, x right, y down) sits `above_laser` above the laser, looking along the
//   robot's x axis, pitched down by `pitch`; the right camera is the left one moved by
//   `baseline` along its x axis (cameraPose()).
// - render() draws every face that faces the camera (back faces are culled), clipped at a near
//   plane of 1 cm, into a z-buffer. Depth is exact per pixel: for a face on the plane
//   n . X = d (camera frame) and the pixel's ray r = ((u - cx)/fx, (v - cy)/fy, 1), the depth
//   along the optical axis is z = d / (n . r), which is the perspective-correct
//   interpolation (Heckbert and Moreton, "Interpolation for polygon texture mapping and
//   shading", 1991) without any interpolation error. A pixel is covered by a face when its
//   centre lies inside (or on the edge of) the projected, clipped polygon.
// - Shading is deferred: each pixel is shaded once, from the world point under its centre.
//   Texture "noise" is the sum of three octaves of value noise (Perlin's lattice noise with
//   smoothstep interpolation; octave k has texel scale / 2^k and weight 4:2:1) on the face's
//   two world axes, seeded by (scene seed, box, face). Octaves finer than the pixel's
//   footprint on the surface fade to their mean (a cheap band limit, as mip-mapping does),
//   so distant and grazing surfaces do not alias differently in the left and right images.
//   Because textures live in the world, both cameras see the same surface detail, which is
//   what stereo matching needs. "plain" is a flat shade. Faces are shaded by orientation
//   (1.0 up, 0.9 along x, 0.8 along y, 0.7 down) so untextured boxes still show their edges.
// - Triangles (the calibration board, scene.h Triangle), passed per frame to render(): drawn
//   from both sides, clipped at the near plane like the faces, and anti-aliased: a pixel's
//   value is c * triangle + (1 - c) * what lies behind it at the pixel's centre (a box face or
//   the background), c being the fraction of 16 x 16 sub-samples of the pixel's square that
//   fall inside the triangle and in front of the box face under the pixel's centre (pixels
//   wholly inside or outside are decided from the square's corners). So the board's edges are
//   sharp step edges with the partial coverage a camera's pixel integrates, and straight lines
//   to a sub-pixel. A pixel blends at most one triangle (the one covering it most; triangles
//   are not meant to overlap). Depth, the mask and the disparity take the triangle where the
//   pixel's centre is inside it and it is nearer than the faces. Without triangles the output
//   is exactly what it was without the feature (box scenes are unchanged).
// - Pixel noise: N(0, noise_sigma^2) grey levels added by the caller's Gaussian, in row-major
//   order, then the value is rounded and clamped to 0..255. Uncovered pixels are grey 40.
// - Outputs: 8-bit grey image; optionally the depth (CV_32F metres along the optical axis,
//   +inf where nothing was drawn) and a mask (CV_8U, 255 where a textured surface was drawn).
// - render() is const and thread-safe; results do not depend on the thread that made them.
#pragma once

#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <vector>

#include "path.h"
#include "scene.h"

namespace strata::sim {

// Pose of a camera's optical frame in the world for the robot at `robot` (true pose);
// `right` selects the right camera of the pair.
Eigen::Isometry3d cameraPose(const Scene& scene, const Pose2d& robot, bool right);

// Pose of the left camera's optical frame in the laser frame (calibration.yaml's
// laser_to_camera): at (ahead_of_laser, left_of_laser, above_laser), its optical axes the
// camera body's -y, -z and x, the body Rz(yaw) * Ry(pitch) * Rx(roll) (scene.h CameraConfig).
Eigen::Isometry3d laserToCamera(const CameraConfig& camera);

// Where a point of the left camera's optical frame lands in its image (pixel centres at integer
// coordinates); false when it is not in front of the camera (z <= 0).
bool projectToImage(const CameraConfig& camera, const Eigen::Vector3d& in_camera,
                    Eigen::Vector2d& pixel);

class Renderer {
 public:
  explicit Renderer(const Scene& scene);
  void render(const Eigen::Isometry3d& camera_in_world, Gaussian* pixel_noise, cv::Mat& grey,
              cv::Mat* depth, cv::Mat* textured, const std::vector<Triangle>& triangles = {}) const;

  // The true left disparity of a depth image, fx * baseline / z (0 where there is no depth).
  cv::Mat disparity(const cv::Mat& depth) const;

 private:
  struct Face {
    int axis;             // 0, 1, 2: the face lies on a plane of constant x, y or z
    double sign;          // outward normal is sign * e_axis
    double value;         // the plane's coordinate
    double lo[2], hi[2];  // extent on the other two axes (in increasing axis order)
    Texture texture;
    std::uint64_t seed;
    std::uint64_t octave_seed[3];
    double orientation_shade;
  };
  double shade(const Face& f, const Eigen::Vector3d& p, double footprint) const;
  // The triangles' coverage of each pixel (see the contract), into the per-pixel buffers.
  void rasterTriangles(const Eigen::Isometry3d& camera_in_world,
                       const std::vector<Triangle>& triangles, const std::vector<float>& zbuf,
                       std::vector<float>& cover, std::vector<float>& tri_z,
                       std::vector<int>& tri_of, std::vector<int>& tri_centre) const;

  CameraConfig camera_;
  std::vector<Face> faces_;
};

}  // namespace strata::sim
