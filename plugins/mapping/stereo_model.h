// The stereo sensor model of Lin, Chang, Dopfer and Wang, "Mapping and Localization in 3D
// Environments Using a 2D Laser Scanner and a Stereo Camera", JISE 28 (2012), sections 3.2 and
// 3.3: depth pixels as points with the error of eq. (8), and the per-beam laser filter. One
// library that the 2D stereo grid (stereo_inserter_2d.h) and the 3D octree
// (octree_inserter_3d.h) both call, so the two maps differ only in their store.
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
//          surface the laser hit. Its band is the return itself, from the return to
//          bound_sigmas x laser_range_sigma behind it (the laser's own noise), instead of
//          r +- k s: the laser measured that surface to a centimetre, so the stereo error of eq. (8) must neither smear it into the free space
//          in front of it (at 4 m the band is +-0.24 m: every wall would grow a false-obstacle
//          fringe) nor paint obstacles behind it, where no sensor saw anything (a wall's far side,
//          the next room).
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
//      (d) Each kept point carries where its camera column's free evidence ends: the nearest
//          band start (before the quantile filter) of the points whose image column's bearing
//          (StereoPoint::column_bearing) falls in the same bin of the laser's angular step, as
//          a length along the planar ray from the camera's projected origin. By image column
//          rather than by each point's laser beam: with the camera a few millimetres beside the
//          laser or tilted a fraction of a degree (any real calibration), one column's near
//          and far points straddle two beams, and a beam holding only a column's far points
//          would clear through the table its near points saw (on the paper room a 1 cm lateral
//          offset cost 9 points of fused detection this way). With a level camera straight
//          above the laser both groupings are the same. See clear_free below.
//      Points whose bearing falls outside the scan's field of view are grouped by the beam
//      index the scan would give them (quantile filter only).
//   Step 4, the insertion into a map, is the store's: insertStereoPoints() (2D grid),
//   insertStereoRays() (3D octree).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <deque>
#include <limits>
#include <string>
#include <vector>

#include "strata/geometry.h"
#include "strata/messages.h"
#include "strata/params.h"
#include "strata/stage.h"

namespace strata::mapping {

// One depth pixel in the laser plane (laser frame, metres).
struct StereoPoint {
  Eigen::Vector2d xy;        // the point, projected into the laser's xy-plane
  Eigen::Vector2d origin;    // the camera's origin, projected likewise: the planar ray starts here
  Eigen::Vector3d point3 = Eigen::Vector3d::Zero();   // the point in the laser frame, 3D (z up)
  Eigen::Vector3d origin3 = Eigen::Vector3d::Zero();  // the camera centre there: the ray starts
  double depth = 0.0;        // Z along the optical axis
  // The smallest depth of the pixel's 3 x 3 neighbourhood (projectDepth(); else `depth`): at a
  // depth edge the pixel's ray may graze the nearer object, so only the space in front of that
  // depth is known free along it (the 3D store's free space; a downsampled pixel is a square).
  double near_depth = 0.0;
  double sigma = 0.0;        // eq. (8): depth standard deviation, metres
  double sigma_plane = 0.0;  // the same error along the planar ray, metres
  // The planar bearing (laser frame, radians) of the pixel's image column: of the column's ray
  // through the principal row (projectDepth()); the same for every pixel of the column, whatever
  // the camera's tilt. NaN: the point's own bearing from `origin` (step 3 (d)).
  double column_bearing = std::numeric_limits<double>::quiet_NaN();
  // Set by filterByLaserBeams() (step 3 (b), (d)): planar ranges from the laser origin,
  double band_floor = 0.0;  // the band starts no nearer than this (0: no limit)
  double band_ceil = std::numeric_limits<double>::infinity();  // and ends no farther than this
  // and a length along the planar ray from `origin`: clear_free stops here.
  double free_until = std::numeric_limits<double>::infinity();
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

// Why a frame cannot be used, or empty when it can: msg::depthImageProblem()
// (strata/depth_image.h), or a non-positive baseline (eq. (8) divides by it).
std::string checkDepthImage(const msg::DepthImage& image);

// checkDepthImage() for a stage: false for a frame that cannot be used, which is counted in
// `bad`, the first one with a warning on `log` that says what is wrong.
bool usableDepthFrame(const msg::DepthImage& image, spdlog::logger& log, Counter& bad);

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

// The sensor model's params as map.stereo_grid2d and map.octomap3d name them (disparity_sigma,
// bound_sigmas, max_depth, beam_quantiles, min_group, laser_explains, laser_range_sigma); throws
// InputError for quantiles out of order.
void stereoParamsFrom(const Params& p, StereoModel* model, BeamFilterOptions* filter);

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

// Step 3 (a) alone: whether `p` lies farther from the laser than its beam's valid return, by more
// than bound_sigmas x its planar sigma (a point behind a wall). The 3D mapper asks this of the
// points above and below the band that the full filter judges.
bool beyondLaserReturn(const StereoPoint& p, const msg::LaserScan& scan, double bound_sigmas);

// The scans a stereo frame is filtered with (step 3): those of the last `history` before the
// newest; a frame takes the one nearest to its stamp, if within `max_dt`.
class RecentScans {
 public:
  // Params scan_history and max_scan_dt (seconds), as both stereo mappers name them; InputError
  // unless scan_history >= max_scan_dt.
  void configure(const Params& p);
  Time maxDt() const { return max_dt_; }
  Time history() const { return history_; }
  void add(Ptr<msg::LaserScan> scan);
  // The held scan nearest in time to `stamp`, or null if none is within max_dt.
  const msg::LaserScan* nearest(Time stamp) const;
  // Whether a scan at or after `stamp` has arrived: no later scan can then be nearer.
  bool covers(Time stamp) const { return !scans_.empty() && scans_.back()->header.stamp >= stamp; }

 private:
  Time history_ = 0, max_dt_ = 0;
  std::deque<Ptr<msg::LaserScan>> scans_;
};

// The q-quantile (0..1) of `values` with linear interpolation between order statistics (type 7
// of Hyndman and Fan 1996, numpy's default). `values` is reordered. Empty input: NaN.
double quantile(std::vector<double>* values, double q);

}  // namespace strata::mapping
