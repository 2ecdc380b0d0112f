// The shared main() of Strata's command-line tools that `strata` runs as subcommands, as git runs
// git-foo: `strata sim ...` executes `strata-sim sim ...` from the directory of the `strata`
// binary. Each tool keeps the `strata` conventions: exit 0 ok, 1 a runtime failure, 2 bad input
// (strata::InputError, a flag CLI11 refuses), one "strata: error: ..." line on stderr.
#pragma once

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <cstring>
#include <exception>
#include <functional>
#include <string>
#include <vector>

#include "strata/error.h"

namespace strata::tools {

// Parses argv with `app` (the tool's one subcommand declared on it) and calls run(). The
// subcommand's name may be left out when the tool runs on its own (`strata-sim SCENE OUT`).
inline int toolMain(int argc, char** argv, CLI::App& app, const std::string& command,
                    const std::function<int()>& run) {
  std::vector<std::string> args;
  for (int i = argc - 1; i >= 1; --i) args.emplace_back(argv[i]);  // CLI11 wants them reversed
  if (args.empty() || args.back() != command) args.emplace_back(command);
  app.require_subcommand(1);
  try {
    app.parse(args);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  try {
    return run();
  } catch (const strata::InputError& e) {
    std::fprintf(stderr, "strata: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "strata: error: %s\n", e.what());
    return 1;
  }
}

}  // namespace strata::tools
