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
/// for the whole state (a custom allocator). A watchdog thread per sandbox watches every call:
/// past the wall-clock limit it makes the very next VM instruction stop the call (a count hook
/// of 1), so a call overruns its limit by at most the watchdog's 10 ms period plus one
/// instruction or one C function. C functions
/// that loop on sizes the script controls are bounded up front (string.rep, the table library:
/// lengths over memory_bytes / 16, more elements than the cap could hold, are refused); pattern
/// matching (string.find, match, gmatch, gsub) is the sandbox's own, each matcher step counted
/// as an instruction, so the limits stop a backtracking pattern. A call
/// still running kWatchdogGraceSeconds past its limit (a C function that cannot be interrupted:
/// the compiler, a host function) is reported to SandboxLimits::on_stuck with exit code
/// kWatchdogExitCode and a message naming the script and the function; the command-line tools
/// end the process there (every file fsrl writes is written atomically, so the last checkpoint
/// stays intact). When `stop` is set, a running call is interrupted within kStopSeconds
/// (Interrupted); one stuck in C kStopExitSeconds after the stop is reported with
/// kInterruptExitCode. The library itself never ends the process.
///
/// Host functions a script can reach check their arguments (stack space, integer ranges, sizes)
/// and read script data with raw accesses only; the host's own accesses to script-visible tables
/// are raw and never refused by the memory cap (HostScope), so no error can reach Lua's panic
/// handler short of the process running out of memory. Output of `print` is escaped, cut at
/// kPrintCallBytes per call and kPrintEpisodeBytes per episode (new_episode()).
///
/// Thread safety: one Sandbox per thread (its watchdog thread only sets the hook, which Lua
/// allows asynchronously). Not real-time.

#include <atomic>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>

#include "fsrl/learning/record.h"  // ScriptError: a script failed (file, line, Lua traceback)

struct lua_State;

namespace fsrl::trainer {

/// A call was interrupted because SandboxLimits::stop was set (Ctrl-C, SIGTERM).
class Interrupted : public ScriptError {
 public:
  using ScriptError::ScriptError;
};

struct SandboxLimits {
  std::size_t memory_bytes = std::size_t{64} << 20;  ///< whole Lua state
  std::uint64_t instructions = 20'000'000;            ///< Lua VM instructions per host call
  double seconds = 2.0;                               ///< wall clock per host call
  /// Set from another thread (a signal handler's flag): running and later calls are interrupted.
  const std::atomic<bool>* stop = nullptr;
  /// Called from the watchdog thread, once per stuck call, when a call cannot be interrupted:
  /// `exit_code` is what the process should end with (kWatchdogExitCode, kInterruptExitCode),
  /// `message` one line naming the script and the C function. The owner decides: the
  /// command-line tools print it and _exit(exit_code). Null: the message goes to stderr and the
  /// call runs on until it returns by itself.
  void (*on_stuck)(int exit_code, const char* message) = nullptr;
};

/// Exit code of a process whose script was stuck in a C function past the wall-clock limit.
inline constexpr int kWatchdogExitCode = 3;
/// Exit code of a process whose script was stuck in a C function when a stop was requested.
inline constexpr int kInterruptExitCode = 130;
/// How long past its wall-clock limit a call may run before the watchdog ends the process.
inline constexpr double kWatchdogGraceSeconds = 1.0;
/// How long after a stop request a running call is interrupted, and a process stuck in C ends.
inline constexpr double kStopSeconds = 0.25;
inline constexpr double kStopExitSeconds = 0.7;
/// Script files (scenarios and modules) larger than this are refused before reading.
inline constexpr std::size_t kMaxScriptBytes = std::size_t{4} << 20;
/// `print` output: bytes shown per call, and per episode before further output is dropped.
inline constexpr std::size_t kPrintCallBytes = 4096;
inline constexpr std::size_t kPrintEpisodeBytes = 64 * 1024;
/// Longest module name import() accepts.
inline constexpr std::size_t kMaxModuleName = 64;

class Sandbox {
 public:
  /// `folder`: where import() finds modules. @throws ScriptError if Lua cannot start.
  Sandbox(std::string folder, const SandboxLimits& limits);
  ~Sandbox();
  Sandbox(const Sandbox&) = delete;
  Sandbox& operator=(const Sandbox&) = delete;

  lua_State* state() const { return L_; }
  const SandboxLimits& limits() const { return limits_; }

  /// Loads `path` (text only, at most kMaxScriptBytes, a regular file) into the sandbox and runs
  /// it under the limits. Modules can be imported only while this runs, so every module the
  /// scenario uses is in sources(). @throws ScriptError (syntax error, runtime error, a limit)
  /// naming file and line.
  void run_file(const std::string& path);

  /// Calls the function below its `nargs` arguments on the stack under the limits, leaving
  /// exactly `nresults` results (Lua's adjustment rules). `what` names the call in errors.
  /// @throws ScriptError with the script's file, line and traceback.
  void call(const char* what, int nargs, int nresults);

  /// The sandbox environment table, pushed onto the stack.
  void push_env() const;

  /// Bytes the Lua state holds now.
  std::size_t memory_used() const;

  struct State;  ///< limits bookkeeping, reachable from Lua callbacks

  /// Starts a new episode's `print` budget.
  void new_episode();

  /// While alive, the host works on the state (filling the tables it hands over, reading what
  /// a script returned): allocations are not refused by the memory cap, so they cannot raise a
  /// Lua error outside a protected call. The host's work is small and bounded; the next script
  /// allocation past the cap is refused as usual. Nests; call() suspends it.
  class HostScope {
   public:
    explicit HostScope(const Sandbox& sandbox);
    explicit HostScope(lua_State* L);  ///< for host C functions, from their state
    ~HostScope();
    HostScope(const HostScope&) = delete;
    HostScope& operator=(const HostScope&) = delete;

   private:
    State& state_;
  };

  /// Bytes of every file run or imported so far, in order (for the scenario's hash).
  const std::string& sources() const { return sources_; }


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
