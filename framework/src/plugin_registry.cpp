#include "plugin_registry.h"
