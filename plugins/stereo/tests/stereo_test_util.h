// Synthetic inputs for the stereo tests: the paper's rig (section 4.1) and textured pairs with a
// known disparity.
#pragma once

#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include "strata/messages.h"

namespace strata::stereo::testing {

// Calibration as docs/formats.md's example: camera optical frame in the laser frame with the
// camera 23 cm above the laser, laser 20 cm above the floor; fx for a 60 degree field of view.
inline msg::StereoCalibration paperCalibration(std::uint32_t width, std::uint32_t height) {
  msg::StereoCalibration c;
  c.left.width = width;
  c.left.height = height;
  c.left.fx = c.left.fy = (width / 2.0) / std::tan(30.0 * M_PI / 180.0);
  c.left.cx = (width - 1) / 2.0;
  c.left.cy = (height - 1) / 2.0;
  c.baseline = 0.12;
  Eigen::Matrix3d r;
  r << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  c.laser_to_camera.linear() = r;
  c.laser_to_camera.translation() = Eigen::Vector3d(0, 0, 0.23);
  c.laser_height = 0.2;
  return c;
}

inline msg::Image monoImage(std::uint32_t w, std::uint32_t h) {
  msg::Image img;
  img.width = w;
  img.height = h;
  img.encoding = "mono8";
  img.step = w;
  img.data.assign(static_cast<std::size_t>(w) * h, 0);
  return img;
}

// A random texture (each 2 x 2 block one uniform grey level, so there is texture at every block
// size the matchers use) shifted by `disparity` pixels: left(u) = texture(u),
// right(u) = texture(u + disparity), so a left pixel u is found at u - disparity on the right.
inline std::shared_ptr<msg::StereoFrame> texturedPair(std::uint32_t w, std::uint32_t h,
                                                      int disparity, unsigned seed = 1) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> grey(0, 255);
  const std::uint32_t tw = w + static_cast<std::uint32_t>(disparity) + 2;
  std::vector<std::uint8_t> tex(static_cast<std::size_t>(tw) * h);
  for (std::uint32_t v = 0; v < h; v += 2) {
    for (std::uint32_t u = 0; u < tw; u += 2) {
      const auto g = static_cast<std::uint8_t>(grey(rng));
      for (std::uint32_t dv = 0; dv < 2 && v + dv < h; ++dv) {
        for (std::uint32_t du = 0; du < 2 && u + du < tw; ++du) tex[(v + dv) * tw + u + du] = g;
      }
    }
  }
  auto f = std::make_shared<msg::StereoFrame>();
  f->header.stamp = 1000;
  f->header.frame_id = "camera";
  f->left = monoImage(w, h);
  f->right = monoImage(w, h);
  for (std::uint32_t v = 0; v < h; ++v) {
    for (std::uint32_t u = 0; u < w; ++u) {
      f->left.data[v * w + u] = tex[v * tw + u];
      f->right.data[v * w + u] = tex[v * tw + u + static_cast<std::uint32_t>(disparity)];
    }
  }
  f->calibration = paperCalibration(w, h);
  return f;
}

// A flat grey pair: nothing to match.
inline std::shared_ptr<msg::StereoFrame> flatPair(std::uint32_t w, std::uint32_t h) {
  auto f = std::make_shared<msg::StereoFrame>();
  f->left = monoImage(w, h);
  f->right = monoImage(w, h);
  std::fill(f->left.data.begin(), f->left.data.end(), 128);
  std::fill(f->right.data.begin(), f->right.data.end(), 128);
  f->calibration = paperCalibration(w, h);
  return f;
}

}  // namespace strata::stereo::testing
