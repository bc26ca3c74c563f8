#pragma once
/// @file
/// Checking untrusted files in a child process. libhdf5 can crash, hang or abort on a crafted
/// file (its own SECURITY.md says so), and a plugin's code can do anything: neither may take
/// down a process that is serving decisions. The validator program (`fsrl-validate`) reads and
/// validates the files under a time limit and a memory cap; a crash, hang or abort there is a
/// clean rejection here.
///
/// Thread safety: may be called from any thread. Not real-time safe (spawns a process).

#include <chrono>
#include <cstddef>
#include <string>
#include "fsrl/export.h"

namespace fsrl {

struct IsolationLimits {
  std::chrono::milliseconds timeout{10000};         ///< wall clock for the whole check
  /// Address-space cap of the child: 4 GiB, or 2 GiB where size_t has 32 bits (i686).
  std::size_t memory_bytes = std::size_t{1} << (sizeof(std::size_t) > 4 ? 32 : 31);
  /// The decision cost budget the child binds with (Policy::Options::max_decision_cost).
  std::size_t max_decision_cost = std::size_t{1} << 25;
};

struct CheckResult {
  bool ok = false;
  std::string message;  ///< why not (the validator's message, or how it died)
};

/// The validator program: $FSRL_VALIDATOR if set, else `fsrl/fsrl-validate` beside the runtime
/// library (build and install trees alike).
FSRL_API std::string validator_path();

/// Runs the validator in a child process on `model_path` (read and validate the file) and/or
/// `plugin_path` (load and self-test the plugin); with both, also binds them and recomputes the
/// golden examples. Either path may be empty. Never throws for bad input: a bad file, a crash
/// (signal), an abort or a timeout all come back as ok = false with a message naming the file.
FSRL_API CheckResult check_isolated(const std::string& model_path, const std::string& plugin_path,
                           bool allow_kernel_mismatch, const IsolationLimits& limits = {});

}  // namespace fsrl
