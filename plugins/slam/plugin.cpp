// The "slam" plugin: scan matchers that estimate the robot's pose at every laser scan.
#include "strata/plugin.h"

#include "scan_matching_stage.h"
#include "strata_slam_schemas.h"

namespace strata::slam {

namespace {
std::vector<PortSpec> inputs() {
  return {
      {"scan", msg::LaserScan::kTypeName, true, "laser scans to match"},
      {"odom", msg::Odometry::kTypeName, true, "wheel odometry: the motion prior"},
  };
}
std::vector<PortSpec> outputs() {
  return {{"pose", msg::Pose2D::kTypeName, true,
           "robot pose in frame map, one per scan, stamped with the scan's stamp"}};
}
}  // namespace

StageSpec CorrelativeStage::spec() {
  StageSpec s;
  s.type = "slam.correlative";
  s.summary =
      "Real-time correlative scan matching (Olson 2009) against a local map of recent scans";
  s.inputs = inputs();
  s.outputs = outputs();
  s.params_schema = strata_schemas::slam_correlative;
  return s;
}

StageSpec IcpStage::spec() {
  StageSpec s;
  s.type = "slam.icp";
  s.summary = "Point-to-line ICP against a local map of recent scans, seeded by odometry";
  s.inputs = inputs();
  s.outputs = outputs();
  s.params_schema = strata_schemas::slam_icp;
  return s;
}

}  // namespace strata::slam

STRATA_PLUGIN("slam", "0.1.0", strata::slam::CorrelativeStage, strata::slam::IcpStage)
