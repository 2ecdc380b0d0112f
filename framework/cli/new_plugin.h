// `strata new-plugin TYPE DIR`: writes an out-of-tree plugin project with one stage type, its
// schema, a unit test (StageRunner) and a pipeline, that builds against the installed SDK:
//   strata new-plugin acme.inflate acme && cmake -S acme -B acme/build -DCMAKE_PREFIX_PATH=...
//   cmake --build acme/build && ctest --test-dir acme/build
#pragma once

#include <string>

namespace strata::cli {

struct NewPluginArgs {
  std::string type;  // family.name, the family the plugin's own prefix
  std::string dir;
};

// Exit code: 0 written, 2 a bad type name (or one of Strata's own families) or a DIR that
// exists and is not empty.
int runNewPlugin(const NewPluginArgs& args);

}  // namespace strata::cli
