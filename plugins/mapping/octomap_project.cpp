#include "octomap_project.h"

#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "strata/error.h"
#include "strata_mapping_schemas.h"

namespace strata::mapping {

std::shared_ptr<msg::OccupancyGrid2D> projectOctree(const octomap::OcTree& tree,
                                                    const ProjectOptions& o) {
  auto grid = std::make_shared<msg::OccupancyGrid2D>();
  const double res = tree.getResolution();
  grid->resolution = res;
  if (tree.size() == 0) return grid;
  double x0, y0, z0, x1, y1, z1;
  tree.getMetricMin(x0, y0, z0);
  tree.getMetricMax(x1, y1, z1);
  const octomap::key_type kx0 = tree.coordToKey(x0 + 0.5 * res);
  const octomap::key_type ky0 = tree.coordToKey(y0 + 0.5 * res);
  const octomap::key_type kx1 = tree.coordToKey(x1 - 0.5 * res);
  const octomap::key_type ky1 = tree.coordToKey(y1 - 0.5 * res);
  const std::uint32_t w = static_cast<std::uint32_t>(kx1 - kx0 + 1);
  const std::uint32_t h = static_cast<std::uint32_t>(ky1 - ky0 + 1);
  grid->width = w;
  grid->height = h;
  grid->origin = {tree.keyToCoord(kx0) - 0.5 * res, tree.keyToCoord(ky0) - 0.5 * res, 0.0};
  // The band's voxel levels: keys whose centres lie in [z_min, z_max].
  int kz_lo = tree.coordToKey(o.z_min) - 1, kz_hi = tree.coordToKey(o.z_max) + 1;
  while (kz_lo <= kz_hi && tree.keyToCoord(static_cast<octomap::key_type>(kz_lo)) < o.z_min) ++kz_lo;
  while (kz_hi >= kz_lo && tree.keyToCoord(static_cast<octomap::key_type>(kz_hi)) > o.z_max) --kz_hi;
  const int levels = kz_hi - kz_lo + 1;
  const std::size_t cells = static_cast<std::size_t>(w) * h;
  std::vector<float> occupied(cells, -1.f), free_max(cells, -1.f);
  std::vector<int> free_count(cells, 0);
  std::vector<std::uint64_t> free_levels(cells, 0);  // bit i: band level i seen free (64 at most)
  if (levels > 0) {
    const octomap::point3d lo(static_cast<float>(x0), static_cast<float>(y0),
                              static_cast<float>(o.z_min));
    const octomap::point3d hi(static_cast<float>(x1), static_cast<float>(y1),
                              static_cast<float>(o.z_max));
    for (auto it = tree.begin_leafs_bbx(lo, hi), end = tree.end_leafs_bbx(); it != end; ++it) {
      const bool occ = tree.isNodeOccupied(*it);
      const float p = static_cast<float>(it->getOccupancy());
      // A pruned leaf stands for 2^(16 - depth) voxels along each axis from its first key.
      const int span = 1 << (tree.getTreeDepth() - it.getDepth());
      const octomap::OcTreeKey k = it.getIndexKey();
      for (int dz = 0; dz < span; ++dz) {
        const int kz = k[2] + dz;
        if (kz < kz_lo || kz > kz_hi) continue;
        for (int dy = 0; dy < span; ++dy) {
          const int ky = k[1] + dy - ky0;
          if (ky < 0 || ky >= static_cast<int>(h)) continue;
          for (int dx = 0; dx < span; ++dx) {
            const int kx = k[0] + dx - kx0;
            if (kx < 0 || kx >= static_cast<int>(w)) continue;
            const std::size_t c = static_cast<std::size_t>(ky) * w + static_cast<std::size_t>(kx);
            if (occ) {
              occupied[c] = std::max(occupied[c], p);
            } else {
              ++free_count[c];
              free_max[c] = std::max(free_max[c], p);
              if (kz - kz_lo < 64) free_levels[c] |= std::uint64_t{1} << (kz - kz_lo);
            }
          }
        }
      }
    }
  }
  grid->probability.assign(cells, msg::OccupancyGrid2D::kUnknown);
  const int needed = static_cast<int>(std::ceil(o.min_free_fraction * levels - 1e-9));
  for (std::size_t c = 0; c < cells; ++c) {
    if (occupied[c] >= 0.f) {
      grid->probability[c] = occupied[c];
    } else if (levels > 0 && free_count[c] >= std::max(needed, 1)) {
      // Unseen levels between seen-free ones: the rays went below and above something thin that
      // no ray hit or crossed (a table top seen edge-on); the column is not known free.
      const std::uint64_t b = free_levels[c];
      const int lo = __builtin_ctzll(b), hi = 63 - __builtin_clzll(b);
      const int holes = (hi - lo + 1) - __builtin_popcountll(b);
      if (holes <= o.max_holes) grid->probability[c] = free_max[c];
    }
  }
  return grid;
}

// Called with the schema-valid params, every default filled (StageSpec::check_params).
StageSpec::ParamProblems checkProjectParams(const nlohmann::json& params) {
  StageSpec::ParamProblems problems;
  const double lo = params.at("z_min").get<double>(), hi = params.at("z_max").get<double>();
  if (!(lo < hi)) {
    problems.push_back({"z_max", "must be above z_min (" + std::to_string(lo) +
                                     "): the band would hold no voxel"});
  }
  return problems;
}

StageSpec OctomapProject::spec() {
  StageSpec s;
  s.type = "map.octomap_project";
  s.summary = "OcTree to a 2D occupancy grid over a height band (free only where seen free)";
  s.inputs = {portSpec(kOctree, true, "the 3D map")};
  s.outputs = {portSpec(kMap, "occupied / free / unknown per column of the band, one per tree")};
  s.params_schema = strata_schemas::map_octomap_project;
  s.check_params = &checkProjectParams;
  return s;
}

void OctomapProject::configure(StageContext& ctx) {
  ctx_ = &ctx;
  in_ = ctx.input(kOctree);
  out_ = ctx.output(kMap);
  const Params& p = ctx.params();
  options_.z_min = p.get<double>("z_min");
  options_.z_max = p.get<double>("z_max");
  options_.min_free_fraction = p.get<double>("min_free_fraction");
  options_.max_holes = p.get<int>("max_holes");
  if (!(options_.z_min < options_.z_max)) {
    throw InputError("param 'z_min' (" + std::to_string(options_.z_min) +
                     ") must be below 'z_max' (" + std::to_string(options_.z_max) + ")");
  }
  occupied_ = &ctx.counter("columns_occupied");
  free_ = &ctx.counter("columns_free");
  unknown_ = &ctx.counter("columns_unknown");
  trees_ = &ctx.counter("trees");
}

void OctomapProject::process(const Input& input) {
  const Ptr<msg::OcTree> m = input.get(in_);
  if (!m || !m->tree) return;
  std::shared_ptr<msg::OccupancyGrid2D> grid = projectOctree(*m->tree, options_);
  grid->header = m->header;
  std::int64_t occ = 0, fr = 0, unk = 0;
  for (float p : grid->probability) {
    if (p < 0.f) {
      ++unk;
    } else if (p > 0.5f) {
      ++occ;
    } else {
      ++fr;
    }
  }
  occupied_->add(occ);
  free_->add(fr);
  unknown_->add(unk);
  trees_->add();
  out_.emit(std::move(grid));
}

}  // namespace strata::mapping
