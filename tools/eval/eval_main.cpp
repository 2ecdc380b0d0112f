// strata-eval: `strata eval ...` (eval_command.h), its own executable beside `strata`.
#include "eval_command.h"
#include "tool_main.h"

int main(int argc, char** argv) {
  CLI::App app{"strata eval: score a result against ground truth"};
  app.name("strata");
  strata::cli::EvalArgs args;
  strata::cli::addEvalCommand(app, args);
  return strata::tools::toolMain(argc, argv, app, "eval",
                                 [&] { return strata::cli::runEval(args); });
}
