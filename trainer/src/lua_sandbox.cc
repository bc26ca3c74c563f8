#include "fsrl/trainer/lua_sandbox.h"

#include <lua.hpp>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <sstream>
#include <thread>

#include "fsrl/staged_file.h"
#include "fsrl/text.h"
#include "fsrl/trainer/lua_table.h"

namespace fsrl::trainer {
namespace {

using Clock = std::chrono::steady_clock;
constexpr int kHookEvery = 1000;  // instructions between checks of the limits
constexpr const char* kEnvKey = "fsrl.sandbox.env";
constexpr const char* kModulesKey = "fsrl.sandbox.modules";
constexpr std::int64_t kWatchEveryNs = 10'000'000;  // the watchdog's polling period

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
      .count();
}

std::int64_t to_ns(double seconds) {
  return seconds >= 1e9 ? INT64_MAX / 4 : static_cast<std::int64_t>(seconds * 1e9);
}

void limits_hook(lua_State* L, lua_Debug*);

}  // namespace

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
    deadline_ns.store(now_ns() + to_ns(seconds));
    call_seq.fetch_add(1);
    in_call.store(true);
  }
  void end_call() { in_call.store(false); }
  void enter_c(const char* name) {
    if (c_depth.fetch_add(1) == 0) c_name.store(name);
  }
  void leave_c() { c_depth.fetch_sub(1); }

  // Reports a call that cannot be interrupted to the owner, once per call.
  void report_stuck(int code, const char* why) {
    const char* fn = c_name.load();
    char message[512];
    std::snprintf(message, sizeof message,
                  "fsrl: scenario %s: %s%s%s, and it cannot be interrupted; stopping the process "
                  "(files written so far are complete; a training run resumes from its last "
                  "checkpoint)",
                  script.c_str(), fn ? "the C function " : "a single operation", fn ? fn : "", why);
    if (on_stuck) {
      on_stuck(code, message);
    } else {
      std::fprintf(stderr, "%s [no handler: the call runs on]\n", message);
      std::fflush(stderr);
    }
  }

  // Every kWatchEveryNs: a call past its deadline gets a count hook of 1 (the next instruction
  // stops it); one still running kWatchdogGraceSeconds later ends the process. A stop request
  // interrupts the running call after kStopSeconds and ends the process after kStopExitSeconds.
  // The hook of 1 on the main thread and on the coroutine running now (kept alive by its
  // resumer's stack while `running` names it; mutex held).
  void interrupt_now() {
    lua_sethook(L, limits_hook, LUA_MASKCOUNT, 1);
    if (running) lua_sethook(running, limits_hook, LUA_MASKCOUNT, 1);
  }
  void watch() {
    std::unique_lock<std::mutex> lock(mutex);
    std::uint64_t seen_seq = 0, reported_seq = 0;
    std::int64_t seen_since = 0, stop_since = 0;
    while (!quit) {
      wake.wait_for(lock, std::chrono::nanoseconds(kWatchEveryNs));
      if (quit) break;
      const std::int64_t now = now_ns();
      const bool stopping = stop && stop->load();
      if (stopping && stop_since == 0) stop_since = now;
      if (!in_call.load()) continue;
      const std::uint64_t seq = call_seq.load();
      const std::int64_t deadline = deadline_ns.load();
      if (call_seq.load() != seq) continue;  // a call ended and another began meanwhile
      if (seq != seen_seq) {
        seen_seq = seq;
        seen_since = now;
      }
      if (stopping && now - stop_since > to_ns(kStopSeconds)) {
        interrupted.store(true);
        interrupt_now();
      }
      if (now > deadline) interrupt_now();
      const bool same_call = in_call.load() && call_seq.load() == seq;
      if (same_call && reported_seq == seq) continue;
      if (stopping && same_call && now - std::max(stop_since, seen_since) > to_ns(kStopExitSeconds)) {
        reported_seq = seq;
        report_stuck(kInterruptExitCode, " was running when a stop was requested");
      } else if (same_call && now > deadline + to_ns(kWatchdogGraceSeconds)) {
        char why[96];
        std::snprintf(why, sizeof why, " ran longer than the wall-clock limit of %g s", seconds);
        reported_seq = seq;
        report_stuck(kWatchdogExitCode, why);
      }
    }
  }
};

namespace {

Sandbox::State& state_of(lua_State* L) {
  void* ud = nullptr;
  lua_getallocf(L, &ud);
  return *static_cast<Sandbox::State*>(ud);
}

// "file:line" of the innermost Lua function running in `L`, or "" (read-only: lua_getinfo with
// "Sl" neither allocates nor raises, so the allocator may call it).
std::string script_place(lua_State* L) {
  lua_Debug ar;
  for (int level = 0; L && lua_getstack(L, level, &ar); ++level) {
    if (lua_getinfo(L, "Sl", &ar) && ar.currentline > 0) {
      return std::string(ar.short_src) + ":" + std::to_string(ar.currentline);
    }
  }
  return {};
}

std::string memory_cap_text(const Sandbox::State& s) {
  return "memory cap of " + std::to_string(s.memory_limit >> 20) + " MiB exceeded";
}

void* limited_alloc(void* ud, void* ptr, std::size_t osize, std::size_t nsize) {
  auto& s = *static_cast<Sandbox::State*>(ud);
  const std::size_t old = ptr ? osize : 0;
  if (nsize == 0) {
    std::free(ptr);
    s.used -= old;
    return nullptr;
  }
  if (nsize > old && s.host == 0 && s.used - old + nsize > s.memory_limit) {
    // Reaching the cap ends the call, even if Lua's emergency collection could make room or
    // the script catches the error: every protected call re-raises it from now on.
    if (s.abort.empty()) {
      s.abort = memory_cap_text(s);
      if (s.in_call.load()) s.abort_where = script_place(s.L);
    }
    return nullptr;
  }
  void* p = std::realloc(ptr, nsize);
  if (p) s.used = s.used - old + nsize;
  return p;
}

[[noreturn]] void raise_abort(lua_State* L) {
  Sandbox::State& s = state_of(L);
  luaL_where(L, 0);
  lua_pushstring(L, s.abort.c_str());
  lua_concat(L, 2);
  lua_error(L);
  std::abort();  // not reached: lua_error does not return
}

void limits_hook(lua_State* L, lua_Debug*) {
  Sandbox::State& s = state_of(L);
  s.count += static_cast<std::uint64_t>(lua_gethookcount(L));
  if (s.abort.empty()) {
    if (s.interrupted.load()) {
      s.abort = "interrupted (a stop was requested: Ctrl-C or SIGTERM)";
      s.abort_is_interrupt = true;
    } else if (s.count > s.budget) {
      s.abort = "instruction budget of " + std::to_string(s.budget) + " exceeded";
    } else if (now_ns() > s.deadline_ns.load()) {
      std::ostringstream m;
      m << "wall-clock limit of " << s.seconds << " s exceeded";
      s.abort = m.str();
    }
  }
  if (!s.abort.empty()) {
    lua_sethook(L, limits_hook, LUA_MASKCOUNT, 1);  // no instruction runs unchecked now
    raise_abort(L);
  }
  // The watchdog's count of 1 for a call that has ended meanwhile.
  if (lua_gethookcount(L) != kHookEvery) lua_sethook(L, limits_hook, LUA_MASKCOUNT, kHookEvery);
}

// pcall / xpcall / coroutine.resume that re-raise a limit instead of returning it.
int note_memory(lua_State* L, int status) {
  Sandbox::State& s = state_of(L);
  if (status == LUA_ERRMEM && s.abort.empty()) s.abort = memory_cap_text(s);
  return status;
}

int finish_pcall(lua_State* L, int status, lua_KContext extra) {
  note_memory(L, status);
  if (!state_of(L).abort.empty()) raise_abort(L);
  if (status != LUA_OK && status != LUA_YIELD) {
    lua_pushboolean(L, 0);
    lua_pushvalue(L, -2);
    return 2;
  }
  return lua_gettop(L) - static_cast<int>(extra);
}

int safe_pcall(lua_State* L) {
  luaL_checkany(L, 1);
  lua_pushboolean(L, 1);
  lua_insert(L, 1);
  const int status = lua_pcallk(L, lua_gettop(L) - 2, LUA_MULTRET, 0, 0, finish_pcall);
  return finish_pcall(L, status, 0);
}

// The script's message handler runs while the error is raised, which may be from inside the
// limits hook, where Lua runs no hooks: once a limit is hit, it is skipped.
int guarded_handler(lua_State* L) {
  if (!state_of(L).abort.empty()) return 1;
  lua_pushvalue(L, lua_upvalueindex(1));
  lua_insert(L, 1);
  lua_call(L, lua_gettop(L) - 1, 1);
  return 1;
}

int safe_xpcall(lua_State* L) {
  luaL_checktype(L, 2, LUA_TFUNCTION);
  lua_pushvalue(L, 2);
  lua_pushcclosure(L, guarded_handler, 1);
  lua_replace(L, 2);
  const int n = lua_gettop(L);
  lua_pushboolean(L, 1);
  lua_pushvalue(L, 1);
  lua_rotate(L, 3, 2);
  const int status = lua_pcallk(L, n - 2, LUA_MULTRET, 2, 2, finish_pcall);
  return finish_pcall(L, status, 2);
}

// Resumes `co` with the `nargs` values on top of L; moves its results (or its error) to L.
// Returns the number of results, or -1 after an error (the error object on top). The running
// coroutine is recorded for the watchdog around lua_resume, which never raises.
int resume_coroutine(lua_State* L, lua_State* co, int nargs) {
  Sandbox::State& s = state_of(L);
  if (!lua_checkstack(co, nargs + 1)) {
    lua_pushliteral(L, "too many arguments to resume");
    return -1;
  }
  const int status = lua_status(co);
  if ((status == LUA_OK && lua_gettop(co) == 0) || (status != LUA_OK && status != LUA_YIELD)) {
    lua_pushliteral(L, "cannot resume dead coroutine");
    return -1;
  }
  lua_xmove(L, co, nargs);
  lua_State* outer = nullptr;
  {
    std::lock_guard<std::mutex> lock(s.mutex);
    outer = s.running;
    s.running = co;
  }
  const int result = lua_resume(co, L, nargs);
  {
    std::lock_guard<std::mutex> lock(s.mutex);
    s.running = outer;
  }
  note_memory(L, result);
  if (!s.abort.empty()) raise_abort(L);
  if (result == LUA_OK || result == LUA_YIELD) {
    const int n = lua_gettop(co);
    if (!lua_checkstack(L, n + 1)) {
      lua_pop(co, n);
      lua_pushliteral(L, "too many results to resume");
      return -1;
    }
    lua_xmove(co, L, n);
    return n;
  }
  lua_xmove(co, L, 1);
  return -1;
}

int safe_resume(lua_State* L) {
  lua_State* co = lua_tothread(L, 1);
  luaL_argcheck(L, co, 1, "coroutine expected");
  const int n = resume_coroutine(L, co, lua_gettop(L) - 1);
  if (n < 0) {
    lua_pushboolean(L, 0);
    lua_insert(L, -2);
    return 2;
  }
  lua_pushboolean(L, 1);
  lua_insert(L, -(n + 1));
  return n + 1;
}

// coroutine.wrap through the same resume (upvalue 1: the coroutine).
int wrapped_call(lua_State* L) {
  lua_State* co = lua_tothread(L, lua_upvalueindex(1));
  const int n = resume_coroutine(L, co, lua_gettop(L));
  if (n < 0) {
    if (lua_type(L, -1) == LUA_TSTRING) {  // the place of the wrapped call, as Lua's own wrap
      luaL_where(L, 1);
      lua_insert(L, -2);
      lua_concat(L, 2);
    }
    return lua_error(L);
  }
  return n;
}

int safe_wrap(lua_State* L) {
  luaL_checktype(L, 1, LUA_TFUNCTION);
  lua_State* co = lua_newthread(L);
  lua_pushvalue(L, 1);
  lua_xmove(L, co, 1);
  lua_pushcclosure(L, wrapped_call, 1);
  return 1;
}

// A string-library function under the watchdog (upvalue 1: the original, 2: its name).
int watched(lua_State* L) {
  Sandbox::State& s = state_of(L);
  const char* name = lua_tostring(L, lua_upvalueindex(2));
  lua_pushvalue(L, lua_upvalueindex(1));
  lua_insert(L, 1);
  s.enter_c(name);
  const int status = lua_pcall(L, lua_gettop(L) - 1, LUA_MULTRET, 0);
  s.leave_c();
  note_memory(L, status);  // lua_error would re-raise a memory error as a plain one
  if (status != LUA_OK) lua_error(L);
  return lua_gettop(L);
}

void push_watched(lua_State* L, const char* name) {
  lua_pushstring(L, name);
  lua_pushcclosure(L, watched, 2);  // the original is below the name
}

// gmatch returns an iterator that does the matching: watch the iterator.
int watched_gmatch(lua_State* L) {
  lua_pushvalue(L, lua_upvalueindex(1));
  lua_insert(L, 1);
  lua_call(L, lua_gettop(L) - 1, 1);
  push_watched(L, "string.gmatch");
  return 1;
}

// The longest loop a table function may run: more elements than the memory cap could hold
// (16 bytes a slot) can only come from metamethods or holes, never from data.
lua_Integer loop_limit(const Sandbox::State& s) {
  return static_cast<lua_Integer>(s.memory_limit / 16);
}

// The elements from `first` to `last`: none, or their number minus one (so that the whole
// integer range fits), in unsigned arithmetic without overflow.
struct Span {
  bool empty = true;
  lua_Unsigned minus_one = 0;
};
Span span_of(lua_Integer first, lua_Integer last) {
  if (last < first) return {};
  return {false, static_cast<lua_Unsigned>(last) - static_cast<lua_Unsigned>(first)};
}

// The table functions (upvalue 1: the original, 2: its name) check the number of elements they
// will loop over before running, then run under the watchdog. luaL_len runs a script's __len,
// which the original runs again: should it answer differently then, the watchdog still bounds
// the time.
int bounded_table_call(lua_State* L) {
  const Sandbox::State& s = state_of(L);
  const char* name = lua_tostring(L, lua_upvalueindex(2));
  Span n;
  if (std::strcmp(name, "table.move") == 0) {
    n = span_of(luaL_checkinteger(L, 2), luaL_checkinteger(L, 3));
  } else if (std::strcmp(name, "table.concat") == 0) {
    const lua_Integer last = lua_isnoneornil(L, 4) ? luaL_len(L, 1) : luaL_checkinteger(L, 4);
    n = span_of(luaL_optinteger(L, 3, 1), last);
  } else {  // insert, remove, sort: the length
    n = span_of(1, luaL_len(L, 1));
  }
  const auto limit = static_cast<lua_Unsigned>(loop_limit(s));
  if (!n.empty && n.minus_one >= limit) {
    char message[256];
    std::snprintf(message, sizeof message,
                  "%s: %.0Lf elements exceed the sandbox's limit of %llu (more than the memory "
                  "cap of %zu MiB could hold)",
                  name, static_cast<long double>(n.minus_one) + 1.0L,
                  static_cast<unsigned long long>(limit), s.memory_limit >> 20);
    return luaL_error(L, "%s", message);
  }
  return watched(L);
}

// string.rep with its result's size checked first: an empty result is returned at once (the
// original loops n times even then), and one larger than the memory cap ends the call as the
// cap does.
int bounded_rep(lua_State* L) {
  Sandbox::State& s = state_of(L);
  std::size_t len = 0, sep = 0;
  luaL_checklstring(L, 1, &len);
  const lua_Integer n = luaL_checkinteger(L, 2);
  luaL_optlstring(L, 3, "", &sep);
  if (n <= 0 || len + sep == 0) {
    lua_pushliteral(L, "");
    return 1;
  }
  if (static_cast<lua_Unsigned>(n) > s.memory_limit / (len + sep) + 1) {
    if (s.abort.empty()) {
      s.abort = memory_cap_text(s) + " (string.rep of " + std::to_string(n) + " copies of " +
                std::to_string(len + sep) + " bytes)";
    }
    raise_abort(L);
  }
  return watched(L);
}

int safe_load(lua_State* L) {
  const int n = lua_gettop(L);
  lua_settop(L, 4);
  lua_pushliteral(L, "t");  // never a binary chunk
  lua_replace(L, 3);
  if (n < 4 || lua_isnil(L, 4)) {
    lua_getfield(L, LUA_REGISTRYINDEX, kEnvKey);
    lua_replace(L, 4);
  }
  lua_pushvalue(L, lua_upvalueindex(1));
  lua_insert(L, 1);
  lua_call(L, 4, LUA_MULTRET);
  return lua_gettop(L);
}

bool is_env(lua_State* L, int index) {
  lua_getfield(L, LUA_REGISTRYINDEX, kEnvKey);
  const bool same = lua_rawequal(L, index, -1);
  lua_pop(L, 1);
  return same;
}

// Lua runs finalizers with hooks off, so no limit could stop one: no __gc in scenarios. (A
// table is marked for finalization only if its metatable has __gc when it is set.)
//
// Lua 5.3 frees the new metatable of a table whose old one made it all-weak (__mode "kv"):
// such a table stays gray without being traversed again, so the write barrier of setmetatable
// never marks the new metatable (found by fsrl_lua_fuzz; reproduced with the plain lua5.3
// interpreter under valgrind). So the metatable of a weak table is never replaced.
int safe_setmetatable(lua_State* L) {
  if (lua_istable(L, 1) && lua_getmetatable(L, 1)) {
    lua_pushliteral(L, "__mode");
    const bool weak = lua_rawget(L, -2) != LUA_TNIL;
    lua_pop(L, 2);
    if (weak) {
      return luaL_error(L,
                        "setmetatable: the metatable of a weak table (__mode) cannot be replaced "
                        "(Lua 5.3 would free the new one while in use)");
    }
  }
  if (lua_istable(L, 2)) {
    lua_pushliteral(L, "__gc");
    const bool gc = lua_rawget(L, 2) != LUA_TNIL;
    lua_pop(L, 1);
    if (gc) return luaL_error(L, "setmetatable: __gc metamethods are not allowed in scenarios");
  }
  lua_pushvalue(L, lua_upvalueindex(1));
  lua_insert(L, 1);
  lua_call(L, lua_gettop(L) - 1, 1);
  return 1;
}

int safe_rawget(lua_State* L) {
  luaL_checktype(L, 1, LUA_TTABLE);
  if (is_env(L, 1)) return luaL_error(L, "rawget on the global environment is not allowed");
  luaL_checkany(L, 2);
  lua_settop(L, 2);
  lua_rawget(L, 1);
  return 1;
}

int safe_rawset(lua_State* L) {
  luaL_checktype(L, 1, LUA_TTABLE);
  if (is_env(L, 1)) return luaL_error(L, "rawset on the global environment is not allowed");
  luaL_checkany(L, 2);
  luaL_checkany(L, 3);
  lua_settop(L, 3);
  lua_rawset(L, 1);
  return 1;
}

// print: every argument through tostring (a script's __tostring runs as script code), the line
// cut at kPrintCallBytes and escaped, at most kPrintEpisodeBytes per episode. The raw bytes are
// gathered in a plain buffer first: a Lua error may unwind through here while converting.
int script_print(lua_State* L) {
  Sandbox::State& s = state_of(L);
  char raw[kPrintCallBytes];
  std::size_t used = 0, total = 0;
  auto append = [&](const char* text, std::size_t len) {
    const std::size_t take = std::min(len, sizeof raw - used);
    std::memcpy(raw + used, text, take);
    used += take;
    total += len;
  };
  const int n = lua_gettop(L);
  for (int i = 1; i <= n; ++i) {
    std::size_t len = 0;
    const char* text = luaL_tolstring(L, i, &len);  // pushes one value
    if (i > 1) append("\t", 1);
    append(text, len);
    lua_pop(L, 1);
  }
  if (s.printed >= kPrintEpisodeBytes) return 0;
  std::string line = fsrl::escape_text(std::string_view(raw, used), kPrintCallBytes);
  if (total > used) line += "... (" + std::to_string(total - used) + " more bytes)";
  s.printed += line.size();
  std::fprintf(stderr, "[%s] %s\n", s.script.c_str(), line.c_str());
  if (s.printed >= kPrintEpisodeBytes && !s.print_cut_noted) {
    std::fprintf(stderr, "[%s] print: %zu KiB this episode; further output of this episode is dropped\n",
                 s.script.c_str(), kPrintEpisodeBytes >> 10);
    s.print_cut_noted = true;
  }
  return 0;
}

int env_index(lua_State* L) {
  char key[96];
  describe_value(L, 2, key, sizeof key);
  return luaL_error(L, "unknown global %s", key);
}

int env_newindex(lua_State* L) {
  lua_pushvalue(L, 2);
  if (lua_rawget(L, lua_upvalueindex(1)) != LUA_TNIL) {
    lua_settop(L, 3);
    lua_rawset(L, 1);
    return 0;
  }
  char key[96];
  describe_value(L, 2, key, sizeof key);
  return luaL_error(L,
                    "assignment to unknown global %s (a scenario defines only reset, features, "
                    "reward and terminal; use local for anything else)",
                    key);
}

// The traceback, with the error object described without running any of its metamethods.
int message_handler(lua_State* L) {
  const Sandbox::State& s = state_of(L);
  char described[128];
  const char* msg = nullptr;
  if (lua_type(L, 1) == LUA_TSTRING) {
    msg = lua_tostring(L, 1);
  } else if (!s.abort.empty()) {
    msg = s.abort.c_str();
  } else {
    char value[96];
    describe_value(L, 1, value, sizeof value);
    std::snprintf(described, sizeof described, "(error object is %s)", value);
    msg = described;
  }
  luaL_traceback(L, L, msg, 1);
  return 1;
}

// A script file: a regular file (no FIFO or device can block or stream forever) of at most
// kMaxScriptBytes, read once (links followed: a scenario folder may link its modules).
std::string read_text(const std::string& path) {
  std::string text, why;
  if (!fsrl::read_bounded_file(path, kMaxScriptBytes, true, text, why)) {
    throw ScriptError("cannot read scenario file '" + fsrl::escape_text(path) + "': " + why);
  }
  return text;
}

// Copies the named fields of the table at `from` into the table at the top of the stack.
void copy_fields(lua_State* L, int from, std::initializer_list<const char*> names) {
  for (const char* name : names) {
    lua_getfield(L, from, name);
    lua_setfield(L, -2, name);
  }
}

}  // namespace

Sandbox::Sandbox(std::string folder, const SandboxLimits& limits)
    : folder_(std::move(folder)), limits_(limits), state_(std::make_unique<State>()) {
  State& s = *state_;
  s.memory_limit = limits.memory_bytes;
  s.budget = limits.instructions;
  s.seconds = limits.seconds;
  s.folder = folder_;
  s.stop = limits.stop;
  s.on_stuck = limits.on_stuck;
  s.host = 1;  // building the environment is the host's work
  L_ = lua_newstate(limited_alloc, &s);
  if (!L_) throw ScriptError("cannot create a Lua state (out of memory)");
  lua_State* L = L_;
  s.L = L;
  // The host touches the state outside protected calls only with raw accesses whose
  // allocations the cap does not refuse (HostScope): only the process running out of memory
  // can end here. Say so before Lua aborts.
  lua_atpanic(L, [](lua_State* S) -> int {
    std::fprintf(stderr, "fsrl: Lua error outside a protected call (scenario %s): %s\n",
                 state_of(S).script.c_str(),
                 lua_type(S, -1) == LUA_TSTRING ? lua_tostring(S, -1) : "?");
    return 0;  // Lua then aborts
  });
  // The libraries go to the registry only; the script sees the sandbox table built from them.
  luaL_requiref(L, "_G", luaopen_base, 0);
  luaL_requiref(L, "string", luaopen_string, 0);
  luaL_requiref(L, "table", luaopen_table, 0);
  luaL_requiref(L, "math", luaopen_math, 0);
  luaL_requiref(L, "utf8", luaopen_utf8, 0);
  luaL_requiref(L, "coroutine", luaopen_coroutine, 0);
  const int base = lua_absindex(L, -6), str = base + 1, tab = base + 2, math = base + 3,
            utf = base + 4, co = base + 5;

  lua_newtable(L);  // the sandbox environment
  const int env = lua_gettop(L);
  copy_fields(L, base, {"assert", "error", "getmetatable", "ipairs", "next", "pairs", "rawequal",
                        "rawlen", "select", "tonumber", "tostring", "type",
                        "_VERSION"});
  lua_pushcfunction(L, safe_pcall);
  lua_setfield(L, env, "pcall");
  lua_pushcfunction(L, safe_xpcall);
  lua_setfield(L, env, "xpcall");
  lua_getfield(L, base, "setmetatable");
  lua_pushcclosure(L, safe_setmetatable, 1);
  lua_setfield(L, env, "setmetatable");
  lua_pushcfunction(L, safe_rawget);
  lua_setfield(L, env, "rawget");
  lua_pushcfunction(L, safe_rawset);
  lua_setfield(L, env, "rawset");
  lua_pushcfunction(L, script_print);
  lua_setfield(L, env, "print");
  lua_getfield(L, base, "load");
  push_watched(L, "load");  // the compiler runs in C
  lua_pushcclosure(L, safe_load, 1);
  lua_setfield(L, env, "load");

  lua_newtable(L);  // string, without dump; pattern matching under the watchdog
  copy_fields(L, str, {"byte", "char", "format", "len", "lower", "pack", "packsize",
                       "reverse", "sub", "unpack", "upper"});
  lua_getfield(L, str, "rep");
  lua_pushliteral(L, "string.rep");
  lua_pushcclosure(L, bounded_rep, 2);
  lua_setfield(L, -2, "rep");
  for (const char* f : {"find", "match", "gsub"}) {
    lua_getfield(L, str, f);
    push_watched(L, (std::string("string.") + f).c_str());
    lua_setfield(L, -2, f);
  }
  lua_getfield(L, str, "gmatch");
  lua_pushcclosure(L, watched_gmatch, 1);
  lua_setfield(L, -2, "gmatch");
  // Methods on strings ("x"):rep() go through the same table; the metatable is hidden.
  lua_pushliteral(L, "");
  lua_getmetatable(L, -1);
  lua_pushvalue(L, -3);
  lua_setfield(L, -2, "__index");
  lua_pushliteral(L, "string");
  lua_setfield(L, -2, "__metatable");
  lua_pop(L, 2);
  lua_setfield(L, env, "string");

  lua_newtable(L);
  copy_fields(L, tab, {"pack", "unpack"});  // unpack: bounded by Lua's stack limit
  for (const char* f : {"concat", "insert", "move", "remove", "sort"}) {
    lua_getfield(L, tab, f);
    lua_pushstring(L, (std::string("table.") + f).c_str());
    lua_pushcclosure(L, bounded_table_call, 2);
    lua_setfield(L, -2, f);
  }
  lua_setfield(L, env, "table");
  lua_newtable(L);  // math without random numbers: the host's rng keeps runs reproducible
  copy_fields(L, math, {"abs", "acos", "asin", "atan", "ceil", "cos", "deg", "exp", "floor",
                        "fmod", "huge", "log", "max", "maxinteger", "min", "mininteger", "modf",
                        "pi", "rad", "sin", "sqrt", "tan", "tointeger", "type", "ult"});
  lua_setfield(L, env, "math");
  lua_newtable(L);
  copy_fields(L, utf, {"char", "charpattern", "codepoint", "codes", "len", "offset"});
  lua_setfield(L, env, "utf8");
  lua_newtable(L);
  copy_fields(L, co, {"create", "isyieldable", "running", "status", "yield"});
  lua_pushcfunction(L, safe_resume);
  lua_setfield(L, -2, "resume");
  lua_pushcfunction(L, safe_wrap);
  lua_setfield(L, -2, "wrap");
  lua_setfield(L, env, "coroutine");

  lua_pushvalue(L, env);
  lua_setfield(L, env, "_G");
  // Strict globals: unknown reads and writes are errors; the metatable is locked.
  lua_newtable(L);
  lua_pushcfunction(L, env_index);
  lua_setfield(L, -2, "__index");
  lua_newtable(L);  // names a script may define
  for (const char* name : {"reset", "features", "reward", "terminal"}) {
    lua_pushboolean(L, 1);
    lua_setfield(L, -2, name);
  }
  lua_pushcclosure(L, env_newindex, 1);
  lua_setfield(L, -2, "__newindex");
  lua_pushliteral(L, "sandbox");
  lua_setfield(L, -2, "__metatable");
  lua_setmetatable(L, env);
  lua_pushvalue(L, env);
  lua_setfield(L, LUA_REGISTRYINDEX, kEnvKey);
  lua_newtable(L);
  lua_setfield(L, LUA_REGISTRYINDEX, kModulesKey);

  // import "name": a module beside the scenario, loaded once, through the host.
  lua_pushliteral(L, "import");
  lua_pushlightuserdata(L, this);
  lua_pushcclosure(L, &Sandbox::import, 1);
  lua_rawset(L, env);  // the environment refuses new names through __newindex
  lua_settop(L, 0);
  lua_sethook(L, limits_hook, LUA_MASKCOUNT, kHookEvery);
  s.host = 0;
  s.watchdog = std::thread([&s] { s.watch(); });
}

namespace {

bool is_module_name(const char* name, std::size_t len) {
  if (len == 0 || len > kMaxModuleName) return false;
  for (std::size_t i = 0; i < len; ++i) {
    const char c = name[i];
    const bool letter = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_';
    if (!letter && !(i > 0 && c >= '0' && c <= '9')) return false;
  }
  return true;
}

// A message from Lua for a C++ exception: each line escaped (fsrl::escape_text) and cut, so a
// script cannot forge lines or send terminal controls through its errors.
std::string clean_message(const std::string& msg) {
  std::string out;
  std::size_t start = 0, lines = 0;
  while (start <= msg.size() && lines < 64) {
    std::size_t end = msg.find('\n', start);
    if (end == std::string::npos) end = msg.size();
    if (lines++ > 0) out += '\n';
    out += fsrl::escape_text(std::string_view(msg).substr(start, end - start), 1024);
    start = end + 1;
  }
  if (start < msg.size()) out += "\n... (" + std::to_string(msg.size() - start) + " more bytes)";
  return out;
}

}  // namespace

// Lua errors unwind with longjmp: no C++ object with a destructor may be alive when one is
// raised, so every step that can fail in C++ ends its scope first.
int Sandbox::import(lua_State* L) {
  auto* self = static_cast<Sandbox*>(lua_touserdata(L, lua_upvalueindex(1)));
  State& s = *self->state_;
  std::size_t len = 0;
  const char* name = luaL_checklstring(L, 1, &len);
  if (!s.loading) {
    return luaL_error(L,
                      "import: modules are imported while the scenario loads (at the top level of "
                      "the scenario or of a module, so that its hash covers them), not from "
                      "reset, features, reward or terminal");
  }
  if (!is_module_name(name, len)) {
    char shown[96];
    describe_value(L, 1, shown, sizeof shown);
    return luaL_error(L, "import: %s is not a module name (1 to %d letters, digits and _)", shown,
                      static_cast<int>(kMaxModuleName));
  }
  lua_getfield(L, LUA_REGISTRYINDEX, kModulesKey);
  const int modules = lua_gettop(L);
  lua_pushvalue(L, 1);
  if (lua_rawget(L, modules) != LUA_TNIL) {
    if (lua_isboolean(L, -1)) return luaL_error(L, "import: circular import of '%s'", name);
    return 1;
  }
  lua_pop(L, 1);
  lua_pushvalue(L, 1);
  lua_pushboolean(L, 0);  // loading
  lua_rawset(L, modules);
  int status = LUA_OK;
  char error[512] = {0};
  {
    const std::string path = self->folder_ + "/" + name + ".lua";
    try {
      const std::string text = read_text(path);
      self->sources_ += text;
      const std::string chunk = "@" + path;
      status = luaL_loadbufferx(L, text.data(), text.size(), chunk.c_str(), "t");  // protected
    } catch (const ScriptError& e) {
      std::snprintf(error, sizeof error, "import: %s", e.what());
    }
  }
  if (error[0]) return luaL_error(L, "%s", error);
  if (status == LUA_ERRMEM) raise_abort(L);
  if (status != LUA_OK) return lua_error(L);
  self->push_env();
  lua_setupvalue(L, -2, 1);
  lua_call(L, 0, 1);
  if (!lua_istable(L, -1)) return luaL_error(L, "import: module '%s' must return a table", name);
  lua_pushvalue(L, 1);
  lua_pushvalue(L, -2);
  lua_rawset(L, modules);
  return 1;
}

Sandbox::~Sandbox() {
  {
    std::lock_guard<std::mutex> lock(state_->mutex);
    state_->quit = true;
  }
  state_->wake.notify_all();
  if (state_->watchdog.joinable()) state_->watchdog.join();
  if (L_) lua_close(L_);
}

Sandbox::HostScope::HostScope(const Sandbox& sandbox) : state_(*sandbox.state_) { ++state_.host; }
Sandbox::HostScope::HostScope(lua_State* L) : state_(state_of(L)) { ++state_.host; }
Sandbox::HostScope::~HostScope() { --state_.host; }

void Sandbox::push_env() const { lua_getfield(L_, LUA_REGISTRYINDEX, kEnvKey); }

std::size_t Sandbox::memory_used() const { return state_->used; }

void Sandbox::new_episode() {
  state_->printed = 0;
  state_->print_cut_noted = false;
}

void Sandbox::load_file(const std::string& path, const char* mode) {
  const std::string text = read_text(path);
  sources_ += text;
  const std::string chunk = "@" + path;
  const int status = luaL_loadbufferx(L_, text.data(), text.size(), chunk.c_str(), mode);
  if (status != LUA_OK) {
    std::string msg = status == LUA_ERRMEM
                          ? fsrl::escape_text(path) + ": " + memory_cap_text(*state_) + " while compiling"
                      : lua_type(L_, -1) == LUA_TSTRING ? clean_message(lua_tostring(L_, -1))
                                                        : "unknown load error";
    lua_pop(L_, 1);
    state_->abort.clear();
    throw ScriptError(msg);
  }
  HostScope host(*this);
  push_env();
  lua_setupvalue(L_, -2, 1);
}

void Sandbox::run_file(const std::string& path) {
  State& s = *state_;
  s.script = path;
  load_file(path, "t");
  struct Loading {
    State& s;
    explicit Loading(State& state) : s(state) { s.loading = true; }
    ~Loading() { s.loading = false; }
  } loading(s);
  call("the scenario's main chunk", 0, 0);
}

void Sandbox::call(const char* what, int nargs, int nresults) {
  lua_State* L = L_;
  State& s = *state_;
  const int func = lua_gettop(L) - nargs;
  {
    HostScope host(*this);
    if (!lua_checkstack(L, 8)) throw ScriptError(std::string(what) + ": the Lua stack is full");
    lua_pushcfunction(L, message_handler);
    lua_insert(L, func);
  }
  const int host = s.host;
  s.host = 0;  // the script's allocations are capped
  s.start_call();
  lua_sethook(L, limits_hook, LUA_MASKCOUNT, kHookEvery);
  const int status = note_memory(L, lua_pcall(L, nargs, nresults, func));
  s.end_call();  // `running` is back to nullptr: every resume restores it, lua_resume never raises
  s.host = host;
  lua_sethook(L, limits_hook, LUA_MASKCOUNT, kHookEvery);
  s.c_depth.store(0);
  if (status != LUA_OK) {
    std::string msg = lua_type(L, -1) == LUA_TSTRING ? clean_message(lua_tostring(L, -1))
                                                     : "(error object is not a string)";
    lua_settop(L, func - 1);
    if (!s.abort.empty()) {
      // The traceback starts with the place the limit was hit; a memory error has none.
      const std::string where = s.abort_where.empty() ? "" : " at " + s.abort_where;
      const std::string text =
          std::string(what) + ": stopped: " + s.abort + where +
          (msg.find(s.abort) == std::string::npos ? " (" + msg + ")" : "\n" + msg);
      if (s.abort_is_interrupt) throw Interrupted(text);
      throw ScriptError(text);
    }
    if (status == LUA_ERRERR) msg = "error in the error handler: " + msg;
    throw ScriptError(std::string(what) + ": " + msg);
  }
  lua_remove(L, func);
}

}  // namespace fsrl::trainer
