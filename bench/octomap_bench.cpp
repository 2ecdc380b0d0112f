// map.octomap3d's store (octree_inserter_3d.h, stereo_band: endpoint) against raw OctoMap
// (OcTree::insertPointCloud, default arguments) on the same clouds with the same origins, in one
// run: per-frame time, and the agreement of the two trees (counter `agree`: the share of the
// known voxels of either tree that both know with the same state; `memory_kB`: memoryUsage()).
//
// The clouds are recorded from a ray-cast room like the simulator's paper room: 8.4 m x 8.4 m,
// 2.5 m walls, a table top at 0.72 m, a camera 0.43 m up with a 60 x 46 deg field of view cast as
// 80 x 60 rays (the paper pipeline's 640 x 480 image in 8 px squares), points farther than 6 m
// dropped (max_depth), and a 270 deg laser of 541 beams in the plane at 0.2 m; 40 poses on a loop
// 1 m inside the walls.
//   taskset -c 1 build/bin/octomap_bench
#include <benchmark/benchmark.h>
#include <octomap/OcTree.h>

#include <cmath>
#include <vector>

#include "octree_inserter_3d.h"

namespace {

struct Frame {
  octomap::point3d origin;
  octomap::Pointcloud points;
};

// Distance along the ray (o, d) to the room's walls, floor or the table top; <= 0: none.
double cast(const octomap::point3d& o, const octomap::point3d& d) {
  double best = 1e9;
  auto plane = [&](int axis, double v) {
    if (std::fabs(d(axis)) < 1e-9) return;
    const double t = (v - o(axis)) / d(axis);
    if (t <= 1e-6 || t >= best) return;
    const octomap::point3d p = o + d * static_cast<float>(t);
    if (p.x() < -0.01 || p.x() > 8.41 || p.y() < -0.01 || p.y() > 8.41 || p.z() < -0.01 ||
        p.z() > 2.51) {
      return;
    }
    if (axis == 2 && v > 0.1 && !(p.x() > 3.5 && p.x() < 5.1 && p.y() > 3.8 && p.y() < 4.6)) {
      return;  // the table top covers only its footprint
    }
    best = t;
  };
  plane(0, 0.0), plane(0, 8.4), plane(1, 0.0), plane(1, 8.4), plane(2, 0.0), plane(2, 0.72);
  return best < 1e8 ? best : -1.0;
}

struct Recording {
  std::vector<Frame> stereo, laser;
};

const Recording& recording() {
  static const Recording r = [] {
    Recording rec;
    for (int k = 0; k < 40; ++k) {
      const double s = k / 40.0 * 4.0;  // along the square loop 1 m inside the walls
      const int side = static_cast<int>(s);
      const double f = s - side;
      const double xs[] = {1 + 6.4 * f, 7.4, 7.4 - 6.4 * f, 1.0};
      const double ys[] = {1.0, 1 + 6.4 * f, 7.4, 7.4 - 6.4 * f};
      const double yaw = side * M_PI / 2;
      const double x = xs[side], y = ys[side];
      Frame cam{octomap::point3d(x, y, 0.43), {}};
      for (int v = 0; v < 60; ++v) {
        for (int u = 0; u < 80; ++u) {
          const double az = yaw + (u - 39.5) / 80.0 * (60 * M_PI / 180);
          const double el = -(v - 29.5) / 60.0 * (46 * M_PI / 180);
          const octomap::point3d d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az),
                                   std::sin(el));
          const double t = cast(cam.origin, d);
          if (t > 0 && t * std::cos(el) <= 6.0) cam.points.push_back(cam.origin + d * t);
        }
      }
      rec.stereo.push_back(cam);
      Frame scan{octomap::point3d(x, y, 0.2), {}};
      for (int i = 0; i < 541; ++i) {
        const double a = yaw - 0.75 * M_PI + i * (1.5 * M_PI / 540);
        const octomap::point3d d(std::cos(a), std::sin(a), 0.f);
        const double t = cast(scan.origin, d);
        if (t > 0) scan.points.push_back(scan.origin + d * t);
      }
      rec.laser.push_back(scan);
    }
    return rec;
  }();
  return r;
}

void insertRaw(octomap::OcTree* tree) {
  const Recording& r = recording();
  for (std::size_t k = 0; k < r.stereo.size(); ++k) {
    tree->insertPointCloud(r.laser[k].points, r.laser[k].origin);
    tree->insertPointCloud(r.stereo[k].points, r.stereo[k].origin);
  }
}

void insertStrata(octomap::OcTree* tree) {
  const Recording& r = recording();
  strata::mapping::FrameUpdate update(*tree);
  for (std::size_t k = 0; k < r.stereo.size(); ++k) {
    for (const Frame* f : {&r.laser[k], &r.stereo[k]}) {
      for (const auto& p : f->points) update.addEndpointRay(f->origin, p);
      update.apply(tree, true);
    }
  }
  strata::mapping::finishLazyUpdates(tree);  // as map.octomap3d does before it publishes
}

double agreement(const octomap::OcTree& a, const octomap::OcTree& b) {
  std::size_t known = 0, same = 0;
  for (auto it = a.begin_leafs(a.getTreeDepth()), end = a.end_leafs(); it != end; ++it) {
    ++known;
    const octomap::OcTreeNode* n = b.search(it.getKey());
    if (n != nullptr && a.isNodeOccupied(*it) == b.isNodeOccupied(n)) ++same;
  }
  for (auto it = b.begin_leafs(b.getTreeDepth()), end = b.end_leafs(); it != end; ++it) {
    if (a.search(it.getKey()) == nullptr) ++known;
  }
  return known == 0 ? 1.0 : static_cast<double>(same) / known;
}

template <void (*Insert)(octomap::OcTree*)>
void BM_Insert(benchmark::State& state) {
  const Recording& r = recording();
  std::size_t mem = 0;
  for (auto _ : state) {
    octomap::OcTree tree(0.05);
    Insert(&tree);
    mem = tree.memoryUsage();
    benchmark::DoNotOptimize(tree.size());
  }
  octomap::OcTree mine(0.05), raw(0.05);
  insertStrata(&mine);
  insertRaw(&raw);
  state.counters["agree"] = agreement(mine, raw);
  state.counters["memory_kB"] = mem / 1024.0;
  std::size_t rays = 0;
  for (const Frame& f : r.stereo) rays += f.points.size();
  state.counters["stereo_rays_per_frame"] = static_cast<double>(rays) / r.stereo.size();
  // Time per stereo frame (with its laser scan): total over frames.
  state.counters["ms_per_frame"] = benchmark::Counter(
      static_cast<double>(r.stereo.size()) * 1e-3,
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

BENCHMARK_TEMPLATE(BM_Insert, insertRaw)->Name("BM_RawInsertPointCloud")->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_Insert, insertStrata)->Name("BM_StrataFrameUpdate")->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
