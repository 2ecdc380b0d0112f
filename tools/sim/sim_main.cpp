// strata-sim: `strata sim SCENE OUT_DIR` (sim_command.h), its own executable so that the
// runtime binary links neither OpenCV nor the simulator.
#include <unistd.h>

#include "sim_command.h"
#include "tool_main.h"

int main(int argc, char** argv) {
  CLI::App app{"strata sim: render a dataset folder from a scene file"};
  app.name("strata");
  strata::cli::SimArgs args;
  auto* sim = app.add_subcommand("sim", "render a dataset folder from a scene file");
  sim->add_option("SCENE", args.scene, "scene YAML file, e.g. scenes/paper_room.yaml")->required();
  sim->add_option("OUT_DIR", args.out_dir, "dataset folder to write")->required();
  sim->add_option("--seed", args.seed, "override the scene's seed");
  sim->add_option("--set", args.sets,
                  "override a scene value by its dotted key, the value read as YAML, e.g. "
                  "--set robot.laser.step_deg=0.25 --set robot.laser.rate_hz=40 (checked like "
                  "the file; recorded as comments in OUT_DIR/scene.yaml); repeatable")
      ->type_name("KEY=VALUE")
      ->allow_extra_args(false);
  sim->add_flag("--force", args.force, "replace OUT_DIR even if it is not sim output");
  return strata::tools::toolMain(argc, argv, app, "sim", [&] {
    args.progress = isatty(STDERR_FILENO);
    return strata::cli::runSim(args);
  });
}
