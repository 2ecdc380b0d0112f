// A shared library that is not a Strata plugin: it exports a function but no
// strata_plugin_descriptor. The loader must refuse it without loading it (the
// static constructor would abort the test otherwise).
#include <cstdlib>

namespace {
struct AbortOnLoad {
  AbortOnLoad() { std::abort(); }
};
const AbortOnLoad abort_on_load;
}  // namespace

extern "C" __attribute__((visibility("default"))) int not_a_plugin_answer() { return 42; }
