// The "drivers" plugin: stages that bring recorded sensor data into a pipeline.
#include "strata/plugin.h"

#include "carmen_driver.h"
#include "dataset_driver.h"
#include "rosbag_driver.h"
#include "stereo_sequence_driver.h"
#include "strata_drivers_schemas.h"

namespace strata::drivers {

StageSpec CarmenDriver::spec() {
  StageSpec s;
  s.type = "driver.carmen";
  s.summary = "Plays a CARMEN log (.clf/.log, plain or gzip) as laser scans and odometry";
  s.outputs = {
      {"scan", msg::LaserScan::kTypeName, true, "one laser stream of the log (param laser)"},
      {"odom", msg::Odometry::kTypeName, true, "wheel odometry from ODOM lines"},
  };
  s.params_schema = strata_schemas::driver_carmen;
  return s;
}

StageSpec RosbagDriver::spec() {
  StageSpec s;
  s.type = "driver.rosbag";
  s.summary = "Plays a ROS1 bag (2.0; none/bz2/lz4 chunks) in bag order: scans, odometry, images, tf";
  s.outputs = {
      {"scan", msg::LaserScan::kTypeName, true, "sensor_msgs/LaserScan of scan_topic"},
      {"odom", msg::Odometry::kTypeName, true,
       "nav_msgs/Odometry of odom_topic, or odom_frame -> base_frame from tf (odom_from_tf)"},
      {"image", msg::CameraImage::kTypeName, true,
       "sensor_msgs/Image and CompressedImage of image_topics"},
      {"tf", msg::Transform::kTypeName, false, "each transform of tf_topic"},
  };
  s.params_schema = strata_schemas::driver_rosbag;
  return s;
}

StageSpec StereoSequenceDriver::spec() {
  StageSpec s;
  s.type = "driver.stereo_sequence";
  s.summary = "Plays a stereo sequence folder (times.txt, NNNNNN_left/right.png, calibration.yaml)";
  s.outputs = {
      {"stereo", msg::StereoFrame::kTypeName, true,
       "rectified pairs (mono8, or bgr8 with color) with their calibration"},
  };
  s.params_schema = strata_schemas::driver_stereo_sequence;
  return s;
}

StageSpec DatasetDriver::spec() {
  StageSpec s;
  s.type = "driver.dataset";
  s.summary =
      "Plays a dataset folder: scans, odometry, stereo frames and true poses in stamp order";
  s.outputs = {
      {"scan", msg::LaserScan::kTypeName, true,
       "laser scans from scan.clf (param laser) or scan.bag (/scan)"},
      {"odom", msg::Odometry::kTypeName, true, "wheel odometry from scan.clf or scan.bag (/odom)"},
      {"stereo", msg::StereoFrame::kTypeName, true,
       "stereo/ frames (mono8) with calibration.yaml; silent without stereo/"},
      {"truth", msg::Pose2D::kTypeName, true,
       "true poses from trajectory.txt (frame map); silent without it"},
  };
  s.params_schema = strata_schemas::driver_dataset;
  return s;
}

}  // namespace strata::drivers

STRATA_PLUGIN("drivers", "0.1.0", strata::drivers::CarmenDriver,
              strata::drivers::StereoSequenceDriver, strata::drivers::DatasetDriver,
              strata::drivers::RosbagDriver)
