#include "fsrl/trainer/lua_sandbox.h"

#include <lua.hpp>
#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <mutex>
#include <regex>
#include <sstream>
#include <thread>

namespace fsrl::trainer {
namespace {

using Clock = std::chrono::steady_clock;
constexpr int kHookEvery = 1000;  // instructions between checks of the limits
constexpr const char* kEnvKey = "fsrl.sandbox.env";
constexpr const char* kModulesKey = "fsrl.sandbox.modules";

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
      .count();
}

}  // namespace

struct Sandbox::State {
  std::size_t used = 0;
  std::size_t memory_limit = 0;
  std::uint64_t budget = 0;
  std::uint64_t count = 0;
  double seconds = 0;
  Clock::time_point deadline;
  std::string abort;  // non-empty once a limit was hit in the current host call
  std::string folder;
  std::string script = "<none>";

  // Watchdog for C functions that the hook cannot interrupt.
  std::atomic<int> c_depth{0};
  std::atomic<std::int64_t> c_since{0};
  std::atomic<const char*> c_name{nullptr};
  std::thread watchdog;
  std::mutex mutex;
  std::condition_variable wake;
  bool stop = false;

  void start_call() {
    count = 0;
    abort.clear();
    deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                  std::chrono::duration<double>(seconds));
  }
  void enter_c(const char* name) {
    if (c_depth.fetch_add(1) == 0) {
      c_name.store(name);
      c_since.store(now_ns());
    }
    if (!watchdog.joinable()) watchdog = std::thread([this] { watch(); });
  }
  void leave_c() { c_depth.fetch_sub(1); }
  void watch() {
    std::unique_lock<std::mutex> lock(mutex);
    const auto limit_ns = static_cast<std::int64_t>(seconds * 1e9);
    while (!stop) {
      wake.wait_for(lock, std::chrono::milliseconds(50));
      if (c_depth.load() > 0 && now_ns() - c_since.load() > limit_ns) {
        std::fprintf(stderr,
                     "fsrl: scenario %s: the C function %s ran longer than the wall-clock limit "
                     "of %g s and cannot be interrupted; stopping the process (files written "
                     "so far are complete; a training run resumes from its last checkpoint)\n",
                     script.c_str(), c_name.load(), seconds);
        std::fflush(stderr);
        _exit(kWatchdogExitCode);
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

void* limited_alloc(void* ud, void* ptr, std::size_t osize, std::size_t nsize) {
  auto& s = *static_cast<Sandbox::State*>(ud);
  const std::size_t old = ptr ? osize : 0;
  if (nsize == 0) {
    std::free(ptr);
    s.used -= old;
    return nullptr;
  }
  if (nsize > old && s.used - old + nsize > s.memory_limit) {
    // Reaching the cap ends the call, even if Lua's emergency collection could make room or
    // the script catches the error: every protected call re-raises it from now on.
    if (s.abort.empty()) {
      s.abort = "memory cap of " + std::to_string(s.memory_limit >> 20) + " MiB exceeded";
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
    if (s.count > s.budget) {
      s.abort = "instruction budget of " + std::to_string(s.budget) + " exceeded";
    } else if (Clock::now() > s.deadline) {
      std::ostringstream m;
      m << "wall-clock limit of " << s.seconds << " s exceeded";
      s.abort = m.str();
    }
  }
  if (!s.abort.empty()) {
    lua_sethook(L, limits_hook, LUA_MASKCOUNT, 1);  // no instruction runs unchecked now
    raise_abort(L);
  }
}

// pcall / xpcall / coroutine.resume that re-raise a limit instead of returning it.
int note_memory(lua_State* L, int status) {
  Sandbox::State& s = state_of(L);
  if (status == LUA_ERRMEM && s.abort.empty()) {
    s.abort = "memory cap of " + std::to_string(s.memory_limit >> 20) + " MiB exceeded";
  }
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

int safe_resume(lua_State* L) {
  lua_State* co = lua_tothread(L, 1);
  lua_pushvalue(L, lua_upvalueindex(1));
  lua_insert(L, 1);
  lua_call(L, lua_gettop(L) - 1, LUA_MULTRET);
  if (co) note_memory(L, lua_status(co));
  if (!state_of(L).abort.empty()) raise_abort(L);
  return lua_gettop(L);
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
int safe_setmetatable(lua_State* L) {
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

int script_print(lua_State* L) {
  const int n = lua_gettop(L);
  for (int i = 1; i <= n; ++i) {
    if (i > 1) lua_pushliteral(L, "\t");
    luaL_tolstring(L, i, nullptr);
  }
  lua_concat(L, n == 0 ? 0 : 2 * n - 1);
  std::fprintf(stderr, "[%s] %s\n", state_of(L).script.c_str(), lua_tostring(L, -1));
  return 0;
}

int env_index(lua_State* L) {
  return luaL_error(L, "unknown global '%s'", luaL_tolstring(L, 2, nullptr));
}

int env_newindex(lua_State* L) {
  lua_pushvalue(L, 2);
  if (lua_rawget(L, lua_upvalueindex(1)) != LUA_TNIL) {
    lua_settop(L, 3);
    lua_rawset(L, 1);
    return 0;
  }
  return luaL_error(L,
                    "assignment to unknown global '%s' (a scenario defines only reset, features, "
                    "reward and terminal; use local for anything else)",
                    luaL_tolstring(L, 2, nullptr));
}

int message_handler(lua_State* L) {
  const char* msg = lua_tostring(L, 1);
  if (!msg && !state_of(L).abort.empty()) msg = state_of(L).abort.c_str();
  if (!msg) msg = luaL_tolstring(L, 1, nullptr);
  luaL_traceback(L, L, msg, 1);
  return 1;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ScriptError("cannot read scenario file '" + path + "': " + std::strerror(errno));
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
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
  L_ = lua_newstate(limited_alloc, &s);
  if (!L_) throw ScriptError("cannot create a Lua state (memory cap too small?)");
  lua_State* L = L_;
  // The host touches the state outside protected calls only to fill reused tables; should
  // that ever fail (the memory cap), say so before Lua aborts the process.
  lua_atpanic(L, [](lua_State* S) -> int {
    std::fprintf(stderr, "fsrl: Lua error outside a protected call (scenario %s): %s\n",
                 state_of(S).script.c_str(), lua_tostring(S, -1) ? lua_tostring(S, -1) : "?");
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
  lua_pushcclosure(L, safe_load, 1);
  lua_setfield(L, env, "load");

  lua_newtable(L);  // string, without dump; pattern matching under the watchdog
  copy_fields(L, str, {"byte", "char", "format", "len", "lower", "pack", "packsize", "rep",
                       "reverse", "sub", "unpack", "upper"});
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
  copy_fields(L, tab, {"concat", "insert", "move", "pack", "remove", "sort", "unpack"});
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
  copy_fields(L, co, {"create", "isyieldable", "running", "status", "wrap", "yield"});
  lua_getfield(L, co, "resume");
  lua_pushcclosure(L, safe_resume, 1);
  lua_setfield(L, -2, "resume");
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
}

// Lua errors unwind with longjmp: no C++ object with a destructor may be alive when one is
// raised, so every step that can fail in C++ ends its scope first.
int Sandbox::import(lua_State* L) {
  auto* self = static_cast<Sandbox*>(lua_touserdata(L, lua_upvalueindex(1)));
  const char* name = luaL_checkstring(L, 1);
  static const std::regex kName("[A-Za-z_][A-Za-z0-9_]*");
  if (!std::regex_match(name, kName)) {
    return luaL_error(L, "import: '%s' is not a module name (letters, digits, _)", name);
  }
  lua_getfield(L, LUA_REGISTRYINDEX, kModulesKey);
  const int modules = lua_gettop(L);
  if (lua_getfield(L, modules, name) != LUA_TNIL) {
    if (lua_isboolean(L, -1)) return luaL_error(L, "import: circular import of '%s'", name);
    return 1;
  }
  lua_pop(L, 1);
  lua_pushboolean(L, 0);  // loading
  lua_setfield(L, modules, name);
  int status = LUA_OK;
  {
    const std::string path = self->folder_ + "/" + name + ".lua";
    std::string text, error;
    try {
      text = read_text(path);
      self->sources_ += text;
    } catch (const ScriptError& e) {
      error = std::string("import: ") + e.what();
    }
    if (error.empty()) {
      const std::string chunk = "@" + path;
      status = luaL_loadbufferx(L, text.data(), text.size(), chunk.c_str(), "t");
    } else {
      lua_pushstring(L, error.c_str());
      status = LUA_ERRFILE;
    }
  }
  if (status != LUA_OK) return lua_error(L);
  self->push_env();
  lua_setupvalue(L, -2, 1);
  lua_call(L, 0, 1);
  if (!lua_istable(L, -1)) return luaL_error(L, "import: module '%s' must return a table", name);
  lua_pushvalue(L, -1);
  lua_setfield(L, modules, name);
  return 1;
}

Sandbox::~Sandbox() {
  if (state_->watchdog.joinable()) {
    {
      std::lock_guard<std::mutex> lock(state_->mutex);
      state_->stop = true;
    }
    state_->wake.notify_all();
    state_->watchdog.join();
  }
  if (L_) lua_close(L_);
}

void Sandbox::push_env() const { lua_getfield(L_, LUA_REGISTRYINDEX, kEnvKey); }

std::size_t Sandbox::memory_used() const { return state_->used; }

void Sandbox::load_file(const std::string& path, const char* mode) {
  const std::string text = read_text(path);
  sources_ += text;
  const std::string chunk = "@" + path;
  if (luaL_loadbufferx(L_, text.data(), text.size(), chunk.c_str(), mode) != LUA_OK) {
    std::string msg = lua_tostring(L_, -1) ? lua_tostring(L_, -1) : "unknown load error";
    lua_pop(L_, 1);
    throw ScriptError(msg);
  }
  push_env();
  lua_setupvalue(L_, -2, 1);
}

void Sandbox::run_file(const std::string& path) {
  state_->script = path;
  load_file(path, "t");
  call("the scenario's main chunk", 0, 0);
}

void Sandbox::call(const char* what, int nargs, int nresults) {
  lua_State* L = L_;
  State& s = *state_;
  const int func = lua_gettop(L) - nargs;
  lua_pushcfunction(L, message_handler);
  lua_insert(L, func);
  s.start_call();
  lua_sethook(L, limits_hook, LUA_MASKCOUNT, kHookEvery);
  const int status = note_memory(L, lua_pcall(L, nargs, nresults, func));
  lua_sethook(L, limits_hook, LUA_MASKCOUNT, kHookEvery);
  s.c_depth.store(0);
  if (status != LUA_OK) {
    std::string msg = lua_tostring(L, -1) ? lua_tostring(L, -1) : "(error object is not a string)";
    lua_settop(L, func - 1);
    if (!s.abort.empty()) {
      // The traceback starts with the place the limit was hit.
      throw ScriptError(std::string(what) + ": stopped: " + s.abort +
                        (msg.find(s.abort) == std::string::npos ? " (" + msg + ")" : "\n" + msg));
    }
    if (status == LUA_ERRERR) msg = "error in the error handler: " + msg;
    throw ScriptError(std::string(what) + ": " + msg);
  }
  lua_remove(L, func);
}

}  // namespace fsrl::trainer
