// The "drivers" plugin: stages that bring recorded sensor data into a pipeline.
#include "strata/plugin.h"

#include "carmen_driver.h"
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

}  // namespace strata::drivers

STRATA_PLUGIN("drivers", "0.1.0", strata::drivers::CarmenDriver)
