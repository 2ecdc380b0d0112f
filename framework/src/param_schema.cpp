#include "param_schema.h"
