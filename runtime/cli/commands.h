#pragma once
// Subcommands of fsrl-runtime. Each registers itself on the app and returns the exit code
// through the function it installs.

#include <CLI/CLI.hpp>

#include <memory>
#include <string>

#include "fsrl/basis_plugin.h"
#include "fsrl/untrusted_load.h"
#include "fsrl/model.h"
#include "fsrl/policy.h"

namespace fsrl::cli {

// Exit codes that scripts can trust.
inline constexpr int kExitOk = 0;
inline constexpr int kExitInvalid = 1;  // the input (model, plugin, state) is invalid
inline constexpr int kExitUsage = 2;    // wrong command line

// Prints "<what>: <message>" on stderr, the message escaped to one line (fsrl/text.h): file
// names and messages come from outside.
void print_error(const char* what, const std::string& message);

void add_inspect(CLI::App& app, int& exit_code);
void add_check(CLI::App& app, int& exit_code);
void add_decide(CLI::App& app, int& exit_code);
void add_make_model(CLI::App& app, int& exit_code);
void add_serve(CLI::App& app, int& exit_code);
void add_signing(CLI::App& app, int& exit_code);  // keygen, sign, verify

// --plugin: a plugin file (contains '/') or a kernel name; empty: the model's kernel.
std::shared_ptr<const BasisPlugin> resolve_plugin(const std::string& option, const Model& model);
// Loads the model and binds it to the --plugin choice (a different kernel needs
// --allow-kernel-mismatch): by default checked in the validator child first and loaded from
// the staged copy it checked (fsrl/untrusted_load.h), so a file that crashes libhdf5 or a plugin that
// crashes or hangs is a message, not a signal; `in_process` (--in-process, for debugging) reads
// the files here directly. @throws Error
struct Isolation {
  bool in_process = false;   // --in-process
  int timeout_ms = 10000;    // --check-timeout-ms
  std::string trusted_keys;  // --trusted-keys: a folder of public keys; empty: no signatures
};
// The options of the isolated path. @throws Error if the trusted keys cannot be read, or are
// combined with --in-process (signatures are checked on the staged copies of that path).
DeployOptions deploy_options(const Isolation& isolation, bool allow_kernel_mismatch);
std::shared_ptr<const Policy> load_policy(const std::string& model_path,
                                          const std::string& plugin_option,
                                          bool allow_kernel_mismatch, const Isolation& isolation);
// Adds --in-process, --check-timeout-ms and --trusted-keys to `cmd`.
void add_isolation_options(CLI::App* cmd, Isolation& isolation);

}  // namespace fsrl::cli
