#include "fsrl/untrusted_load.h"

#include "fsrl/error.h"
#include "fsrl/model_file.h"
#include "fsrl/text.h"

namespace fsrl {
namespace {

// The validator names the staged copies it checked; a message names the files as dropped.
std::string as_dropped(std::string message, const StagedFile& file) {
  const std::string copy = escape_text(file.copy_path()), original = escape_text(file.path());
  for (std::size_t at = message.find(copy); at != std::string::npos; at = message.find(copy, at + original.size())) {
    message.replace(at, copy.size(), original);
  }
  return message;
}

}  // namespace

UntrustedModel stage_model(const std::string& model_path, const DeployOptions& options) {
  UntrustedModel m;
  m.file = StagedFile::copy(model_path, kMaxModelFileBytes);
  if (options.trusted_keys) m.signer = options.trusted_keys->verify_beside(*m.file);
  const CheckResult r = check_isolated(m.file->copy_path(), "", false, options.limits);
  if (!r.ok) throw Error(as_dropped(r.message, *m.file));
  m.model = read_model_file(m.file->copy_path());
  return m;
}

std::shared_ptr<const Policy> bind_untrusted(const UntrustedModel& model,
                                             const std::string& plugin_path,
                                             const DeployOptions& options,
                                             std::optional<PublicKey>* plugin_signer) {
  const std::string plugin_file =
      plugin_path.empty() ? BasisPlugin::locate(model.model.basis.kernel) : plugin_path;
  const auto plugin = StagedFile::copy(plugin_file, BasisPlugin::kMaxFileBytes);
  if (options.trusted_keys) {
    const PublicKey signer = options.trusted_keys->verify_beside(*plugin);
    if (plugin_signer) *plugin_signer = signer;
  }
  const CheckResult both = check_isolated(model.file->copy_path(), plugin->copy_path(),
                                          options.allow_kernel_mismatch, options.limits);
  if (!both.ok) throw Error(as_dropped(as_dropped(both.message, *model.file), *plugin));
  Policy::Options policy_options;
  policy_options.allow_kernel_mismatch = options.allow_kernel_mismatch;
  policy_options.max_decision_cost = options.limits.max_decision_cost;
  try {
    return Policy::create(model.model, BasisPlugin::load_staged(*plugin), policy_options);
  } catch (const Error& e) {
    throw Error(escape_text(model.file->path()) + ": " + e.what());
  }
}

std::shared_ptr<const Policy> load_untrusted(const std::string& model_path,
                                             const std::string& plugin_path,
                                             const DeployOptions& options) {
  return bind_untrusted(stage_model(model_path, options), plugin_path, options);
}

std::shared_ptr<const Policy> Policy::load(const std::string& model_path) {
  return load_untrusted(model_path, "");
}

}  // namespace fsrl
