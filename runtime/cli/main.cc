// fsrl-runtime: the deployable runtime's command line.
#include <CLI/CLI.hpp>

#include "commands.h"
#include "fsrl/version.h"

int main(int argc, char** argv) {
  CLI::App app{
      "fsrl-runtime: inspect, validate and run fsrl policy models (HDF5) with basis plugins.\n"
      "Plugins are found on $FSRL_PLUGIN_PATH, then beside the runtime library."};
  app.set_version_flag("--version", std::string("fsrl-runtime ") + fsrl::version());
  app.set_help_all_flag("--help-all", "Print the help of every subcommand and exit (the man page's text)");
  app.require_subcommand(1);
  int exit_code = fsrl::cli::kExitOk;
  fsrl::cli::add_inspect(app, exit_code);
  fsrl::cli::add_check(app, exit_code);
  fsrl::cli::add_decide(app, exit_code);
  fsrl::cli::add_make_model(app, exit_code);
  fsrl::cli::add_serve(app, exit_code);
  fsrl::cli::add_signing(app, exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : fsrl::cli::kExitUsage;
  }
  return exit_code;
}
