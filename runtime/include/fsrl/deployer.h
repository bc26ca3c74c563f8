#pragma once
/// @file
/// Deploying while serving: a Deployer holds the served policy in a PolicySlot and deploys the
/// models (`*.h5`) and plugins (`libfsrl_basis_<kernel>.so`) that are dropped into watched
/// folders, each by content (untrusted_load.h: staged once, its signature verified when trusted keys
/// are set, checked in the validator child, loaded from the checked copy) and published only if
/// it passes. A refused file is logged and counted; the previous version keeps serving.
/// `fsrl-runtime serve` is a front end of this class; robot code that embeds the runtime gets
/// the same guarantees (C API: fsrl_deployer_* in fsrl.h).
///
/// Watching (inotify): a file counts when it is closed after writing or renamed into a folder;
/// names starting with '.' are ignored (the temporaries of atomic writes). Events queued while
/// a check runs are coalesced: a name handled once, for what it holds then, in the order of its
/// last event. A plugin drop rebinds the model the deployer holds in memory (its staged copy),
/// never what the model's path holds now. With trusted keys, a signature `X.sig` dropped after
/// its artefact `X` deploys `X`.
///
/// Trusted keys are read from their folder at every deploy: a key removed from it signs nothing
/// from then on, one added does. The folder is watched too: when a key that signed what serves
/// leaves it, an error line says so and status().signer_retired is set; that version keeps
/// serving (a robot must not stop deciding) until a file signed by a key the folder holds is
/// deployed, and a plugin can no longer be bound to that model.
///
/// A watched folder that is removed or moved away is said in an error line; it is looked for
/// every 0.5 s and watched again when it is back (an info line), files already in it then are
/// not deployed (drop them again).
///
/// Thread safety: slot().decide() from any number of threads, one PolicySlot::Reader each;
/// status(), deploy_model() and deploy_plugin() from any thread (deploys are serialised). The
/// log callback is called by one thread at a time, in order, with no lock of the deployer held:
/// it may call status(), deploy_model() and deploy_plugin() (their lines follow in order).
/// Real-time safety: deciding through slot() is (policy_slot.h); nothing else here is.
/// Exceptions: the constructor throws Error; nothing a dropped file does reaches the caller.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "fsrl/untrusted_load.h"
#include "fsrl/policy_slot.h"
#include "fsrl/export.h"

namespace fsrl {

enum class LogLevel { kInfo = 0, kWarning = 1, kError = 2 };

struct DeployerOptions {
  std::string models_dir;   ///< folder watched for models; empty: none
  std::string plugins_dir;  ///< folder watched for plugins; empty: none (installed plugins)
  DeployOptions deploy;     ///< kernel mismatch, isolation limits, trusted keys
  std::size_t max_readers = 4;  ///< PolicySlot readers (deciding threads) alive at once
  /// Receives one line per event, already escaped to clean text (fsrl/text.h), without a
  /// newline. Empty: no logging. Must not throw (a throw is swallowed).
  std::function<void(LogLevel, const std::string&)> log;
};

/// What is deployed, and what was refused: one consistent record (the fields of one deploy are
/// updated together; slot() may already serve a version that status() reports a moment later).
struct DeploymentStatus {
  std::string model;   ///< the deployed model's path as dropped
  std::string plugin;  ///< the deployed plugin's path as dropped; empty: the installed one
  std::string kernel;
  std::uint64_t version = 0;  ///< of the snapshot now served (1: the initial one)
  long accepted = 0;          ///< deploys published after the initial one
  long refused = 0;
  std::string last_refusal;   ///< the reason, clean text; empty if none
  /// With trusted keys: a key that signed what serves has left the trusted folder (or the folder
  /// cannot be read). It keeps serving; the next deploy needs a key the folder holds.
  bool signer_retired = false;
};

class FSRL_API Deployer {
 public:
  /// Deploys `model_path` (with the dropped plugin of its kernel if the plugins folder has one)
  /// as version 1, then starts watching the folders.
  /// @throws Error if the model cannot be deployed or a folder cannot be watched.
  Deployer(const std::string& model_path, DeployerOptions options);
  /// Stops the watcher (waits for a check in progress, at most its time limit).
  /// Precondition: no Reader of slot() is alive.
  ~Deployer();
  Deployer(const Deployer&) = delete;
  Deployer& operator=(const Deployer&) = delete;

  /// The slot to decide through.
  PolicySlot& slot();
  DeploymentStatus status() const;

  /// Deploys one file now, exactly as a drop would: true if it was published, false if refused
  /// (logged and counted; the reason, clean text, in `why` if not null). deploy_plugin needs a
  /// file named libfsrl_basis_<kernel>.so.
  bool deploy_model(const std::string& path, std::string* why = nullptr);
  bool deploy_plugin(const std::string& path, std::string* why = nullptr);

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

/// True for `libfsrl_basis_<kernel>.so` with a non-empty kernel; `kernel` receives it.
FSRL_API bool is_plugin_file_name(const std::string& name, std::string* kernel = nullptr);

}  // namespace fsrl
