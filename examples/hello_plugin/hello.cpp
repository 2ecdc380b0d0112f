// The plugin's one symbol: its name, version and stage classes (strata/plugin.h).
#include "hello.h"
#include "strata/plugin.h"

STRATA_PLUGIN("hello", "0.1.0", hello::PoseOffset)
