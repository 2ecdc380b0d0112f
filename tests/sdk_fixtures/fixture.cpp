// One stage type per fixture library (STRATA_FIXTURE_TYPE names it), built against the
// installed SDK like a third-party plugin, each broken in the one way its CMake target says.
// The loader must refuse each where it can tell, name it, and let every other command go on.
#include <cstdlib>

#include "strata/messages.h"
#include "strata/plugin.h"

#ifdef STRATA_FIXTURE_SCHEMA_HEADER
#include STRATA_FIXTURE_SCHEMA_HEADER
#endif

namespace {

#ifdef STRATA_FIXTURE_ABORT_ON_LOAD
// Aborts whenever `strata` loads the library; the build step that stores the manifest sets
// STRATA_PLUGIN_MANIFEST, as a library that works on its build machine and not on the robot.
struct AbortOnLoad {
  AbortOnLoad() {
    if (std::getenv("STRATA_PLUGIN_MANIFEST") == nullptr) std::abort();
  }
};
const AbortOnLoad abort_on_load;
#endif

class FixtureSource : public strata::Source {
 public:
  static strata::StageSpec spec() {
    strata::StageSpec s;
    s.type = STRATA_FIXTURE_TYPE;
    s.summary = "a loader test fixture (never usable)";
    s.outputs = {{"odom", strata::msg::Odometry::kTypeName, true, "nothing"}};
#ifdef STRATA_FIXTURE_SCHEMA
    s.params_schema = STRATA_FIXTURE_SCHEMA;
#endif
    return s;
  }
  void configure(strata::StageContext& ctx) override { out_ = ctx.output<strata::msg::Odometry>("odom"); }
  bool produce() override { return false; }

 private:
  strata::OutputPort<strata::msg::Odometry> out_;
};

}  // namespace

STRATA_PLUGIN("fixture", "0.0.0", FixtureSource)
