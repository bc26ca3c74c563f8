// fsrl-runtime check: exit 0 if the model is valid and its plugin reproduces its golden examples.
#include <cstdio>

#include "commands.h"
#include "fsrl/error.h"
#include "fsrl/text.h"

namespace fsrl::cli {

void add_check(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand(
      "check", "Validate a model file and its basis plugin (golden examples included). Exit code "
               "0: valid, 1: invalid.");
  auto model = std::make_shared<std::string>();
  auto plugin = std::make_shared<std::string>();
  auto mismatch = std::make_shared<bool>(false);
  auto quiet = std::make_shared<bool>(false);
  auto isolation = std::make_shared<Isolation>();
  cmd->add_option("model", *model, "model file (.h5)")->required();
  cmd->add_option("--plugin", *plugin, "plugin file or kernel name (default: the model's kernel)");
  cmd->add_flag("--allow-kernel-mismatch", *mismatch,
                "accept a plugin whose kernel differs from the model's (golden check skipped)");
  cmd->add_flag("-q,--quiet", *quiet, "print nothing on success");
  add_isolation_options(cmd, *isolation);
  cmd->callback([=, &exit_code] {
    try {
      const auto policy = load_policy(*model, *plugin, *mismatch, *isolation);
      if (!*quiet) {
        std::size_t features = 0;
        for (std::size_t v = 0; v < policy->num_views(); ++v) {
          features += policy->view(v).features().num_features();
        }
        std::printf("valid: %s (%zu features, %zu agents, kernel '%s' from %s)\n",
                    escape_text(*model).c_str(), features, policy->num_agents(),
                    policy->plugin().name().c_str(), escape_text(policy->plugin().path()).c_str());
      }
      exit_code = kExitOk;
    } catch (const Error& e) {
      print_error("invalid", e.what());
      exit_code = kExitInvalid;
    }
  });
}

}  // namespace fsrl::cli
