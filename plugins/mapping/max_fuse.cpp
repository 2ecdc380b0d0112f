#include "max_fuse.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "strata_mapping_schemas.h"

namespace strata::mapping {
namespace {

void checkGrid(const msg::OccupancyGrid2D& g, const char* name) {
  if (!(g.resolution > 0.0) || !std::isfinite(g.resolution)) {
    throw InputError(std::string("map.max_fuse: input '") + name + "' has resolution " +
                     std::to_string(g.resolution));
  }
  if (g.probability.size() != static_cast<std::size_t>(g.width) * g.height) {
    throw InputError(std::string("map.max_fuse: input '") + name +
                     "' holds a cell count other than width * height");
  }
  if (g.origin.theta != 0.0) {
    throw InputError(std::string("map.max_fuse: input '") + name +
                     "' has a rotated origin; only axis-aligned grids are fused");
  }
}

// The value of g at the world point (x, y): kUnknown outside.
float sample(const msg::OccupancyGrid2D& g, double x, double y) {
  const double col = std::floor((x - g.origin.x) / g.resolution);
  const double row = std::floor((y - g.origin.y) / g.resolution);
  if (col < 0 || row < 0 || col >= g.width || row >= g.height)
    return msg::OccupancyGrid2D::kUnknown;
  return g.at(static_cast<std::uint32_t>(col), static_cast<std::uint32_t>(row));
}

}  // namespace

std::shared_ptr<msg::OccupancyGrid2D> fuseMax(const msg::OccupancyGrid2D& a,
                                              const msg::OccupancyGrid2D& b) {
  checkGrid(a, "a");
  checkGrid(b, "b");
  const double res = a.resolution;
  auto out = std::make_shared<msg::OccupancyGrid2D>();
  out->resolution = res;
  const bool a_empty = a.width == 0 || a.height == 0;
  const bool b_empty = b.width == 0 || b.height == 0;
  if (a_empty && b_empty) {
    out->origin = a.origin;
    return out;
  }
  // Union of the extents, in a's cell indices (relative to a.origin); b's corners are snapped
  // outwards to a's lattice. A small tolerance keeps an aligned b from gaining a spurious
  // column through rounding.
  constexpr double kEps = 1e-6;
  long lo_x = 0, lo_y = 0, hi_x = 0, hi_y = 0;  // [lo, hi)
  bool any = false;
  auto add = [&](long x0, long y0, long x1, long y1) {
    if (!any) {
      lo_x = x0, lo_y = y0, hi_x = x1, hi_y = y1;
      any = true;
      return;
    }
    lo_x = std::min(lo_x, x0), lo_y = std::min(lo_y, y0);
    hi_x = std::max(hi_x, x1), hi_y = std::max(hi_y, y1);
  };
  if (!a_empty) add(0, 0, a.width, a.height);
  if (!b_empty) {
    const double bx0 = (b.origin.x - a.origin.x) / res, by0 = (b.origin.y - a.origin.y) / res;
    const double bx1 = bx0 + b.width * b.resolution / res;
    const double by1 = by0 + b.height * b.resolution / res;
    add(static_cast<long>(std::floor(bx0 + kEps)), static_cast<long>(std::floor(by0 + kEps)),
        static_cast<long>(std::ceil(bx1 - kEps)), static_cast<long>(std::ceil(by1 - kEps)));
  }
  out->origin = {a.origin.x + lo_x * res, a.origin.y + lo_y * res, 0.0};
  out->width = static_cast<std::uint32_t>(hi_x - lo_x);
  out->height = static_cast<std::uint32_t>(hi_y - lo_y);
  out->probability.assign(static_cast<std::size_t>(out->width) * out->height,
                          msg::OccupancyGrid2D::kUnknown);
  for (std::uint32_t row = 0; row < out->height; ++row) {
    const double y = out->origin.y + (row + 0.5) * res;
    for (std::uint32_t col = 0; col < out->width; ++col) {
      const double x = out->origin.x + (col + 0.5) * res;
      const float pa = sample(a, x, y), pb = sample(b, x, y);
      // kUnknown is negative, so max() is also "the known one" and "unknown if both are".
      out->probability[static_cast<std::size_t>(row) * out->width + col] = std::max(pa, pb);
    }
  }
  return out;
}

StageSpec MaxFuse::spec() {
  StageSpec s;
  s.type = "map.max_fuse";
  s.summary = "2.5D map: cell-wise maximum occupancy of two grids over the union of their extents";
  s.inputs = {
      portSpec(kA, true, "first map (its lattice is the output's)"),
      portSpec(kB, true, "second map"),
  };
  s.outputs = {
      portSpec(kMap,
               "max(P_a, P_b) per cell; unknown only where both are; on every input once both "
               "arrived"),
  };
  s.params_schema = strata_schemas::map_max_fuse;
  return s;
}

void MaxFuse::configure(StageContext& ctx) {
  ctx_ = &ctx;
  a_in_ = ctx.input(kA);
  b_in_ = ctx.input(kB);
  map_out_ = ctx.output(kMap);
  ctx.counter("maps_fused");
}

void MaxFuse::process(const Input& input) {
  if (Ptr<msg::OccupancyGrid2D> a = input.get(a_in_)) {
    a_ = std::move(a);
  } else if (Ptr<msg::OccupancyGrid2D> b = input.get(b_in_)) {
    b_ = std::move(b);
  }
  if (!a_ || !b_) return;
  std::shared_ptr<msg::OccupancyGrid2D> fused = fuseMax(*a_, *b_);
  fused->header.stamp = std::max(a_->header.stamp, b_->header.stamp);
  fused->header.frame_id = a_->header.frame_id;
  map_out_.emit(std::move(fused));
  ctx_->counter("maps_fused").add();
  emitted_ = true;
}

void MaxFuse::finish() {
  if (ctx_ == nullptr || emitted_) return;
  if (!a_ && !b_) {
    ctx_->log().warn("neither input map arrived: nothing fused");
    return;
  }
  const Ptr<msg::OccupancyGrid2D>& only = a_ ? a_ : b_;
  ctx_->log().warn("only input '{}' arrived: it is emitted as the fused map", a_ ? "a" : "b");
  map_out_.emit(std::make_shared<msg::OccupancyGrid2D>(*only));
}

}  // namespace strata::mapping
