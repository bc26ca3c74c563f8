#include <cstdio>

#include "commands.h"
#include "fsrl/untrusted_load.h"
#include "fsrl/error.h"
#include "fsrl/model_file.h"
#include "fsrl/text.h"

namespace fsrl::cli {

void add_isolation_options(CLI::App* cmd, Isolation& isolation) {
  cmd->add_flag("--in-process", isolation.in_process,
                "read the files in this process, without the validator child (for debugging: a "
                "crafted file can then crash or hang this command)");
  cmd->add_option("--check-timeout-ms", isolation.timeout_ms, "time limit of the validator child")
      ->capture_default_str()
      ->check(CLI::Range(1, 3600000));
  cmd->add_option("--trusted-keys", isolation.trusted_keys,
                  "folder of public keys (*.pub, from keygen): refuse a model or plugin without a "
                  "valid signature FILE.sig from one of them")
      ->check(CLI::ExistingDirectory);
}

DeployOptions deploy_options(const Isolation& isolation, bool allow_kernel_mismatch) {
  DeployOptions options;
  options.allow_kernel_mismatch = allow_kernel_mismatch;
  options.limits.timeout = std::chrono::milliseconds(isolation.timeout_ms);
  if (!isolation.trusted_keys.empty()) {
    if (isolation.in_process) throw Error("--trusted-keys checks the staged copies of the isolated path: drop --in-process");
    options.trusted_keys = TrustedKeys::load_folder(isolation.trusted_keys);
  }
  return options;
}

void print_error(const char* what, const std::string& message) {
  std::fprintf(stderr, "%s: %s\n", what, escape_text(message, 4096).c_str());
}

std::shared_ptr<const BasisPlugin> resolve_plugin(const std::string& option, const Model& model) {
  if (option.empty()) return BasisPlugin::find(model.basis.kernel);
  if (option.find('/') != std::string::npos) return BasisPlugin::load(option);
  return BasisPlugin::find(option);
}

std::shared_ptr<const Policy> load_policy(const std::string& model_path,
                                          const std::string& plugin_option,
                                          bool allow_kernel_mismatch, const Isolation& isolation) {
  const DeployOptions options = deploy_options(isolation, allow_kernel_mismatch);
  if (!isolation.in_process) {
    const std::string plugin = plugin_option.empty() || plugin_option.find('/') != std::string::npos
                                   ? plugin_option
                                   : BasisPlugin::locate(plugin_option);
    return load_untrusted(model_path, plugin, options);
  }
  Model model = read_model_file(model_path);
  auto plugin = resolve_plugin(plugin_option, model);
  Policy::Options policy_options;
  policy_options.allow_kernel_mismatch = allow_kernel_mismatch;
  try {
    return Policy::create(std::move(model), std::move(plugin), policy_options);
  } catch (const Error& e) {
    throw Error(model_path + ": " + e.what());
  }
}

}  // namespace fsrl::cli
