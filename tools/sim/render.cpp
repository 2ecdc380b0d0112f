#include "render.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace strata::sim {
namespace {

constexpr double kNear = 0.01;      // near clipping plane, metres
constexpr double kBackground = 40;  // grey level where nothing is drawn
constexpr std::uint64_t kFloorStream = 1u << 20, kCeilingStream = kFloorStream + 1;

std::uint64_t mix64(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

// A uniform value in [0, 1) per lattice point, from a seed and the point's integer coordinates.
// i * A + j * B with large odd constants is injective on any realistic lattice, and one
// SplitMix64 finaliser round makes neighbouring points independent.
double lattice(std::uint64_t seed, std::int64_t i, std::int64_t j) {
  const std::uint64_t h = mix64(seed + static_cast<std::uint64_t>(i) * 0x9e3779b97f4a7c15ull +
                                static_cast<std::uint64_t>(j) * 0xc2b2ae3d27d4eb4full);
  return static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0);
}

// Value noise at (x, y) in texel units: the four surrounding lattice values blended with
// smoothstep weights 3t^2 - 2t^3, continuous with a continuous gradient.
double valueNoise(std::uint64_t seed, double x, double y) {
  const double fx = std::floor(x), fy = std::floor(y);
  const auto i = static_cast<std::int64_t>(fx), j = static_cast<std::int64_t>(fy);
  const double tx = x - fx, ty = y - fy;
  const double sx = tx * tx * (3.0 - 2.0 * tx), sy = ty * ty * (3.0 - 2.0 * ty);
  const double a = lattice(seed, i, j), b = lattice(seed, i + 1, j);
  const double c = lattice(seed, i, j + 1), d = lattice(seed, i + 1, j + 1);
  return (a + (b - a) * sx) + ((c + (d - c) * sx) - (a + (b - a) * sx)) * sy;
}

struct Vec2 {
  double u, v;
};

// A texture's grey level at texture coordinates (x, y), metres: the shade times the
// orientation's, plus for "noise" three octaves of value noise, each faded to its mean as its
// texel shrinks below two pixels' `footprint`.
double textureValue(const Texture& t, const std::uint64_t octave_seed[3], double x, double y,
                    double footprint, double orientation_shade) {
  double value = t.shade * orientation_shade;
  if (t.kind == Texture::Kind::kNoise) {
    static constexpr double kWeight[3] = {4.0 / 7.0, 2.0 / 7.0, 1.0 / 7.0};
    double noise = 0.0;
    double texel = t.scale;
    for (int k = 0; k < 3; ++k, texel *= 0.5) {
      // Full detail while a texel spans two pixels or more (Nyquist), none at one pixel.
      const double keep = std::clamp(texel / footprint - 1.0, 0.0, 1.0);
      double n = 0.5;
      if (keep > 0.0) {
        n = valueNoise(octave_seed[k], x / texel, y / texel);
        n = 0.5 + keep * (n - 0.5);
      }
      noise += kWeight[k] * n;
    }
    value += t.contrast * 255.0 * (noise - 0.5);
  }
  return value;
}

// Sutherland and Hodgman, "Reentrant polygon clipping", CACM 1974: against z >= kNear.
void clipNear(const std::vector<Eigen::Vector3d>& poly, std::vector<Eigen::Vector3d>& clipped) {
  clipped.clear();
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Eigen::Vector3d& p0 = poly[i];
    const Eigen::Vector3d& p1 = poly[(i + 1) % poly.size()];
    const bool in0 = p0.z() >= kNear, in1 = p1.z() >= kNear;
    if (in0) clipped.push_back(p0);
    if (in0 != in1) {
      const double t = (kNear - p0.z()) / (p1.z() - p0.z());
      clipped.push_back(p0 + t * (p1 - p0));
    }
  }
}

// Sub-samples per pixel side where a triangle's edge crosses the pixel.
constexpr int kSubSamples = 16;

}  // namespace

bool projectToImage(const CameraConfig& camera, const Eigen::Vector3d& p, Eigen::Vector2d& pixel) {
  if (!(p.z() > 0.0)) return false;
  const double fx = camera.fx();
  pixel = {camera.cx() + fx * p.x() / p.z(), camera.cy() + fx * p.y() / p.z()};
  return true;
}

Eigen::Isometry3d laserToCamera(const CameraConfig& camera) {
  const double cp = std::cos(camera.pitch), sp = std::sin(camera.pitch);
  Eigen::Matrix3d r;
  // Columns: the optical frame's x (right), y (down) and z (forward) axes in the laser frame.
  // Pitching down by p turns the forward axis towards -z: z = (cos p, 0, -sin p), y = z x x.
  r.col(0) = Eigen::Vector3d(0, -1, 0);
  r.col(1) = Eigen::Vector3d(-sp, 0, -cp);
  r.col(2) = Eigen::Vector3d(cp, 0, -sp);
  if (camera.yaw != 0.0 || camera.roll != 0.0) {
    // The general mount (the paper's robot needs none of it, and the columns above stay exact
    // for it): the body Rz(yaw) Ry(pitch) Rx(roll), whose -y, -z and x are the optical axes.
    const Eigen::Matrix3d body = (Eigen::AngleAxisd(camera.yaw, Eigen::Vector3d::UnitZ()) *
                                  Eigen::AngleAxisd(camera.pitch, Eigen::Vector3d::UnitY()) *
                                  Eigen::AngleAxisd(camera.roll, Eigen::Vector3d::UnitX()))
                                     .toRotationMatrix();
    Eigen::Matrix3d optical_in_body;
    optical_in_body.col(0) = Eigen::Vector3d(0, -1, 0);
    optical_in_body.col(1) = Eigen::Vector3d(0, 0, -1);
    optical_in_body.col(2) = Eigen::Vector3d(1, 0, 0);
    r = body * optical_in_body;
  }
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = r;
  t.translation() =
      Eigen::Vector3d(camera.ahead_of_laser, camera.left_of_laser, camera.above_laser);
  return t;
}

Eigen::Isometry3d cameraPose(const Scene& scene, const Pose2d& robot, bool right) {
  Eigen::Isometry3d laser = Eigen::Isometry3d::Identity();
  laser.linear() = Eigen::AngleAxisd(robot.theta, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  laser.translation() = Eigen::Vector3d(robot.x, robot.y, scene.laser.height);
  Eigen::Isometry3d cam = laser * laserToCamera(scene.camera);
  if (right) cam = cam * Eigen::Translation3d(scene.camera.baseline, 0, 0);
  return cam;
}

Renderer::Renderer(const Scene& scene) : camera_(scene.camera) {
  auto add = [&](int axis, double sign, double value, const double lo[2], const double hi[2],
                 const Texture& tex, std::uint64_t seed) {
    Face f;
    f.axis = axis;
    f.sign = sign;
    f.value = value;
    f.lo[0] = lo[0];
    f.lo[1] = lo[1];
    f.hi[0] = hi[0];
    f.hi[1] = hi[1];
    f.texture = tex;
    f.seed = seed;
    for (int k = 0; k < 3; ++k) f.octave_seed[k] = mixSeed(seed, k);
    f.orientation_shade = axis == 2 ? (sign > 0 ? 1.0 : 0.7) : (axis == 0 ? 0.9 : 0.8);
    faces_.push_back(f);
  };
  for (std::size_t b = 0; b < scene.boxes.size(); ++b) {
    const Box& box = scene.boxes[b];
    for (int axis = 0; axis < 3; ++axis) {
      const int a0 = axis == 0 ? 1 : 0, a1 = axis == 2 ? 1 : 2;
      const double lo[2] = {box.min[a0], box.min[a1]}, hi[2] = {box.max[a0], box.max[a1]};
      for (int side = 0; side < 2; ++side) {
        const std::uint64_t seed = mixSeed(scene.seed, b * 6 + axis * 2 + side);
        add(axis, side ? 1.0 : -1.0, side ? box.max[axis] : box.min[axis], lo, hi, box.texture,
            seed);
      }
    }
  }
  const auto bounds = scene.bounds();
  const double lo[2] = {bounds[0], bounds[1]}, hi[2] = {bounds[2], bounds[3]};
  add(2, 1.0, 0.0, lo, hi, scene.floor.texture, mixSeed(scene.seed, kFloorStream));
  if (scene.ceiling.present) {
    add(2, -1.0, scene.ceiling.height, lo, hi, scene.ceiling.texture,
        mixSeed(scene.seed, kCeilingStream));
  }
}

double Renderer::shade(const Face& f, const Eigen::Vector3d& p, double footprint) const {
  const int a0 = f.axis == 0 ? 1 : 0, a1 = f.axis == 2 ? 1 : 2;
  return textureValue(f.texture, f.octave_seed, p[a0], p[a1], footprint, f.orientation_shade);
}

void Renderer::rasterTriangles(const Eigen::Isometry3d& camera_in_world,
                               const std::vector<Triangle>& triangles,
                               const std::vector<float>& zbuf, std::vector<float>& cover,
                               std::vector<float>& tri_z, std::vector<int>& tri_of,
                               std::vector<int>& tri_centre) const {
  const int w = camera_.width, h = camera_.height;
  const double fx = camera_.fx(), cx = camera_.cx(), cy = camera_.cy();
  const Eigen::Matrix3d r_cw = camera_in_world.linear().transpose();
  const Eigen::Vector3d c = camera_in_world.translation();
  std::vector<Eigen::Vector3d> poly(3), clipped;
  std::vector<Vec2> screen;
  for (std::size_t ti = 0; ti < triangles.size(); ++ti) {
    const Triangle& t = triangles[ti];
    poly[0] = r_cw * (t.a - c);
    poly[1] = r_cw * (t.b - c);
    poly[2] = r_cw * (t.c - c);
    Eigen::Vector3d n = (poly[1] - poly[0]).cross(poly[2] - poly[0]);
    if (!(n.norm() > 1e-15)) continue;  // degenerate
    n.normalize();
    const double d = n.dot(poly[0]);
    if (std::abs(d) < 1e-12) continue;  // its plane passes through the camera: seen edge-on
    clipNear(poly, clipped);
    if (clipped.size() < 3) continue;
    screen.clear();
    double umin = 1e300, umax = -1e300, vmin = 1e300, vmax = -1e300;
    for (const auto& p : clipped) {
      const Vec2 sp{cx + fx * p.x() / p.z(), cy + fx * p.y() / p.z()};
      umin = std::min(umin, sp.u);
      umax = std::max(umax, sp.u);
      vmin = std::min(vmin, sp.v);
      vmax = std::max(vmax, sp.v);
      screen.push_back(sp);
    }
    double area = 0.0;
    for (std::size_t i = 0; i < screen.size(); ++i) {
      const Vec2& a = screen[i];
      const Vec2& b = screen[(i + 1) % screen.size()];
      area += a.u * b.v - a.v * b.u;
    }
    if (!(std::abs(area) > 1e-12)) continue;
    // Edge functions e(u, v) = gu * u + gv * v + g0, scaled to the signed distance in pixels,
    // positive inside: the polygon is convex, inside is the side its winding turns to.
    struct Edge {
      double gu, gv, g0, half;  // half: how much e varies from a pixel's centre to its corners
    };
    std::vector<Edge> edges;
    const double sign = area > 0 ? 1.0 : -1.0;
    for (std::size_t i = 0; i < screen.size(); ++i) {
      const Vec2& a = screen[i];
      const Vec2& b = screen[(i + 1) % screen.size()];
      const double len = std::hypot(b.u - a.u, b.v - a.v);
      if (!(len > 1e-12)) continue;
      const double gu = -sign * (b.v - a.v) / len, gv = sign * (b.u - a.u) / len;
      edges.push_back({gu, gv, -(gu * a.u + gv * a.v), 0.5 * (std::abs(gu) + std::abs(gv))});
    }
    const int col0 = std::max(0, static_cast<int>(std::ceil(umin - 0.5)));
    const int col1 = std::min(w - 1, static_cast<int>(std::floor(umax + 0.5)));
    const int row0 = std::max(0, static_cast<int>(std::ceil(vmin - 0.5)));
    const int row1 = std::min(h - 1, static_cast<int>(std::floor(vmax + 0.5)));
    auto depthAt = [&](double u, double v) {
      return d / (n.x() * ((u - cx) / fx) + n.y() * ((v - cy) / fx) + n.z());
    };
    for (int v = row0; v <= row1; ++v) {
      for (int u = col0; u <= col1; ++u) {
        bool outside = false, partial = false, centre_in = true;
        for (const Edge& e : edges) {
          const double ec = e.gu * u + e.gv * v + e.g0;
          if (ec + e.half < 0.0) {
            outside = true;
            break;
          }
          if (ec - e.half < 0.0) partial = true;
          if (ec < -1e-9) centre_in = false;
        }
        if (outside) continue;
        const std::size_t idx = static_cast<std::size_t>(v) * w + u;
        const double box_z = zbuf[idx];
        const double z0 = depthAt(u, v);
        float coverage;
        if (!partial) {
          coverage = z0 > 0.0 && z0 < box_z ? 1.f : 0.f;
        } else {
          int count = 0;
          for (int j = 0; j < kSubSamples; ++j) {
            const double vs = v - 0.5 + (j + 0.5) / kSubSamples;
            for (int i = 0; i < kSubSamples; ++i) {
              const double us = u - 0.5 + (i + 0.5) / kSubSamples;
              bool in = true;
              for (const Edge& e : edges) {
                if (e.gu * us + e.gv * vs + e.g0 < 0.0) {
                  in = false;
                  break;
                }
              }
              if (!in) continue;
              const double zs = depthAt(us, vs);
              count += zs > 0.0 && zs < box_z;
            }
          }
          coverage = static_cast<float>(count) / (kSubSamples * kSubSamples);
        }
        centre_in = centre_in && z0 > 0.0 && z0 < box_z;
        if (coverage > cover[idx]) {
          cover[idx] = coverage;
          tri_of[idx] = static_cast<int>(ti);
        }
        if (centre_in && z0 < tri_z[idx]) {
          tri_z[idx] = static_cast<float>(z0);
          tri_centre[idx] = static_cast<int>(ti);
        }
      }
    }
  }
}

void Renderer::render(const Eigen::Isometry3d& camera_in_world, Gaussian* pixel_noise,
                      cv::Mat& grey, cv::Mat* depth, cv::Mat* textured,
                      const std::vector<Triangle>& triangles) const {
  const int w = camera_.width, h = camera_.height;
  const double fx = camera_.fx(), cx = camera_.cx(), cy = camera_.cy();
  const Eigen::Matrix3d r_wc = camera_in_world.linear();
  const Eigen::Matrix3d r_cw = r_wc.transpose();
  const Eigen::Vector3d c = camera_in_world.translation();

  std::vector<float> zbuf(static_cast<std::size_t>(w) * h, std::numeric_limits<float>::infinity());
  std::vector<int> face_of(zbuf.size(), -1);
  std::vector<double> plane_d(faces_.size(), 0.0);
  std::vector<Eigen::Vector3d> plane_n(faces_.size());

  std::vector<Eigen::Vector3d> poly, clipped;
  std::vector<Vec2> screen;
  for (std::size_t fi = 0; fi < faces_.size(); ++fi) {
    const Face& f = faces_[fi];
    // Back-face culling: only the side the outward normal points to can see the face.
    if (f.sign * (c[f.axis] - f.value) <= 0.0) continue;
    const int a0 = f.axis == 0 ? 1 : 0, a1 = f.axis == 2 ? 1 : 2;
    poly.clear();
    const double corners[4][2] = {
        {f.lo[0], f.lo[1]}, {f.hi[0], f.lo[1]}, {f.hi[0], f.hi[1]}, {f.lo[0], f.hi[1]}};
    for (const auto& q : corners) {
      Eigen::Vector3d pw;
      pw[f.axis] = f.value;
      pw[a0] = q[0];
      pw[a1] = q[1];
      poly.push_back(r_cw * (pw - c));
    }
    clipNear(poly, clipped);
    if (clipped.size() < 3) continue;
    screen.clear();
    double vmin = 1e300, vmax = -1e300;
    for (const auto& p : clipped) {
      const Vec2 s{cx + fx * p.x() / p.z(), cy + fx * p.y() / p.z()};
      vmin = std::min(vmin, s.v);
      vmax = std::max(vmax, s.v);
      screen.push_back(s);
    }
    const int row0 = std::max(0, static_cast<int>(std::ceil(vmin - 1e-6)));
    const int row1 = std::min(h - 1, static_cast<int>(std::floor(vmax + 1e-6)));
    if (row0 > row1) continue;
    Eigen::Vector3d n = Eigen::Vector3d::Zero();
    n[f.axis] = f.sign;
    const Eigen::Vector3d nc = r_cw * n;
    const double dc = nc.dot(poly[0]);
    plane_n[fi] = nc;
    plane_d[fi] = dc;
    // Scanline fill of the convex polygon: on each row, the span between its edge crossings.
    for (int v = row0; v <= row1; ++v) {
      double ul = 1e300, ur = -1e300;
      for (std::size_t i = 0; i < screen.size(); ++i) {
        const Vec2& p0 = screen[i];
        const Vec2& p1 = screen[(i + 1) % screen.size()];
        const double lo = std::min(p0.v, p1.v), hi = std::max(p0.v, p1.v);
        if (v < lo - 1e-9 || v > hi + 1e-9) continue;
        if (hi - lo < 1e-12) {
          ul = std::min({ul, p0.u, p1.u});
          ur = std::max({ur, p0.u, p1.u});
          continue;
        }
        const double t = std::clamp((v - p0.v) / (p1.v - p0.v), 0.0, 1.0);
        const double u = p0.u + t * (p1.u - p0.u);
        ul = std::min(ul, u);
        ur = std::max(ur, u);
      }
      const int col0 = std::max(0, static_cast<int>(std::ceil(ul - 1e-6)));
      const int col1 = std::min(w - 1, static_cast<int>(std::floor(ur + 1e-6)));
      const double ry = (v - cy) / fx;
      const double nry = nc.y() * ry + nc.z();
      float* zrow = &zbuf[static_cast<std::size_t>(v) * w];
      int* frow = &face_of[static_cast<std::size_t>(v) * w];
      for (int u = col0; u <= col1; ++u) {
        const double denom = nc.x() * ((u - cx) / fx) + nry;
        const double z = dc / denom;
        if (!(z > 0.0) || !(z < zrow[u])) continue;
        zrow[u] = static_cast<float>(z);
        frow[u] = static_cast<int>(fi);
      }
    }
  }

  // The triangles, over the faces: what each pixel's value blends (see the contract).
  const bool any_triangle = !triangles.empty();
  std::vector<float> cover, tri_z;
  std::vector<int> tri_of, tri_centre;
  struct TriangleShading {
    Eigen::Vector3d n;  // plane n . X = d in the camera frame
    double d = 0.0;
    std::uint64_t octave_seed[3];
  };
  std::vector<TriangleShading> tri_shading(triangles.size());
  if (any_triangle) {
    cover.assign(zbuf.size(), 0.f);
    tri_z.assign(zbuf.size(), std::numeric_limits<float>::infinity());
    tri_of.assign(zbuf.size(), -1);
    tri_centre.assign(zbuf.size(), -1);
    rasterTriangles(camera_in_world, triangles, zbuf, cover, tri_z, tri_of, tri_centre);
    for (std::size_t ti = 0; ti < triangles.size(); ++ti) {
      const Triangle& t = triangles[ti];
      const Eigen::Vector3d a = r_cw * (t.a - c);
      Eigen::Vector3d n = (r_cw * (t.b - c) - a).cross(r_cw * (t.c - c) - a);
      if (n.norm() > 1e-15) n.normalize();
      tri_shading[ti].n = n;
      tri_shading[ti].d = n.dot(a);
      for (int k = 0; k < 3; ++k) tri_shading[ti].octave_seed[k] = mixSeed(t.seed, k);
    }
  }
  // A triangle's grey level at pixel (u, v), from the point of its plane under the centre.
  auto triangleValue = [&](int ti, int u, int v) {
    const Triangle& t = triangles[static_cast<std::size_t>(ti)];
    const TriangleShading& ts = tri_shading[static_cast<std::size_t>(ti)];
    const Eigen::Vector3d ray((u - cx) / fx, (v - cy) / fx, 1.0);
    const double z = ts.d / ts.n.dot(ray);
    // A centre whose ray misses the plane (an edge pixel at a grazing view): the centroid.
    const Eigen::Vector3d pw =
        z > 0.0 ? Eigen::Vector3d(c + r_wc * (z * ray)) : Eigen::Vector3d((t.a + t.b + t.c) / 3.0);
    const Eigen::Vector3d next_ray(ray.x() + 1.0 / fx, ray.y(), 1.0);
    const double next_z = ts.d / ts.n.dot(next_ray);
    const double footprint =
        z > 0.0 && next_z > 0.0 ? (next_z * next_ray - z * ray).norm() : (pw - c).norm() / fx;
    const Eigen::Vector3d q = pw - t.origin;
    return textureValue(t.texture, ts.octave_seed, q.dot(t.s_axis), q.dot(t.t_axis), footprint,
                        1.0);
  };

  grey.create(h, w, CV_8UC1);
  if (depth != nullptr) depth->create(h, w, CV_32FC1);
  if (textured != nullptr) textured->create(h, w, CV_8UC1);
  for (int v = 0; v < h; ++v) {
    std::uint8_t* g = grey.ptr<std::uint8_t>(v);
    for (int u = 0; u < w; ++u) {
      const std::size_t idx = static_cast<std::size_t>(v) * w + u;
      const int fi = face_of[idx];
      double value = kBackground;
      if (fi >= 0) {
        const Face& f = faces_[static_cast<std::size_t>(fi)];
        const double z = zbuf[idx];
        const Eigen::Vector3d ray((u - cx) / fx, (v - cy) / fx, 1.0);
        const Eigen::Vector3d pw = c + r_wc * (z * ray);
        // Metres per pixel on the surface along the image rows: the distance between the
        // points under this pixel and the next one to the right, on the face's plane. Rows
        // are what stereo matches along; vertical detail aliases alike in both images.
        const Eigen::Vector3d next_ray(ray.x() + 1.0 / fx, ray.y(), 1.0);
        const double next_z = plane_d[fi] / plane_n[fi].dot(next_ray);
        const double footprint =
            next_z > 0.0 ? (next_z * next_ray - z * ray).norm() : z * ray.norm() / fx;
        value = shade(f, pw, footprint);
      }
      if (any_triangle && cover[idx] > 0.f) {
        const double k = cover[idx];
        value = k * triangleValue(tri_of[idx], u, v) + (1.0 - k) * value;
      }
      if (pixel_noise != nullptr && camera_.noise_sigma > 0.0) {
        value += camera_.noise_sigma * (*pixel_noise)();
      }
      // Round half up; the clamp first keeps the cast in range.
      g[u] = static_cast<std::uint8_t>(std::clamp(value, 0.0, 255.0) + 0.5);
    }
    if (depth != nullptr) {
      float* d = depth->ptr<float>(v);
      std::copy_n(&zbuf[static_cast<std::size_t>(v) * w], w, d);
      if (any_triangle) {
        for (int u = 0; u < w; ++u) {
          const std::size_t idx = static_cast<std::size_t>(v) * w + u;
          if (tri_centre[idx] >= 0) d[u] = tri_z[idx];
        }
      }
    }
    if (textured != nullptr) {
      std::uint8_t* m = textured->ptr<std::uint8_t>(v);
      for (int u = 0; u < w; ++u) {
        const int fi = face_of[static_cast<std::size_t>(v) * w + u];
        m[u] = fi >= 0 && faces_[static_cast<std::size_t>(fi)].texture.kind == Texture::Kind::kNoise
                   ? 255
                   : 0;
        if (any_triangle) {
          const int ti = tri_centre[static_cast<std::size_t>(v) * w + u];
          if (ti >= 0) {
            m[u] = triangles[static_cast<std::size_t>(ti)].texture.kind == Texture::Kind::kNoise
                       ? 255
                       : 0;
          }
        }
      }
    }
  }
}

cv::Mat Renderer::disparity(const cv::Mat& depth) const {
  cv::Mat out(depth.size(), CV_32FC1);
  const double fb = camera_.fx() * camera_.baseline;
  for (int v = 0; v < depth.rows; ++v) {
    const float* z = depth.ptr<float>(v);
    float* d = out.ptr<float>(v);
    for (int u = 0; u < depth.cols; ++u) {
      d[u] = std::isfinite(z[u]) && z[u] > 0.f ? static_cast<float>(fb / z[u]) : 0.f;
    }
  }
  return out;
}

}  // namespace strata::sim
