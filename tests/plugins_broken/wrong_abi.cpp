// A plugin built for another plugin ABI (STRATA_PLUGIN_ABI_VERSION=99 on the
// command line). The loader must refuse it from its ELF marker section alone:
// if any of its code ran, the static constructor below would abort the test.
#include <cstdlib>

#include "strata/plugin.h"

namespace {

struct AbortOnLoad {
  AbortOnLoad() { std::abort(); }
};
const AbortOnLoad abort_on_load;

class Never : public strata::Stage {
 public:
  static strata::StageSpec spec() {
    strata::StageSpec s;
    s.type = "broken.wrong_abi";
    return s;
  }
};

}  // namespace

STRATA_PLUGIN("wrong_abi", "0.0.0", Never)
