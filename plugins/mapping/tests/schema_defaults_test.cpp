// Every default a mapping stage runs with is its schema's: each stage configures from only its
// required params (strata::testing::StageRunner fills the schema's defaults), its schema declares
// a default for every other property, and the values the stage resolved are those defaults.
#include <gtest/gtest.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "grid2d_mapper.h"
#include "max_fuse.h"
#include "octomap3d_mapper.h"
#include "octomap_project.h"
#include "stereo_grid2d_mapper.h"
#include "strata/testing.h"

namespace strata::mapping {
namespace {

using nlohmann::json;
using strata::testing::StageRunner;

// The schema's default of every property that is not required, and a failure for each property
// without one.
json schemaDefaults(const StageSpec& spec) {
  const json schema = json::parse(spec.params_schema);
  const json required = schema.value("required", json::array());
  json defaults = json::object();
  for (const auto& [key, prop] : schema.at("properties").items()) {
    if (std::find(required.begin(), required.end(), json(key)) != required.end()) continue;
    EXPECT_TRUE(prop.contains("default")) << spec.type << "." << key << " has no default";
    if (prop.contains("default")) defaults[key] = prop["default"];
  }
  // What the runtime fills in is exactly that.
  EXPECT_EQ(strata::testing::filledParams(spec), defaults) << spec.type;
  return defaults;
}

Pose2d poseOf(const json& v) {
  const auto p = v.get<std::vector<double>>();
  return {p.at(0), p.at(1), p.at(2)};
}

void expectPose(const Pose2d& actual, const json& expected, const std::string& what) {
  const Pose2d e = poseOf(expected);
  EXPECT_DOUBLE_EQ(actual.x, e.x) << what;
  EXPECT_DOUBLE_EQ(actual.y, e.y) << what;
  EXPECT_DOUBLE_EQ(actual.theta, e.theta) << what;
}

void expectGrid(const LogOddsGrid2D& grid, const json& d) {
  const LogOddsGrid2D::Options& o = grid.options();
  EXPECT_DOUBLE_EQ(o.resolution, d["resolution"].get<double>());
  EXPECT_FLOAT_EQ(o.l_occ, d["l_occ"].get<float>());
  EXPECT_FLOAT_EQ(o.l_free, d["l_free"].get<float>());
  EXPECT_FLOAT_EQ(o.l_min, d["l_min"].get<float>());
  EXPECT_FLOAT_EQ(o.l_max, d["l_max"].get<float>());
}

void expectSensorModel(const StereoModel& m, const BeamFilterOptions& f, const json& d) {
  EXPECT_DOUBLE_EQ(m.disparity_sigma, d["disparity_sigma"].get<double>());
  EXPECT_DOUBLE_EQ(m.bound_sigmas, d["bound_sigmas"].get<double>());
  EXPECT_DOUBLE_EQ(m.max_depth, d["max_depth"].get<double>());
  EXPECT_DOUBLE_EQ(f.q_lo, d["beam_quantiles"][0].get<double>());
  EXPECT_DOUBLE_EQ(f.q_hi, d["beam_quantiles"][1].get<double>());
  EXPECT_EQ(f.min_group, d["min_group"].get<std::size_t>());
  EXPECT_DOUBLE_EQ(f.bound_sigmas, d["bound_sigmas"].get<double>());
  EXPECT_EQ(f.laser_explains, d["laser_explains"].get<bool>());
  EXPECT_DOUBLE_EQ(f.laser_range_sigma, d["laser_range_sigma"].get<double>());
}

void expectRecentScans(const RecentScans& s, const json& d) {
  EXPECT_EQ(s.maxDt(), fromSeconds(d["max_scan_dt"].get<double>()));
  EXPECT_EQ(s.history(), fromSeconds(d["scan_history"].get<double>()));
}

TEST(MappingStages, EverySchemaDefaultIsWhatTheStageReadsFromEmptyParams) {
  {
    SCOPED_TRACE("map.grid2d");
    const json d = schemaDefaults(Grid2DMapper::spec());
    auto r = StageRunner::of<Grid2DMapper>();
    EXPECT_EQ(r.params(), d);
    const Grid2DMapper& s = r.as<Grid2DMapper>();
    expectGrid(*s.grid(), d);
    EXPECT_DOUBLE_EQ(s.maxFreeRange(), d["max_free_range"].get<double>());
    expectPose(s.laserPose(), d["laser_pose"], "laser_pose");
    EXPECT_EQ(s.publishEvery(), d["publish_every"].get<int>());
    // The library's own defaults (tests and benches build grids without params) agree.
    const LogOddsGrid2D grid{LogOddsGrid2D::Options{}};
    expectGrid(grid, d);
  }
  {
    SCOPED_TRACE("map.stereo_grid2d");
    const json d = schemaDefaults(StereoGrid2DMapper::spec());
    auto r = StageRunner::of<StereoGrid2DMapper>();
    EXPECT_EQ(r.params(), d);
    const StereoGrid2DMapper& s = r.as<StereoGrid2DMapper>();
    expectGrid(*s.grid(), d);
    expectSensorModel(s.model(), s.beamFilter(), d);
    EXPECT_EQ(s.clearFree(), d["clear_free"].get<bool>());
    EXPECT_DOUBLE_EQ(s.freeMinRange(), d["free_min_range"].get<double>());
    expectPose(s.laserPose(), d["laser_pose"], "laser_pose");
    expectRecentScans(s.recentScans(), d);
    EXPECT_EQ(s.publishEvery(), d["publish_every"].get<int>());
    expectSensorModel(StereoModel{}, BeamFilterOptions{}, d);  // the library's, likewise
  }
  {
    SCOPED_TRACE("map.max_fuse");
    const json d = schemaDefaults(MaxFuse::spec());
    EXPECT_TRUE(d.empty());
    auto r = StageRunner::of<MaxFuse>();
    EXPECT_EQ(r.params(), d);
  }
  {
    SCOPED_TRACE("map.octomap3d");
    const json d = schemaDefaults(Octomap3DMapper::spec());
    // A pipeline of laser and depth: a cloud input needs cloud_focal and cloud_baseline.
    StageRunner::Options options;
    options.unconnected = {Octomap3DMapper::kCloud.name, Octomap3DMapper::kTf.name};
    auto r = StageRunner::of<Octomap3DMapper>({}, options);
    EXPECT_EQ(r.params(), d);
    const Octomap3DMapper& s = r.as<Octomap3DMapper>();
    const octomap::OcTree& t = *s.tree();
    EXPECT_DOUBLE_EQ(t.getResolution(), d["resolution"].get<double>());
    EXPECT_NEAR(t.getProbHit(), d["prob_hit"].get<double>(), 1e-6);
    EXPECT_NEAR(t.getProbMiss(), d["prob_miss"].get<double>(), 1e-6);
    EXPECT_NEAR(t.getClampingThresMin(), d["clamping_thres_min"].get<double>(), 1e-6);
    EXPECT_NEAR(t.getClampingThresMax(), d["clamping_thres_max"].get<double>(), 1e-6);
    EXPECT_NEAR(t.getOccupancyThres(), d["occupancy_thres"].get<double>(), 1e-6);
    const Octomap3DMapper::StereoOptions& o = s.stereoOptions();
    expectSensorModel(o.model, o.filter, d);
    EXPECT_EQ(o.paper_band, d["stereo_band"] == "paper");
    EXPECT_DOUBLE_EQ(o.floor_clearance, d["floor_clearance"].get<double>());
    EXPECT_DOUBLE_EQ(o.max_range, d["max_range"].get<double>());
    EXPECT_DOUBLE_EQ(o.max_hit_sigma, d["max_hit_sigma"].get<double>());
    EXPECT_DOUBLE_EQ(o.laser_height, d["laser_height"].get<double>());  // until a depth frame
    EXPECT_DOUBLE_EQ(s.laserMaxRange(), d["laser_max_range"].get<double>());
    expectPose(s.laserPose(), d["laser_pose"], "laser_pose");
    EXPECT_EQ(s.laserFrame(), d["laser_frame"].get<std::string>());
    EXPECT_DOUBLE_EQ(s.cloudFocal(), d["cloud_focal"].get<double>());
    EXPECT_DOUBLE_EQ(s.cloudBaseline(), d["cloud_baseline"].get<double>());
    expectRecentScans(s.recentScans(), d);
    EXPECT_EQ(s.publishEvery(), d["publish_every"].get<int>());
  }
  {
    SCOPED_TRACE("map.octomap_project");
    const json d = schemaDefaults(OctomapProject::spec());
    auto r = StageRunner::of<OctomapProject>();
    EXPECT_EQ(r.params(), d);
    const ProjectOptions& o = r.as<OctomapProject>().options();
    EXPECT_DOUBLE_EQ(o.z_min, d["z_min"].get<double>());
    EXPECT_DOUBLE_EQ(o.z_max, d["z_max"].get<double>());
    EXPECT_DOUBLE_EQ(o.min_free_fraction, d["min_free_fraction"].get<double>());
    EXPECT_EQ(o.max_holes, d["max_holes"].get<int>());
    // projectOctree()'s own defaults (ProjectOptions{}) agree.
    const ProjectOptions lib;
    EXPECT_DOUBLE_EQ(lib.z_min, o.z_min);
    EXPECT_DOUBLE_EQ(lib.z_max, o.z_max);
    EXPECT_DOUBLE_EQ(lib.min_free_fraction, o.min_free_fraction);
    EXPECT_EQ(lib.max_holes, o.max_holes);
  }
}

}  // namespace
}  // namespace strata::mapping
