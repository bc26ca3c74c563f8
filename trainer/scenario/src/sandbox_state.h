#pragma once
// The sandbox's private parts, shared by its three files: lua_limits.cc (the memory cap, the
// instruction budget and the wall-clock watchdog), lua_safe_library.cc (the libraries a script
// sees, each guarded) and lua_sandbox.cc (the sandbox itself: files, modules, calls).
// Not installed; no other library includes it (tests/layers.cmake).

#include <lua.hpp>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>

#include "fsrl/scenario/lua_sandbox.h"

namespace fsrl::trainer {
namespace sandbox {

using Clock = std::chrono::steady_clock;
inline constexpr int kHookEvery = 1000;  // instructions between checks of the limits
inline constexpr const char* kEnvKey = "fsrl.sandbox.env";
inline constexpr const char* kModulesKey = "fsrl.sandbox.modules";
inline constexpr std::int64_t kWatchEveryNs = 10'000'000;  // the watchdog's polling period

inline std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
      .count();
}

inline std::int64_t to_ns(double seconds) {
  return seconds >= 1e9 ? INT64_MAX / 4 : static_cast<std::int64_t>(seconds * 1e9);
}

}  // namespace sandbox

struct Sandbox::State {
  lua_State* L = nullptr;
  std::size_t used = 0;
  std::size_t memory_limit = 0;
  int host = 0;  // > 0: the host works on the state, allocations pass the cap
  std::uint64_t budget = 0;
  std::uint64_t count = 0;
  double seconds = 0;
  std::string abort;  // non-empty once a limit was hit in the current host call
  std::string abort_where;  // "file:line" of the script where the memory cap was hit
  bool abort_is_interrupt = false;
  std::string folder;
  std::string script = "<none>";
  bool loading = false;  // run_file() is running: import is allowed
  std::size_t printed = 0;  // print bytes this episode
  bool print_cut_noted = false;

  // Shared with the watchdog thread.
  const std::atomic<bool>* stop = nullptr;
  void (*on_stuck)(int, const char*) = nullptr;
  std::atomic<bool> in_call{false};
  std::atomic<std::uint64_t> call_seq{0};
  std::atomic<std::int64_t> deadline_ns{0};
  std::atomic<bool> interrupted{false};
  std::atomic<int> c_depth{0};
  std::atomic<const char*> c_name{nullptr};
  lua_State* running = nullptr;  // the coroutine running now (nullptr: the main thread); mutex
  std::thread watchdog;
  std::mutex mutex;
  std::condition_variable wake;
  bool quit = false;

  void start_call() {
    count = 0;
    abort.clear();
    abort_where.clear();
    abort_is_interrupt = false;
    c_depth.store(0);
    c_name.store(nullptr);
    deadline_ns.store(sandbox::now_ns() + sandbox::to_ns(seconds));
    call_seq.fetch_add(1);
    in_call.store(true);
  }
  void end_call() { in_call.store(false); }
  void enter_c(const char* name) {
    if (c_depth.fetch_add(1) == 0) c_name.store(name);
  }
  void leave_c() { c_depth.fetch_sub(1); }

  // Reports a call that cannot be interrupted to the owner, once per call.
  void report_stuck(int code, const char* why);
  // A count hook of 1 on the main thread and on the coroutine running now (mutex held).
  void interrupt_now();
  // The watchdog thread's loop (lua_limits.cc).
  void watch();
};

namespace sandbox {

// The limits (lua_limits.cc).
Sandbox::State& state_of(lua_State* L);
// "file:line" of the innermost Lua function running in `L`, or "".
std::string script_place(lua_State* L);
std::string memory_cap_text(const Sandbox::State& s);
// The allocator of every sandbox: the memory cap (ud: the State).
void* limited_alloc(void* ud, void* ptr, std::size_t osize, std::size_t nsize);
// Raises the limit that was hit (State::abort) as a Lua error.
[[noreturn]] void raise_abort(lua_State* L);
// Records in State::abort the limit that was hit, if any (a stop request, the instruction
// budget against State::count, the wall clock); true once one was.
bool note_limits(Sandbox::State& s);
// The count hook: the instruction budget, the wall clock, a stop request.
void limits_hook(lua_State* L, lua_Debug*);
// A protected call's status, with an out-of-memory status recorded as the cap being hit.
int note_memory(lua_State* L, int status);

// The safe library (lua_safe_library.cc).
// Pushes the sandbox environment: the safe subset of the standard libraries, each guarded, with
// strict globals (the names a script may define: reset, features, reward, terminal).
void push_safe_environment(lua_State* L);
// Pattern matching (lua_patterns.cc): string.find, match, gmatch and gsub as Lua 5.3 has them,
// each matcher step counted as an instruction, so the limits stop a backtracking pattern.
// Sets the four functions in the table on top of the stack.
void set_pattern_functions(lua_State* L);
// The message handler of the host's calls: the traceback, without running a metamethod.
int message_handler(lua_State* L);

}  // namespace sandbox
}  // namespace fsrl::trainer
