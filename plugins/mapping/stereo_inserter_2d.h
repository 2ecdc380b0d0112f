// Stereo depth into a LogOddsGrid2D: sections 3.2 and 3.3 of Lin, Chang, Dopfer and Wang,
// "Mapping and Localization in 3D Environments Using a 2D Laser Scanner and a Stereo Camera",
// JISE 28 (2012). Plain functions, so that map.stereo_grid2d and the unit tests share them.
//
// Steps, per depth frame:
//   1. projectDepth(): every finite depth pixel (u, v, Z > 0) becomes the optical-frame point
//      Z * ((u - cx) / fx, (v - cy) / fy, 1) with the image's own intrinsics (a downsampled image
//      carries scaled ones), is moved into the laser frame by calibration.laser_to_camera, and is
//      projected into the laser's xy-plane by dropping z. Which heights count (floor, above the
//      robot) is decided upstream by depth.height_filter.
//   2. Error model, eq. (8): sigma' = sigma * b * f / d^2, with sigma the disparity noise (px),
//      b the baseline, f the focal length and d the disparity (px). Since d = f b / Z, this is
//      the first-order depth error sigma_Z = |dZ/dd| sigma = sigma * Z^2 / (f b): sigma' is in
//      metres and grows with the SQUARE OF THE DEPTH. f is the full-resolution focal length of
//      the stereo pair (calibration.left.fx), because disparities were matched at that
//      resolution; downsampling the depth image does not change the disparity noise.
//      A depth error moves the point along the camera ray; in the plane it moves along the
//      projected ray by sigma' * |xy(R * ray / ray.z)|, which is sigma' for a level camera
//      looking straight ahead and slightly more towards the image sides.
//   3. filterByLaserBeams(), section 3.3: each point is given to the laser beam whose angular
//      cell [a_i - inc/2, a_i + inc/2) contains the point's bearing in the laser frame.
//      (a) A point farther from the laser than that beam's valid return, by more than
//          bound_sigmas x its planar sigma, is dropped: the laser saw free space up to the
//          return, so the point lies behind a wall (a reflection, a mismatch). Invalid and
//          max-range beams drop nothing (they measured no surface). The margin keeps points of
//          the very wall the laser hit, whose depth noise puts half of them behind it.
//      (b) Laser-explained points (not in the paper; param laser_explains, default on): a point
//          within bound_sigmas x its planar sigma of its beam's valid return is taken to be the
//          surface the laser hit. Its band starts bound_sigmas x laser_range_sigma behind the
//          return instead of r - k s: the laser measured that surface to a centimetre, so the
//          stereo error of eq. (8) must not smear it into the free space in front of it (at
//          4 m the band is +-0.24 m: without this, every wall grows a false-obstacle fringe).
//          Such a point adds what the laser cannot see, the surface's depth behind its face.
//      (c) Of each beam's group of surviving points that the laser does NOT explain, only points
//          whose planar range lies between the q_lo and q_hi quantiles (default 0.25, 0.75;
//          linear interpolation between order statistics) of that group's ranges are kept:
//          isolated near or far outliers, such as a ceiling lamp seen above the laser's beam, are
//          dropped. The explained points are kept and stay out of these statistics: a wall
//          filling most of the image column would otherwise put a table top in front of it
//          below the 25 % quantile, and the table top is what the stereo is there to add.
//          (With laser_explains off, the paper's rule: quantiles over the whole group.) Groups
//          with fewer than min_group points keep all of them: with one or two points quantiles
//          say nothing, and a thin real obstacle (a chair leg) must not vanish.
//      (d) Each kept point carries where its beam's free evidence ends: the nearest band start
//          of the beam's group (before the quantile filter). See clear_free below.
//      Points whose bearing falls outside the scan's field of view are grouped by the beam
//      index the scan would give them (quantile filter only).
//   4. insertStereoPoints(): one update round per frame (a cell takes at most one update per
//      frame). For every kept point at planar range r along its planar ray with planar sigma
//      s, the cells the ray crosses within [r - k s, r + k s] (k = bound_sigmas; from the return
//      for laser-explained points) take the occupied update of eq. (2), l_occ, and only those
//      (paper: "update only the cells within 2 sigma' of the point"). Option clear_free
//      (default off; the paper does not clear with stereo) also gives l_free to the cells from
//      the camera's projected origin up to the nearest band start of the point's beam group,
//      after every hit of the frame, so hits win. Not up to the point's own band: in 2.5D a ray
//      passing under an overhang proves nothing about the column, and a ray to the far part of
//      a table top's underside passes, in projection, over the table's near part. Only in front
//      of the nearest thing the beam's whole image column saw is the column known empty.
//      free_min_range (default 0): no free updates closer than this to the camera. Close to
//      the camera its vertical field of view does not reach up to a table top (level camera
//      0.43 m up, +-23.4 deg: a 0.75 m top only from 0.74 m, the 1.2 m band top from 1.78 m),
//      so a column there is not seen whole and clearing it can erase a table the robot passes
//      beside. Off by default: a larger value also keeps the false band hits that close views
//      would have cleared (README, Table 1).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include "log_odds_grid_2d.h"
#include "strata/geometry.h"
#include "strata/messages.h"

namespace strata::mapping {

// One depth pixel in the laser plane (laser frame, metres).
struct StereoPoint {
  Eigen::Vector2d xy;        // the point, projected into the laser's xy-plane
  Eigen::Vector2d origin;    // the camera's origin, projected likewise: the planar ray starts here
  double depth = 0.0;        // Z along the optical axis
  double sigma = 0.0;        // eq. (8): depth standard deviation, metres
  double sigma_plane = 0.0;  // the same error along the planar ray, metres
  // Set by filterByLaserBeams(), planar ranges from the laser origin (step 3 (b), (d)):
  double band_floor = 0.0;  // the band starts no nearer than this (0: no limit)
  double free_until = std::numeric_limits<double>::infinity();  // clear_free stops here
};

struct StereoModel {
  double disparity_sigma = 0.5;  // sigma of eq. (8), pixels
  double bound_sigmas = 2.0;     // k: the band is r +- k sigma'
  double max_depth = 0.0;        // pixels deeper than this are skipped; 0: no limit
};

// Eq. (8): sigma' = disparity_sigma * Z^2 / (f b) (= sigma b f / d^2 with d = f b / Z).
inline double depthSigma(double depth, double disparity_sigma, double focal, double baseline) {
  return disparity_sigma * depth * depth / (focal * baseline);
}

// Why a frame cannot be used, or empty when it can: size mismatches between the image, its
// buffer and its intrinsics, non-positive focal lengths or baseline.
std::string checkDepthImage(const msg::DepthImage& image);

// Step 1 and 2. The image must pass checkDepthImage().
std::vector<StereoPoint> projectDepth(const msg::DepthImage& image, const StereoModel& model);

struct BeamFilterOptions {
  double q_lo = 0.25;
  double q_hi = 0.75;
  std::size_t min_group = 4;
  double bound_sigmas = 2.0;        // margin behind the laser return, in planar sigmas
  bool laser_explains = true;       // step 3 (b)
  double laser_range_sigma = 0.01;  // the laser's range noise, metres (step 3 (b))
};

struct BeamFilterStats {
  std::size_t beyond_laser = 0;     // dropped by (a)
  std::size_t quantile = 0;         // dropped by (c)
  std::size_t laser_explained = 0;  // (b): within bound_sigmas x sigma of their beam's return
};

// Step 3: the points that survive, in their input order.
std::vector<StereoPoint> filterByLaserBeams(const std::vector<StereoPoint>& points,
                                            const msg::LaserScan& scan,
                                            const BeamFilterOptions& options,
                                            BeamFilterStats* stats = nullptr);

// The q-quantile (0..1) of `values` with linear interpolation between order statistics (type 7
// of Hyndman and Fan 1996, numpy's default). `values` is reordered. Empty input: NaN.
double quantile(std::vector<double>* values, double q);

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
