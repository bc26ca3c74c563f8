#pragma once
/// @file
/// Loading models and plugins that arrive from elsewhere into a process that serves decisions,
/// by content, not by path.
///
/// Each file is staged once (fsrl/staged_file.h: opened without following links, a regular
/// file within a size limit, copied into this process's private folder); the validator child
/// (isolated_check.h) checks that copy, where a file that crashes or hangs libhdf5, or a plugin
/// that crashes, hangs or exits in its self-test, is refused; only then is the same copy read
/// here. Nothing is read again by its original path, so a file swapped in after the check is
/// never what runs. The result is ready to publish in a PolicySlot.
///
/// Thread safety: callable from any thread. Not real-time safe: call it off the decision path.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "fsrl/isolated_check.h"
#include "fsrl/model_file.h"
#include "fsrl/policy.h"
#include "fsrl/signature.h"
#include "fsrl/staged_file.h"
#include "fsrl/export.h"

namespace fsrl {

struct DeployOptions {
  /// Accept a plugin whose kernel differs from the one the model was trained with.
  bool allow_kernel_mismatch = false;
  IsolationLimits limits;
  /// If set, every model and plugin needs a valid signature beside it (`FILE.sig`) from one of
  /// these keys, checked on the staged copy before anything parses or loads it (signature.h).
  /// Installed plugins too.
  std::shared_ptr<const TrustedKeys> trusted_keys;
};

/// A model checked in the validator child and read here from the same staged copy, which it
/// keeps (a plugin dropped later is checked against these bytes, not the model's path).
struct UntrustedModel {
  std::shared_ptr<const StagedFile> file;
  Model model;
  std::optional<PublicKey> signer;  ///< the key that signed it, with trusted keys
};

/// Stages `model_path`, verifies its signature (with trusted keys), checks it alone in the
/// child, reads the copy.
/// @throws Error with the reason (the validator's message, a crash, a timeout).
FSRL_API UntrustedModel stage_model(const std::string& model_path, const DeployOptions& options = {});

/// Binds a staged model to a plugin: `plugin_path` is staged, its signature verified (with
/// trusted keys), and checked in the child with the
/// model's copy (golden examples recomputed there), then loaded from its copy; empty: the
/// installed plugin of the model's kernel (found on the plugin path; installed plugins are
/// trusted, but checked all the same). With trusted keys, `plugin_signer` (if not null)
/// receives the key that signed the plugin. @throws Error with the reason.
FSRL_API std::shared_ptr<const Policy> bind_untrusted(const UntrustedModel& model,
                                             const std::string& plugin_path,
                                             const DeployOptions& options = {},
                                             std::optional<PublicKey>* plugin_signer = nullptr);

/// stage_model() then bind_untrusted().
FSRL_API std::shared_ptr<const Policy> load_untrusted(const std::string& model_path,
                                             const std::string& plugin_path,
                                             const DeployOptions& options = {});

}  // namespace fsrl
