// map.max_fuse: the 2.5D map of Lin et al. (JISE 2012), section 3.3: the laser grid and the
// stereo grid fused cell by cell, the fused cell taking the higher of the two occupancy
// probabilities, so that a table top only the camera saw stays an obstacle over the laser's
// "free" (and a wall only the laser saw stays over the camera's nothing).
//
// Rules (fuseMax())
// - The fused grid covers the union of both extents. Its lattice is a's (a's resolution, cell
//   borders at a.origin + k * resolution), so fusing with an aligned b (every Strata grid: origins
//   on multiples of the resolution) is exact and b keeps its cells.
// - Each fused cell reads each input at the fused cell's centre (the input cell containing it;
//   outside an input's extent: unknown). With b of another resolution this is nearest-neighbour
//   resampling of b onto a's lattice; we resample rather than refuse, because a coarser stereo
//   grid (cheaper, its band is wider than a cell anyway) is a legitimate ablation.
// - Both known: max(P_a, P_b). One known: that value (an unknown cell never hides an
//   observation). Both unknown: kUnknown.
// - Origins must not be rotated (theta = 0, as every Strata grid): a rotated one is an
//   InputError naming it.
//
// Stage contract
// - Inputs `a`, `b` (OccupancyGrid2D, both required). Output `map`: fuseMax(last a, last b),
//   emitted each time an input arrives once both have arrived, stamped with the later of the
//   two stamps, frame of a. At finish(): if only one input ever arrived, that map is emitted
//   as the fused one (with a warning), so a run whose stereo path produced nothing still writes
//   the laser map; if none arrived, nothing (warning).
// - Counter: maps_fused.
#pragma once

#include <memory>

#include "strata/messages.h"
#include "strata/stage.h"

namespace strata::mapping {

std::shared_ptr<msg::OccupancyGrid2D> fuseMax(const msg::OccupancyGrid2D& a,
                                              const msg::OccupancyGrid2D& b);

class MaxFuse : public Stage {
 public:
  static constexpr Port<msg::OccupancyGrid2D> kA{"a"};
  static constexpr Port<msg::OccupancyGrid2D> kB{"b"};
  static constexpr Port<msg::OccupancyGrid2D> kMap{"map"};
  static StageSpec spec();

  void configure(StageContext& ctx) override;
  void process(const Input& input) override;
  void finish() override;

 private:
  StageContext* ctx_ = nullptr;
  InputPort<msg::OccupancyGrid2D> a_in_;
  InputPort<msg::OccupancyGrid2D> b_in_;
  OutputPort<msg::OccupancyGrid2D> map_out_;
  Ptr<msg::OccupancyGrid2D> a_;
  Ptr<msg::OccupancyGrid2D> b_;
  bool emitted_ = false;
};

}  // namespace strata::mapping
