// Stereo depth into a LogOddsGrid2D: sections 3.2 and 3.3 of Lin, Chang, Dopfer and Wang,
// "Mapping and Localization in 3D Environments Using a 2D Laser Scanner and a Stereo Camera",
// JISE 28 (2012). Plain functions, so that map.stereo_grid2d and the unit tests share them.
//
// The sensor model (steps 1-3: points, eq. (8), the per-beam filter) is stereo_model.h's; this
// is the 2D store's step:
//
//   4. insertStereoPoints(): one update round per frame (a cell takes at most one update per
//      frame). For every kept point at planar range r along its planar ray with planar sigma
//      s, the cells the ray crosses within [r - k s, r + k s] (k = bound_sigmas; from the return
//      to k laser_range_sigma behind it for laser-explained points) take the occupied update of eq. (2),
//      l_occ, and only those (paper: "update only the cells within 2 sigma' of the point"). Option clear_free
//      (default off; the paper does not clear with stereo) also gives l_free to the cells from
//      the camera's projected origin up to the nearest band start of the point's camera column
//      (stereo_model.h, step 3 (d)),
//      after every hit of the frame, so hits win. Not up to the point's own band: in 2.5D a ray
//      passing under an overhang proves nothing about the column, and a ray to the far part of
//      a table top's underside passes, in projection, over the table's near part. Only in front
//      of the nearest thing the whole image column saw is the column known empty.
//      free_min_range (default 0): no free updates closer than this to the camera. Close to
//      the camera its vertical field of view does not reach up to a table top (level camera
//      0.43 m up, +-23.4 deg: a 0.75 m top only from 0.74 m, the 1.2 m band top from 1.78 m),
//      so a column there is not seen whole and clearing it can erase a table the robot passes
//      beside. Off by default: a larger value also keeps the false band hits that close views
//      would have cleared (README, Table 1).
#pragma once

#include <vector>

#include "log_odds_grid_2d.h"
#include "stereo_model.h"
#include "strata/geometry.h"

namespace strata::mapping {

struct StereoInsertStats {
  std::size_t points = 0;
  std::size_t occupied_cells = 0;  // cells updated with l_occ
  std::size_t free_cells = 0;      // cells updated with l_free (clear_free only)
};

// Step 4: the points (laser frame) inserted with the laser at `laser_in_map`. free_min_range
// (clear_free only): the free updates of each ray start this far (planar metres) from the
// camera's projected origin.
StereoInsertStats insertStereoPoints(const std::vector<StereoPoint>& points,
                                     const Pose2d& laser_in_map, double bound_sigmas,
                                     bool clear_free, LogOddsGrid2D* grid,
                                     double free_min_range = 0.0);

}  // namespace strata::mapping
