#include <cstdio>

#include "commands.h"
#include "fsrl/error.h"
#include "fsrl/model_file.h"
#include "fsrl/text.h"

namespace fsrl::cli {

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
                                          bool allow_kernel_mismatch) {
  Model model = read_model_file(model_path);
  auto plugin = resolve_plugin(plugin_option, model);
  Policy::Options options;
  options.allow_kernel_mismatch = allow_kernel_mismatch;
  try {
    return Policy::create(std::move(model), std::move(plugin), options);
  } catch (const Error& e) {
    throw Error(model_path + ": " + e.what());
  }
}

}  // namespace fsrl::cli
