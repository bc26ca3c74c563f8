#pragma once
/// @file
/// A Lua 5.3 state for untrusted scenario scripts (docs/scenario-api.md, "Sandbox").
///
/// What a script sees: an allow-list of globals (no io, os, package, require, debug, dofile,
/// loadfile, collectgarbage, string.dump, math.random; `load` of text only, into the sandbox);
/// reading or writing any other global is an error. `import "name"` loads `name.lua` from the
/// scenario's own folder (a module shared by scenarios), once.
///
/// Limits per host call (call()): a budget of Lua VM instructions and a wall-clock limit, both
/// enforced by a count hook that `pcall`, `xpcall` and `coroutine.resume` cannot swallow (once a
/// limit is hit, every protected call re-raises it until the host's call returns); a memory cap
/// for the whole state (a custom allocator). A C function of the string library (pattern
/// matching) that runs past the wall-clock limit cannot be interrupted safely: a watchdog thread
/// ends the process with exit code kWatchdogExitCode and a message naming the script (every
/// file fsrl writes is written atomically, so the last checkpoint stays intact).
///
/// Thread safety: one Sandbox per thread. Not real-time.

#include <atomic>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>

struct lua_State;

namespace fsrl::trainer {

/// A script failed: the message names the file and line and, for runtime errors, carries a
/// Lua traceback.
class ScriptError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct SandboxLimits {
  std::size_t memory_bytes = std::size_t{64} << 20;  ///< whole Lua state
  std::uint64_t instructions = 20'000'000;            ///< Lua VM instructions per host call
  double seconds = 2.0;                               ///< wall clock per host call
};

/// Exit code of a process whose script was stuck in a C function past the wall-clock limit.
inline constexpr int kWatchdogExitCode = 3;

class Sandbox {
 public:
  /// `folder`: where import() finds modules. @throws ScriptError if Lua cannot start.
  Sandbox(std::string folder, const SandboxLimits& limits);
  ~Sandbox();
  Sandbox(const Sandbox&) = delete;
  Sandbox& operator=(const Sandbox&) = delete;

  lua_State* state() const { return L_; }
  const SandboxLimits& limits() const { return limits_; }

  /// Loads `path` (text only) into the sandbox and runs it under the limits.
  /// @throws ScriptError (syntax error, runtime error, a limit) naming file and line.
  void run_file(const std::string& path);

  /// Calls the function below its `nargs` arguments on the stack under the limits, leaving
  /// exactly `nresults` results (Lua's adjustment rules). `what` names the call in errors.
  /// @throws ScriptError with the script's file, line and traceback.
  void call(const char* what, int nargs, int nresults);

  /// The sandbox environment table, pushed onto the stack.
  void push_env() const;

  /// Bytes the Lua state holds now.
  std::size_t memory_used() const;

  /// Bytes of every file run or imported so far, in order (for the scenario's hash).
  const std::string& sources() const { return sources_; }

  struct State;  ///< limits bookkeeping, reachable from Lua callbacks

 private:
  void load_file(const std::string& path, const char* mode);
  static int import(lua_State* L);
  std::string folder_;
  SandboxLimits limits_;
  std::unique_ptr<State> state_;
  lua_State* L_ = nullptr;
  std::string sources_;
};

}  // namespace fsrl::trainer
