#include "fsrl/scenario/lua_sandbox.h"

#include <cstdio>
#include <cstring>
#include <string>

#include "fsrl/staged_file.h"
#include "fsrl/text.h"
#include "fsrl/scenario/lua_table.h"
#include "sandbox_state.h"

// The sandbox: one Lua state under the limits (lua_limits.cc) with the safe library
// (lua_safe_library.cc); scenario files and their modules read once and hashed; the host's
// protected calls, whose errors become ScriptError with clean text.

namespace fsrl::trainer {

using namespace sandbox;

namespace {

// A script file: a regular file (no FIFO or device can block or stream forever) of at most
// kMaxScriptBytes, read once (links followed: a scenario folder may link its modules).
std::string read_text(const std::string& path) {
  std::string text, why;
  if (!fsrl::read_bounded_file(path, kMaxScriptBytes, true, text, why)) {
    throw ScriptError("cannot read scenario file '" + fsrl::escape_text(path) + "': " + why);
  }
  return text;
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
  sandbox::push_safe_environment(L);
  const int env = lua_gettop(L);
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
