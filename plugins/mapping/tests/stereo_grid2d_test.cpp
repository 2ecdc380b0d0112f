// map.stereo_grid2d: eq. (8) and the band it sets, the per-beam laser filter (behind the
// return, beam quantiles), pose interpolation at the camera stamp, frames that cannot be placed
// (the stage under strata::testing::StageRunner).
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "mapping_test_util.h"
#include "stereo_grid2d_mapper.h"
#include "stereo_inserter_2d.h"

namespace strata::mapping {
namespace {

using strata::testing::StageRunner;
constexpr Time kSec = kNanosPerSecond;
constexpr double kFocal = 554.256;  // the paper's camera: 640 px, 60 deg
constexpr double kBaseline = 0.12;

// The calibration of the paper's rig: the camera looks along the laser's x axis, 0.23 m above.
msg::StereoCalibration paperCalibration() {
  msg::StereoCalibration c;
  c.left = {kFocal, kFocal, 319.5, 239.5, 640, 480};
  c.baseline = kBaseline;
  Eigen::Matrix3d r;
  r << 0, 0, 1, -1, 0, 0, 0, -1, 0;  // columns: camera x, y, z in the laser frame
  c.laser_to_camera.linear() = r;
  c.laser_to_camera.translation() = Eigen::Vector3d(0, 0, 0.23);
  return c;
}

// A w x h depth image, every pixel at `depth`, with intrinsics for its own size (principal point
// at the centre) and the paper's full-resolution calibration.
std::shared_ptr<msg::DepthImage> depthImage(std::uint32_t w, std::uint32_t h, float depth,
                                            double fx = kFocal) {
  auto d = std::make_shared<msg::DepthImage>();
  d->width = w;
  d->height = h;
  d->depth.assign(static_cast<std::size_t>(w) * h, depth);
  d->intrinsics = {fx, fx, (w - 1) / 2.0, (h - 1) / 2.0, w, h};
  d->calibration = paperCalibration();
  return d;
}

// A planar point on the laser's x axis rotated by `bearing`, at planar range r.
StereoPoint pointAt(double r, double bearing, double sigma_plane = 0.01) {
  StereoPoint p;
  p.xy = {r * std::cos(bearing), r * std::sin(bearing)};
  p.origin = {0, 0};
  p.depth = r;
  p.sigma = p.sigma_plane = sigma_plane;
  return p;
}

// 11 beams, 1 deg apart, centred on the x axis; every beam reads `range`.
msg::LaserScan scanOf(float range) {
  msg::LaserScan s;
  s.angle_min = static_cast<float>(-5 * M_PI / 180);
  s.angle_increment = static_cast<float>(M_PI / 180);
  s.range_min = 0.1f;
  s.range_max = 30.f;
  s.ranges.assign(11, range);
  return s;
}

TEST(StereoErrorModel, SigmaGrowsWithTheSquareOfDepth) {
  // Eq. (8) with d = f b / Z: sigma' = sigma b f / d^2 = sigma Z^2 / (f b).
  const double s1 = depthSigma(2.0, 0.5, kFocal, kBaseline);
  EXPECT_NEAR(s1, 0.5 * 4.0 / (kFocal * kBaseline), 1e-12);
  const double disparity = kFocal * kBaseline / 2.0;
  EXPECT_NEAR(s1, 0.5 * kBaseline * kFocal / (disparity * disparity), 1e-12);
  EXPECT_NEAR(depthSigma(4.0, 0.5, kFocal, kBaseline) / s1, 4.0, 1e-12);
  EXPECT_NEAR(depthSigma(6.0, 0.5, kFocal, kBaseline) / s1, 9.0, 1e-12);
}

TEST(StereoErrorModel, ProjectedPointsCarryTheirSigmaInTheLaserPlane) {
  // One pixel on the optical axis: the point lies on the laser's x axis at range Z.
  auto d = depthImage(1, 1, 3.0f);
  const auto points = projectDepth(*d, StereoModel{});
  ASSERT_EQ(points.size(), 1u);
  EXPECT_NEAR(points[0].xy.x(), 3.0, 1e-9);
  EXPECT_NEAR(points[0].xy.y(), 0.0, 1e-9);
  EXPECT_NEAR(points[0].sigma, depthSigma(3.0, 0.5, kFocal, kBaseline), 1e-12);
  EXPECT_NEAR(points[0].sigma_plane, points[0].sigma, 1e-12);
  // The downsampled image's own focal length places the pixel; the full-resolution one sets sigma.
  auto small = depthImage(1, 1, 3.0f, kFocal / 8);
  EXPECT_NEAR(projectDepth(*small, StereoModel{})[0].sigma, points[0].sigma, 1e-12);
  // NaN and non-positive depths are skipped.
  d->depth[0] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_TRUE(projectDepth(*d, StereoModel{}).empty());
}

// The number of cells one on-axis point at depth z marks occupied, and the band's extent in x.
struct Band {
  std::size_t cells;
  double x_min, x_max;
};
Band bandOf(double z, double resolution) {
  LogOddsGrid2D::Options o;
  o.resolution = resolution;
  LogOddsGrid2D grid(o);
  const auto points = projectDepth(*depthImage(1, 1, static_cast<float>(z)), StereoModel{});
  const StereoInsertStats s = insertStereoPoints(points, Pose2d{0, 0.001, 0}, 2.0, false, &grid);
  Band b{s.occupied_cells, 1e9, -1e9};
  for (int i = -100; i < 3000; ++i) {
    const CellIndex c{i, 0};
    if (!grid.known(c)) continue;
    EXPECT_TRUE(grid.obstacle(c));
    b.x_min = std::min(b.x_min, grid.cellCorner(c).x());
    b.x_max = std::max(b.x_max, grid.cellCorner(c).x() + resolution);
  }
  return b;
}

TEST(StereoErrorModel, UpdatedBandWidensWithTheSquareOfDepth) {
  const double res = 0.002;
  const Band near = bandOf(2.0, res), far = bandOf(4.0, res);
  const double s2 = depthSigma(2.0, 0.5, kFocal, kBaseline);
  const double s4 = depthSigma(4.0, 0.5, kFocal, kBaseline);
  // Exactly the cells within 2 sigma' of the point along its ray (to one cell).
  EXPECT_NEAR(near.x_min, 2.0 - 2 * s2, res);
  EXPECT_NEAR(near.x_max, 2.0 + 2 * s2, res);
  EXPECT_NEAR(far.x_min, 4.0 - 2 * s4, res);
  EXPECT_NEAR(far.x_max, 4.0 + 2 * s4, res);
  EXPECT_NEAR((far.x_max - far.x_min) / (near.x_max - near.x_min), 4.0, 0.1);
  EXPECT_NEAR(static_cast<double>(far.cells) / near.cells, 4.0, 0.15);
}

TEST(StereoInsert, OnlyTheBandIsUpdatedUnlessClearFree) {
  LogOddsGrid2D grid(LogOddsGrid2D::Options{});
  const auto points = projectDepth(*depthImage(1, 1, 3.0f), StereoModel{});
  insertStereoPoints(points, Pose2d{0.0, 0.01, 0}, 2.0, false, &grid);
  EXPECT_FALSE(grid.known(grid.cellAt(1.0, 0.01)));  // the ray before the band: untouched
  EXPECT_TRUE(grid.obstacle(grid.cellAt(3.0, 0.01)));
  LogOddsGrid2D cleared(LogOddsGrid2D::Options{});
  const StereoInsertStats s = insertStereoPoints(points, Pose2d{0.0, 0.01, 0}, 2.0, true, &cleared);
  EXPECT_GT(s.free_cells, 0u);
  EXPECT_TRUE(cleared.known(cleared.cellAt(1.0, 0.01)));
  EXPECT_FALSE(cleared.obstacle(cleared.cellAt(1.0, 0.01)));
  EXPECT_TRUE(cleared.obstacle(cleared.cellAt(3.0, 0.01)));
}

TEST(StereoInsert, FreeMinRangeKeepsTheCellsCloseToTheCameraUntouched) {
  const auto points = projectDepth(*depthImage(1, 1, 3.0f), StereoModel{});
  LogOddsGrid2D::Options o;
  o.l_free = -2.0f;  // one free update outweighs a hit, as in pipelines/paper_2p5d.yaml
  o.l_min = -4.0f;
  LogOddsGrid2D grid(o);
  grid.updateHit(grid.cellAt(0.6, 0.01));  // e.g. a table the robot passes beside
  const StereoInsertStats s =
      insertStereoPoints(points, Pose2d{0.0, 0.01, 0}, 2.0, true, &grid, 1.5);
  EXPECT_GT(s.free_cells, 0u);
  EXPECT_TRUE(grid.obstacle(grid.cellAt(0.6, 0.01))) << "within free_min_range: not cleared";
  EXPECT_FALSE(grid.known(grid.cellAt(1.2, 0.01)));
  EXPECT_TRUE(grid.known(grid.cellAt(2.0, 0.01)));
  EXPECT_FALSE(grid.obstacle(grid.cellAt(2.0, 0.01)));
  EXPECT_TRUE(grid.obstacle(grid.cellAt(3.0, 0.01)));
  // Without it the same frame clears the near cell.
  LogOddsGrid2D plain(o);
  plain.updateHit(plain.cellAt(0.6, 0.01));
  insertStereoPoints(points, Pose2d{0.0, 0.01, 0}, 2.0, true, &plain);
  EXPECT_FALSE(plain.obstacle(plain.cellAt(0.6, 0.01)));
}

TEST(BeamFilter, PointsBeyondTheLaserReturnAreDropped) {
  // The laser hits a wall at 2 m; stereo "sees" 3 m (a reflection) and 1.5 m (a table top).
  std::vector<StereoPoint> pts = {pointAt(3.0, 0.0), pointAt(1.5, 0.0), pointAt(2.01, 0.0)};
  BeamFilterOptions o;
  o.min_group = 100;  // quantiles off: only the laser rule acts
  BeamFilterStats stats;
  const auto kept = filterByLaserBeams(pts, scanOf(2.0f), o, &stats);
  EXPECT_EQ(stats.beyond_laser, 1u);
  ASSERT_EQ(kept.size(), 2u);
  EXPECT_NEAR(kept[0].xy.norm(), 1.5, 1e-9);
  // 1 cm behind the return is within 2 sigma (2 cm) of it: the wall's own points stay.
  EXPECT_NEAR(kept[1].xy.norm(), 2.01, 1e-9);
  // A max-range (no return) or invalid beam drops nothing.
  EXPECT_EQ(filterByLaserBeams(pts, scanOf(30.f), o).size(), 3u);
  EXPECT_EQ(filterByLaserBeams(pts, scanOf(std::nanf("")), o).size(), 3u);
  // Each point meets the beam of its own bearing: only beam +3 deg is short.
  msg::LaserScan s = scanOf(30.f);
  s.ranges[8] = 1.0f;
  const std::vector<StereoPoint> two = {pointAt(2.0, 3 * M_PI / 180), pointAt(2.0, 0.0)};
  const auto k2 = filterByLaserBeams(two, s, o);
  ASSERT_EQ(k2.size(), 1u);
  EXPECT_NEAR(k2[0].xy.y(), 0.0, 1e-12);
}

TEST(BeamFilter, QuantilesDropTheCeilingLampsNearOutliers) {
  // The paper's case: a beam's group sees the wall at 3 m, plus a few points at 0.8 m from a
  // ceiling lamp above the laser's beam.
  std::vector<StereoPoint> pts;
  for (int i = 0; i < 20; ++i) pts.push_back(pointAt(3.0 + 0.005 * (i - 10), 0.001 * i));
  for (int i = 0; i < 3; ++i) pts.push_back(pointAt(0.8, 0.002 * i));
  BeamFilterStats stats;
  const auto kept = filterByLaserBeams(pts, scanOf(30.f), BeamFilterOptions{}, &stats);
  ASSERT_FALSE(kept.empty());
  for (const StereoPoint& p : kept) EXPECT_GT(p.xy.norm(), 2.9) << "lamp point kept";
  EXPECT_GE(stats.quantile, 3u);
  // Groups below min_group keep everything: two lone points of a chair leg.
  const std::vector<StereoPoint> leg = {pointAt(0.8, 0.0), pointAt(3.0, 0.0)};
  EXPECT_EQ(filterByLaserBeams(leg, scanOf(30.f), BeamFilterOptions{}).size(), 2u);
  // Groups are per beam: the lamp in a beam of its own is not judged by the wall's points.
  std::vector<StereoPoint> apart = pts;
  for (int i = 0; i < 4; ++i) apart.push_back(pointAt(0.8 + 0.01 * i, 4 * M_PI / 180));
  const auto k3 = filterByLaserBeams(apart, scanOf(30.f), BeamFilterOptions{});
  int near = 0;
  for (const StereoPoint& p : k3) near += p.xy.norm() < 1.0 ? 1 : 0;
  EXPECT_EQ(near, 2);  // the middle half of that beam's own four
}

TEST(BeamFilter, PointsTheLaserExplainsHaveNoBandInFrontOfTheReturnNorBehindIt) {
  // The laser hits a wall at 4 m; a stereo point of it lands 5 cm behind, sigma' 0.1 m: within
  // 2 sigma' of the return, so it is the wall the laser measured.
  const std::vector<StereoPoint> pts = {pointAt(4.05, 0.0, 0.1)};
  BeamFilterStats stats;
  const auto kept = filterByLaserBeams(pts, scanOf(4.0f), BeamFilterOptions{}, &stats);
  ASSERT_EQ(kept.size(), 1u);
  EXPECT_EQ(stats.laser_explained, 1u);
  EXPECT_NEAR(kept[0].band_floor, 4.0, 1e-6);  // from the return to 2 laser sigmas behind it
  EXPECT_NEAR(kept[0].band_ceil, 4.0 + 2 * 0.01, 1e-6);
  LogOddsGrid2D grid(LogOddsGrid2D::Options{});
  insertStereoPoints(kept, Pose2d{0.0, 0.01, 0}, 2.0, false, &grid);
  EXPECT_FALSE(grid.known(grid.cellAt(3.9, 0.01)));     // in front of the wall: no fringe
  EXPECT_TRUE(grid.obstacle(grid.cellAt(4.01, 0.01)));  // the face the laser measured
  // Behind the face nothing was seen: eq. (8)'s band would reach 4.25 m there.
  EXPECT_FALSE(grid.known(grid.cellAt(4.12, 0.01)));
  EXPECT_FALSE(grid.known(grid.cellAt(4.22, 0.01)));
  // Without the rule, eq. (8)'s band reaches 0.15 m in front of the wall.
  BeamFilterOptions off;
  off.laser_explains = false;
  const auto plain = filterByLaserBeams(pts, scanOf(4.0f), off);
  ASSERT_EQ(plain.size(), 1u);
  LogOddsGrid2D fringe(LogOddsGrid2D::Options{});
  insertStereoPoints(plain, Pose2d{0.0, 0.01, 0}, 2.0, false, &fringe);
  EXPECT_TRUE(fringe.obstacle(fringe.cellAt(3.9, 0.01)));
  // A point well in front of the return (a table top the laser passes under) keeps its band.
  const auto table = filterByLaserBeams({pointAt(2.0, 0.0, 0.05)}, scanOf(4.0f), {});
  ASSERT_EQ(table.size(), 1u);
  EXPECT_EQ(table[0].band_floor, 0.0);
}

TEST(BeamFilter, QuantilesJudgeOnlyThePointsInFrontOfTheLaserReturn) {
  // One beam sees a wall at 3 m over most of its image column (30 points; the laser hits it too)
  // and a table top at 1.5-1.6 m (8 points): judged together, the table would sit below the
  // 25 % quantile and vanish. The quantiles judge the table's own points.
  std::vector<StereoPoint> pts;
  for (int i = 0; i < 30; ++i) pts.push_back(pointAt(3.0 + 0.002 * (i - 15), 0.0, 0.05));
  for (int i = 0; i < 8; ++i) pts.push_back(pointAt(1.5 + 0.0125 * i, 0.0, 0.02));
  auto near = [](const std::vector<StereoPoint>& v) {
    int n = 0;
    for (const StereoPoint& p : v) n += p.xy.norm() < 2.0 ? 1 : 0;
    return n;
  };
  const auto kept = filterByLaserBeams(pts, scanOf(3.0f), BeamFilterOptions{});
  EXPECT_EQ(near(kept), 4);  // the middle half of the table's eight
  EXPECT_EQ(kept.size(), 34u);
  BeamFilterOptions paper;
  paper.laser_explains = false;
  EXPECT_EQ(near(filterByLaserBeams(pts, scanOf(3.0f), paper)), 0);
  // Near outliers among the points in front of the return are still dropped: three lamp points
  // at 0.8 m in front of that table.
  for (int i = 0; i < 3; ++i) pts.push_back(pointAt(0.8, 0.0, 0.01));
  for (const StereoPoint& p : filterByLaserBeams(pts, scanOf(3.0f), BeamFilterOptions{})) {
    EXPECT_GT(p.xy.norm(), 1.0) << "lamp point kept";
  }
}

TEST(StereoInsert, FreeUpdatesStopAtTheNearestBandOfTheBeam) {
  // One beam: the near edge of a table top at 1.5 m and the wall behind at 3 m. The wall's ray
  // passes under the table: in the plane it crosses the table's cells, which it must not clear.
  std::vector<StereoPoint> pts = {pointAt(1.5, 0.0, 0.02), pointAt(3.0, 0.0, 0.05)};
  BeamFilterOptions o;
  o.min_group = 100;
  const auto kept = filterByLaserBeams(pts, scanOf(3.0f), o);
  ASSERT_EQ(kept.size(), 2u);
  for (const StereoPoint& p : kept) EXPECT_NEAR(p.free_until, 1.5 - 2 * 0.02, 1e-9);
  LogOddsGrid2D grid(LogOddsGrid2D::Options{});
  insertStereoPoints(kept, Pose2d{0.0, 0.01, 0}, 2.0, true, &grid);
  EXPECT_TRUE(grid.known(grid.cellAt(1.0, 0.01)));
  EXPECT_FALSE(grid.obstacle(grid.cellAt(1.0, 0.01)));  // in front of the table: free
  EXPECT_FALSE(grid.known(grid.cellAt(2.2, 0.01)));     // under the table top: not cleared
  EXPECT_TRUE(grid.obstacle(grid.cellAt(1.5, 0.01)));
  EXPECT_TRUE(grid.obstacle(grid.cellAt(3.01, 0.01)));  // the wall the laser explains
  EXPECT_FALSE(grid.known(grid.cellAt(3.07, 0.01)));    // and nothing behind it
  // A point inserted without a beam filter clears up to its own band, as before.
  LogOddsGrid2D own(LogOddsGrid2D::Options{});
  insertStereoPoints({pointAt(3.0, 0.0, 0.05)}, Pose2d{0.0, 0.01, 0}, 2.0, true, &own);
  EXPECT_TRUE(own.known(own.cellAt(2.2, 0.01)));
  EXPECT_FALSE(own.obstacle(own.cellAt(2.2, 0.01)));
}

TEST(BeamFilter, QuantileInterpolatesBetweenOrderStatistics) {
  std::vector<double> v = {4, 1, 3, 2, 5};
  EXPECT_DOUBLE_EQ(quantile(&v, 0.25), 2.0);
  EXPECT_DOUBLE_EQ(quantile(&v, 0.5), 3.0);
  std::vector<double> w = {1, 2};
  EXPECT_DOUBLE_EQ(quantile(&w, 0.25), 1.25);
  std::vector<double> e;
  EXPECT_TRUE(std::isnan(quantile(&e, 0.5)));
}

// ---------------------------------------------------------------------------------------------
// The stage.

StageRunner runner(nlohmann::json params = nlohmann::json::object()) {
  return StageRunner::of<StereoGrid2DMapper>(std::move(params));
}
void pose(StageRunner& r, Time stamp, Pose2d p) {
  testing::pushPose(r, StereoGrid2DMapper::kPose, stamp, p);
}
void scan(StageRunner& r, Time stamp, float range) {
  auto s = std::make_shared<msg::LaserScan>(scanOf(range));
  s->header.stamp = stamp;
  r.push(StereoGrid2DMapper::kScan, s);
}
void depth(StageRunner& r, Time stamp, std::shared_ptr<msg::DepthImage> d) {
  d->header.stamp = stamp;
  r.push(StereoGrid2DMapper::kDepth, d);
}
std::size_t maps(const StageRunner& r) { return r.count(StereoGrid2DMapper::kMap.name); }

TEST(StereoGrid2DMapperSchema, DefaultsAreThePapers) {
  const nlohmann::json schema = nlohmann::json::parse(StereoGrid2DMapper::spec().params_schema);
  EXPECT_EQ(schema["additionalProperties"], false);
  const auto& p = schema["properties"];
  EXPECT_EQ(p["resolution"]["default"], 0.05);
  EXPECT_EQ(p["disparity_sigma"]["default"], 0.5);
  EXPECT_EQ(p["bound_sigmas"]["default"], 2);
  EXPECT_EQ(p["beam_quantiles"]["default"], nlohmann::json::array({0.25, 0.75}));
  EXPECT_EQ(p["clear_free"]["default"], false);
  const StereoModel m;
  EXPECT_DOUBLE_EQ(m.disparity_sigma, 0.5);
  EXPECT_DOUBLE_EQ(m.bound_sigmas, 2.0);
}

TEST(StereoGrid2DMapper, FrameBetweenTwoPosesLandsAtTheInterpolatedPose) {
  auto r = runner();
  pose(r, 1 * kSec, {0.0, 0.0, 0.0});
  scan(r, 1 * kSec, 30.f);
  depth(r, 1 * kSec + kSec / 4, depthImage(1, 1, 2.0f));
  EXPECT_EQ(r.counter("frames_inserted"), 0);  // waits for a pose after its stamp
  scan(r, 2 * kSec, 30.f);
  pose(r, 2 * kSec, {1.0, 0.0, 0.4});
  ASSERT_EQ(r.counter("frames_inserted"), 1);
  const std::vector<Pose2d>& poses = r.as<StereoGrid2DMapper>().framePoses();
  ASSERT_EQ(poses.size(), 1u);
  EXPECT_NEAR(poses[0].x, 0.25, 1e-9);  // the nearest pose would say 0
  EXPECT_NEAR(poses[0].theta, 0.1, 1e-9);
  r.finish();
  ASSERT_EQ(maps(r), 1u);
  const auto map = r.outputs(StereoGrid2DMapper::kMap).front();
  EXPECT_EQ(map->header.frame_id, "map");
  EXPECT_EQ(map->header.stamp, 1 * kSec + kSec / 4);
  // The point 2 m ahead of the interpolated pose is an obstacle.
  const double x = 0.25 + 2.0 * std::cos(0.1), y = 2.0 * std::sin(0.1);
  const double col = std::floor((x - map->origin.x) / map->resolution);
  const double row = std::floor((y - map->origin.y) / map->resolution);
  ASSERT_GE(col, 0);
  ASSERT_GE(row, 0);
  ASSERT_LT(col, map->width);
  ASSERT_LT(row, map->height);
  EXPECT_GT(map->at(static_cast<std::uint32_t>(col), static_cast<std::uint32_t>(row)), 0.5f);
}

TEST(StereoGrid2DMapper, FrameOlderThanEveryPoseIsCountedNotFatal) {
  auto r = runner();
  scan(r, 1 * kSec, 30.f);
  depth(r, 1 * kSec, depthImage(4, 4, 2.0f));
  pose(r, 2 * kSec, {0.0, 0.0, 0.0});
  pose(r, 3 * kSec, {1.0, 0.0, 0.0});
  EXPECT_EQ(r.counter("frames_too_old"), 1);
  EXPECT_EQ(r.counter("frames_inserted"), 0);
  depth(r, 5 * kSec, depthImage(4, 4, 2.0f));  // never gets a pose
  r.finish();
  EXPECT_EQ(r.counter("frames_without_pose"), 1);
  EXPECT_EQ(maps(r), 0u);
  EXPECT_NE(r.log().find("older than every pose"), std::string::npos);
}

TEST(StereoGrid2DMapper, AFrameWithoutDepthChangesNothing) {
  // stereo.bm counts and warns a frame with no valid disparity (stereo_stages_test); its all-NaN
  // depth image then reaches the grid, where it must neither fail nor mark or clear a cell.
  auto r = runner(nlohmann::json{{"clear_free", true}});
  pose(r, 1 * kSec, {0.0, 0.0, 0.0});
  scan(r, 1 * kSec, 3.f);
  depth(r, 1 * kSec, depthImage(8, 6, std::nanf("")));
  pose(r, 2 * kSec, {0.0, 0.0, 0.0});
  scan(r, 2 * kSec, 3.f);
  EXPECT_EQ(r.counter("frames_inserted"), 1);
  EXPECT_EQ(r.counter("points_projected"), 0);
  ASSERT_NE(r.as<StereoGrid2DMapper>().grid(), nullptr);
  EXPECT_TRUE(r.as<StereoGrid2DMapper>().grid()->empty());
}

TEST(StereoGrid2DMapper, ImageWhoseSizeDoesNotMatchItsIntrinsicsIsCounted) {
  auto r = runner();
  auto bad = depthImage(80, 60, 2.0f);
  bad->intrinsics.width = 640;  // a downsampler that forgot to scale the intrinsics
  bad->intrinsics.height = 480;
  depth(r, 1 * kSec, bad);
  auto short_buffer = depthImage(8, 6, 2.0f);
  short_buffer->depth.resize(10);
  depth(r, 1 * kSec, short_buffer);
  EXPECT_EQ(r.counter("frames_bad_image"), 2);
  EXPECT_NE(r.log().find("intrinsics are for 640 x 480"), std::string::npos) << r.log();
  EXPECT_NE(checkDepthImage(*short_buffer).find("holds 10 values"), std::string::npos);
  EXPECT_TRUE(checkDepthImage(*depthImage(8, 6, 2.0f)).empty());
}

TEST(StereoGrid2DMapper, UsesTheScanNearestInTimeAndSkipsFramesWithoutOne) {
  auto r = runner();
  pose(r, 0, {0.0, 0.0, 0.0});
  // At 0.9 s the laser sees a wall at 1 m (every stereo point at 2 m is behind it); at 1.2 s
  // nothing. The frame at 1.0 s is filtered with the 0.9 s scan.
  scan(r, kSec * 9 / 10, 1.0f);
  scan(r, kSec * 12 / 10, 30.f);
  depth(r, 1 * kSec, depthImage(8, 6, 2.0f, 50.0));
  pose(r, 2 * kSec, {0.0, 0.0, 0.0});
  EXPECT_EQ(r.counter("frames_inserted"), 1);
  EXPECT_EQ(r.counter("points_beyond_laser"), 48);
  // A frame whose pose is known waits for a scan after it: the 3.05 s scan (no wall) is nearer
  // to the 3.0 s frame than the 2.9 s one (wall at 1 m), though it arrives after the frame.
  pose(r, 3 * kSec, {0.0, 0.0, 0.0});
  scan(r, kSec * 29 / 10, 1.0f);
  depth(r, 3 * kSec, depthImage(8, 6, 2.0f, 50.0));
  EXPECT_EQ(r.counter("frames_inserted"), 1);
  scan(r, kSec * 305 / 100, 30.f);
  EXPECT_EQ(r.counter("frames_inserted"), 2);
  EXPECT_EQ(r.counter("points_beyond_laser"), 48);
  // Far from any scan: skipped (once the inputs end, no nearer scan can come).
  pose(r, 10 * kSec, {0.0, 0.0, 0.0});
  depth(r, 5 * kSec, depthImage(8, 6, 2.0f, 50.0));
  EXPECT_EQ(r.counter("frames_without_scan"), 0);
  r.finish();
  EXPECT_EQ(r.counter("frames_without_scan"), 1);
  EXPECT_EQ(r.counter("frames_inserted"), 2);
}

TEST(StereoGrid2DMapper, PublishEveryNFramesAndAtFinish) {
  auto r = runner({{"publish_every", 2}});
  pose(r, 0, {0.0, 0.0, 0.0});
  scan(r, 0, 30.f);
  for (int i = 1; i <= 4; ++i) depth(r, i * kSec / 10, depthImage(4, 4, 2.0f));
  scan(r, 1 * kSec, 30.f);
  pose(r, 1 * kSec, {0.0, 0.0, 0.0});
  EXPECT_EQ(r.counter("frames_inserted"), 4);
  EXPECT_EQ(maps(r), 2u);
  r.finish();
  EXPECT_EQ(maps(r), 3u);
}

// A back end's trajectory from 0.5 s to 1.5 s: at 1 s, interpolated halfway between its two
// nodes, the robot is `shift` metres along x from (0.025, 0.025). The node with a repeated
// stamp at the end (a jittered log) must be skipped.
std::shared_ptr<msg::Trajectory2D> trajectory(std::uint64_t revision, double shift) {
  auto t = std::make_shared<msg::Trajectory2D>();
  t->revision = revision;
  t->nodes = {{kSec / 2, {0.025 + shift - 0.5, 0.025, 0.0}},
              {kSec * 3 / 2, {0.025 + shift + 0.5, 0.025, 0.0}},
              {kSec * 3 / 2, {9.0, 9.0, 1.0}}};
  return t;
}

// The value of the emitted map's cell at (x, y), or -2 outside it.
float cellOf(const msg::OccupancyGrid2D& map, double x, double y) {
  const double col = std::floor((x - map.origin.x) / map.resolution);
  const double row = std::floor((y - map.origin.y) / map.resolution);
  if (col < 0 || row < 0 || col >= map.width || row >= map.height) return -2.f;
  return map.at(static_cast<std::uint32_t>(col), static_cast<std::uint32_t>(row));
}

// A back end moved the robot after the frames were inserted: the map emitted at finish() is
// drawn from the newest trajectory (interpolated at each frame's stamp), an older revision that
// comes later is ignored, and a frame outside the trajectory's stamps stays at its own pose.
TEST(StereoGrid2DMapper, RedrawsFromTheNewestTrajectory) {
  auto r = runner();
  pose(r, 1 * kSec, {0.025, 0.025, 0.0});
  scan(r, 1 * kSec, 30.f);
  depth(r, 1 * kSec, depthImage(1, 1, 2.0f));  // a point 2 m ahead: (2.025, 0.025)
  pose(r, 2 * kSec, {0.025, 1.025, 0.0});
  scan(r, 2 * kSec, 30.f);
  depth(r, 2 * kSec, depthImage(1, 1, 2.0f));  // (2.025, 1.025); after the trajectory's nodes
  ASSERT_EQ(r.counter("frames_inserted"), 2);
  const LogOddsGrid2D& live = *r.as<StereoGrid2DMapper>().grid();
  EXPECT_TRUE(live.obstacle(live.cellAt(2.025, 0.025)));
  const std::int64_t cells = r.counter("cells_occupied");
  r.push(StereoGrid2DMapper::kTrajectory, trajectory(2, 1.0));
  r.push(StereoGrid2DMapper::kTrajectory, trajectory(1, 5.0));  // older: ignored
  // Redrawn when the map is emitted.
  EXPECT_EQ(r.counter("rebuilds"), 0);
  r.finish();
  EXPECT_EQ(r.counter("rebuilds"), 1);
  // The live insertion's counters only.
  EXPECT_EQ(r.counter("frames_inserted"), 2);
  EXPECT_EQ(r.counter("points_projected"), 2);
  EXPECT_EQ(r.counter("cells_occupied"), cells);
  EXPECT_NEAR(r.as<StereoGrid2DMapper>().framePoses()[0].x, 0.025, 1e-12);  // the live pose
  const LogOddsGrid2D& g = *r.as<StereoGrid2DMapper>().grid();
  // Moved 1 m along x with the trajectory, interpolated at the frame's stamp (the repeated
  // stamp's node, which would have pulled the frame towards (9, 9), was skipped).
  EXPECT_TRUE(g.obstacle(g.cellAt(3.025, 0.025)));
  EXPECT_FALSE(g.known(g.cellAt(2.025, 0.025)));    // where it was drawn before
  EXPECT_TRUE(g.obstacle(g.cellAt(2.025, 1.025)));  // outside the trajectory: its own pose
  EXPECT_FALSE(g.known(g.cellAt(7.025, 0.025)));    // revision 1 came late and lost
  ASSERT_EQ(maps(r), 1u);
  const auto map = r.outputs(StereoGrid2DMapper::kMap).front();
  EXPECT_GT(cellOf(*map, 3.025, 0.025), 0.5f);
  EXPECT_EQ(cellOf(*map, 2.025, 0.025), -1.f);
  EXPECT_GT(cellOf(*map, 2.025, 1.025), 0.5f);
}

// With publish_every, the map is redrawn at the first emission after a newer trajectory, once.
TEST(StereoGrid2DMapper, RedrawsOncePerNewerTrajectory) {
  auto r = runner({{"publish_every", 1}});
  pose(r, 1 * kSec, {0.025, 0.025, 0.0});
  scan(r, 1 * kSec, 30.f);
  depth(r, 1 * kSec, depthImage(1, 1, 2.0f));
  EXPECT_EQ(maps(r), 1u);
  r.push(StereoGrid2DMapper::kTrajectory, trajectory(1, 1.0));
  pose(r, 2 * kSec, {0.025, 1.025, 0.0});
  scan(r, 2 * kSec, 30.f);
  depth(r, 2 * kSec, depthImage(1, 1, 2.0f));
  ASSERT_EQ(maps(r), 2u);
  EXPECT_EQ(r.counter("rebuilds"), 1);
  const auto second = r.outputs(StereoGrid2DMapper::kMap).back();
  EXPECT_GT(cellOf(*second, 3.025, 0.025), 0.5f);
  EXPECT_GT(cellOf(*second, 2.025, 1.025), 0.5f);
  r.push(StereoGrid2DMapper::kTrajectory, trajectory(1, 3.0));  // the same revision: ignored
  depth(r, 2 * kSec, depthImage(1, 1, 2.0f));
  r.finish();
  EXPECT_EQ(maps(r), 4u);
  EXPECT_EQ(r.counter("rebuilds"), 1);
  EXPECT_EQ(r.counter("frames_inserted"), 3);
  EXPECT_EQ(r.as<StereoGrid2DMapper>().keptForRedraw(), 3u);
}

// Without `trajectory` wired nothing is kept, and the map is the one a wired stage that never
// receives a trajectory draws.
TEST(StereoGrid2DMapper, WithoutTrajectoryNothingIsKeptNorChanged) {
  StageRunner::Options unwired;
  unwired.unconnected = {StereoGrid2DMapper::kTrajectory.name};
  auto a = StageRunner::of<StereoGrid2DMapper>({{"clear_free", true}}, unwired);
  auto b = runner({{"clear_free", true}});
  for (StageRunner* r : {&a, &b}) {
    pose(*r, 1 * kSec, {0.025, 0.025, 0.0});
    scan(*r, 1 * kSec, 30.f);
    depth(*r, 1 * kSec + kSec / 4, depthImage(8, 6, 2.0f, 50.0));
    scan(*r, 2 * kSec, 3.f);
    pose(*r, 2 * kSec, {0.5, 0.2, 0.3});
    depth(*r, 2 * kSec, depthImage(8, 6, 2.5f, 50.0));
    r->finish();
  }
  EXPECT_EQ(a.as<StereoGrid2DMapper>().keptForRedraw(), 0u);
  EXPECT_EQ(b.as<StereoGrid2DMapper>().keptForRedraw(), 2u);
  EXPECT_EQ(a.counter("rebuilds"), 0);
  EXPECT_EQ(b.counter("rebuilds"), 0);
  EXPECT_EQ(a.counter("frames_inserted"), 2);
  ASSERT_EQ(maps(a), 1u);
  ASSERT_EQ(maps(b), 1u);
  const auto ma = a.outputs(StereoGrid2DMapper::kMap).front();
  const auto mb = b.outputs(StereoGrid2DMapper::kMap).front();
  EXPECT_EQ(ma->width, mb->width);
  EXPECT_EQ(ma->height, mb->height);
  EXPECT_EQ(ma->origin.x, mb->origin.x);
  EXPECT_EQ(ma->origin.y, mb->origin.y);
  EXPECT_EQ(ma->probability, mb->probability);
  EXPECT_EQ(ma->header.stamp, mb->header.stamp);
}

TEST(StereoGrid2DMapper, RejectsQuantilesOutOfOrder) {
  EXPECT_THROW(runner({{"beam_quantiles", {0.8, 0.2}}}), InputError);
}

}  // namespace
}  // namespace strata::mapping
