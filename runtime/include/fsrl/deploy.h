#pragma once
/// @file
/// Loading models and plugins that arrive from elsewhere into a process that serves decisions.
///
/// load_untrusted() first checks the files in a child process (isolated_check.h): a file that
/// crashes or hangs libhdf5, or a plugin that crashes or hangs in its self-test, is rejected
/// there. Only then are they loaded here: the plugin from a private copy (its current content,
/// whatever an earlier load of the same path mapped), the model bound to it with the golden
/// examples recomputed. The result is ready to publish in a PolicySlot.
///
/// Thread safety: callable from any thread. Not real-time safe: call it off the decision path.

#include <memory>
#include <string>

#include "fsrl/isolated_check.h"
#include "fsrl/policy.h"

namespace fsrl {

struct DeployOptions {
  /// Accept a plugin whose kernel differs from the one the model was trained with.
  bool allow_kernel_mismatch = false;
  IsolationLimits limits;
};

/// @param plugin_path a plugin file, or empty to use the installed plugin of the model's kernel
///        (found on the plugin path; installed plugins are trusted, but checked all the same).
/// @throws Error with the reason (the validator's message, a crash, a timeout).
std::shared_ptr<const Policy> load_untrusted(const std::string& model_path,
                                             const std::string& plugin_path,
                                             const DeployOptions& options = {});

}  // namespace fsrl
