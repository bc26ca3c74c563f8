#include <cstdio>
#include <cstring>
#include <initializer_list>
#include <string>

#include "fsrl/text.h"
#include "fsrl/scenario/lua_table.h"
#include "sandbox_state.h"

// The libraries a scenario sees: the safe subset of Lua's standard libraries (no io, os, debug,
// package, string.dump or math.random), each function that can loop or allocate without bound
// guarded (pattern matching counted against the limits, in lua_patterns.cc; the compiler under
// the watchdog; string.rep and the table functions bounded before they run; pcall and
// coroutines re-raising a limit), print cut and escaped, and strict globals.

namespace fsrl::trainer::sandbox {
namespace {

// pcall / xpcall / coroutine.resume that re-raise a limit instead of returning it.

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
                    "reward, terminal, episode_metrics, oracle and highlight; use local for anything else)",
                    key);
}

// Copies the named fields of the table at `from` into the table at the top of the stack.
void copy_fields(lua_State* L, int from, std::initializer_list<const char*> names) {
  for (const char* name : names) {
    lua_getfield(L, from, name);
    lua_setfield(L, -2, name);
  }
}

}  // namespace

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

void push_safe_environment(lua_State* L) {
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

  lua_newtable(L);  // string, without dump; pattern matching that the limits stop
  copy_fields(L, str, {"byte", "char", "format", "len", "lower", "pack", "packsize",
                       "reverse", "sub", "unpack", "upper"});
  lua_getfield(L, str, "rep");
  lua_pushliteral(L, "string.rep");
  lua_pushcclosure(L, bounded_rep, 2);
  lua_setfield(L, -2, "rep");
  set_pattern_functions(L);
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
  for (const char* name : {"reset", "features", "reward", "terminal", "episode_metrics", "oracle", "highlight"}) {
    lua_pushboolean(L, 1);
    lua_setfield(L, -2, name);
  }
  lua_pushcclosure(L, env_newindex, 1);
  lua_setfield(L, -2, "__newindex");
  lua_pushliteral(L, "sandbox");
  lua_setfield(L, -2, "__metatable");
  lua_setmetatable(L, env);
  lua_pushvalue(L, env);
  lua_replace(L, base);
  lua_settop(L, base);
}

}  // namespace fsrl::trainer::sandbox
