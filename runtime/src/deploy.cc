#include "fsrl/deploy.h"

#include "fsrl/error.h"
#include "fsrl/model_file.h"

namespace fsrl {

std::shared_ptr<const Policy> load_untrusted(const std::string& model_path,
                                             const std::string& plugin_path,
                                             const DeployOptions& options) {
  // The kernel of an installed plugin is only known from the model: check the model alone
  // first, then read its kernel name.
  std::string plugin = plugin_path;
  if (plugin.empty()) {
    const CheckResult model_only = check_isolated(model_path, "", false, options.limits);
    if (!model_only.ok) throw Error(model_only.message);
    plugin = BasisPlugin::locate(read_model_file(model_path).basis.kernel);
  }
  const CheckResult both =
      check_isolated(model_path, plugin, options.allow_kernel_mismatch, options.limits);
  if (!both.ok) throw Error(both.message);
  Model model = read_model_file(model_path);
  auto basis = BasisPlugin::load_fresh(plugin);
  Policy::Options policy_options;
  policy_options.allow_kernel_mismatch = options.allow_kernel_mismatch;
  try {
    return Policy::create(std::move(model), std::move(basis), policy_options);
  } catch (const Error& e) {
    throw Error(model_path + ": " + e.what());
  }
}

}  // namespace fsrl
