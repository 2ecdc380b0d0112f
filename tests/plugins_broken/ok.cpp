// A valid plugin next to the broken ones: it must load although they are refused.
#include "strata/plugin.h"

namespace {

class Ok : public strata::Stage {
 public:
  static strata::StageSpec spec() {
    strata::StageSpec s;
    s.type = "broken_dir.ok";
    s.summary = "Loads although its neighbours are refused";
    return s;
  }
};

}  // namespace

STRATA_PLUGIN("broken_dir", "0.1.0", Ok)
