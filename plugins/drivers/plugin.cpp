// The "drivers" plugin: stages that bring recorded sensor data into a pipeline. Each stage's
// spec() sits beside its class.
#include "strata/plugin.h"

#include "carmen_driver.h"
#include "dataset_driver.h"
#include "rosbag_driver.h"
#include "stereo_sequence_driver.h"

STRATA_PLUGIN("drivers", "0.1.0", strata::drivers::CarmenDriver,
              strata::drivers::StereoSequenceDriver, strata::drivers::DatasetDriver,
              strata::drivers::RosbagDriver)
