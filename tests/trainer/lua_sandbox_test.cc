// The Lua sandbox: escape attempts, runaway code and memory bombs must all stop with a clear
// error, and the host keeps working afterwards.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <lua.hpp>

#include "fsrl/scenario/lua_sandbox.h"
#include "test_util.h"

namespace fsrl::trainer {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

class SandboxTest : public ::testing::Test {
 protected:
  // Runs `code` as a script file; returns the error message, or "" if it ran.
  std::string run(const std::string& code, SandboxLimits limits = small_limits()) {
    const std::string path = dir_.file("script.lua");
    std::ofstream(path) << code;
    Sandbox sandbox(dir_.path().string(), limits);
    try {
      sandbox.run_file(path);
    } catch (const ScriptError& e) {
      // The sandbox still works after a failure.
      lua_State* L = sandbox.state();
      lua_settop(L, 0);
      EXPECT_EQ(luaL_loadstring(L, "return 1 + 1"), LUA_OK);
      sandbox.push_env();
      lua_setupvalue(L, -2, 1);
      sandbox.call("after", 0, 1);
      EXPECT_EQ(lua_tointeger(L, -1), 2);
      return e.what();
    }
    return "";
  }
  static SandboxLimits small_limits() {
    SandboxLimits l;
    l.on_stuck = [](int code, const char* message) {  // as the command line does
      std::fprintf(stderr, "%s\n", message);
      test::exit_now(code);
    };
    l.instructions = 2'000'000;
    l.memory_bytes = std::size_t{16} << 20;
    l.seconds = 5;
    return l;
  }
  test::TempDir dir_;
};

TEST_F(SandboxTest, PlainScriptRuns) {
  EXPECT_EQ(run("local t = {} for i = 1, 100 do t[i] = math.sqrt(i) end\n"
                "assert(#t == 100 and string.format('%d', 3) == '3')\n"
                "local co = coroutine.wrap(function() coroutine.yield(1) end) assert(co() == 1)\n"
                "assert(pcall(error, 'x') == false)\n"
                "assert(select('#', pcall(function() return 1, 2 end)) == 3)\n"
                "assert(xpcall(function() error('e') end, function(m) return 'h' end) == false)\n"
                "assert(load('return 40 + 2')() == 42)\n"
                "assert(('abc'):upper() == 'ABC' and string.find('hello', 'l+') == 3)\n"
                "local n = 0 for w in string.gmatch('a b c', '%a') do n = n + 1 end assert(n == 3)\n"),
            "");
}

// Each forbidden library or function, by name.
class ForbiddenGlobal : public SandboxTest, public ::testing::WithParamInterface<const char*> {};

TEST_P(ForbiddenGlobal, IsAnUnknownGlobal) {
  const std::string name = GetParam();
  EXPECT_THAT(run("local x = " + name + "\n"), HasSubstr("script.lua:1: unknown global '" + name + "'"));
}

INSTANTIATE_TEST_SUITE_P(Escapes, ForbiddenGlobal,
                         ::testing::Values("io", "os", "package", "require", "debug", "dofile",
                                           "loadfile", "collectgarbage", "loadstring", "module",
                                           "setfenv", "getfenv", "unknown_name"));

TEST_F(SandboxTest, StringDumpIsGone) {
  EXPECT_THAT(run("string.dump(function() end)"), HasSubstr("field 'dump'"));
  EXPECT_THAT(run("local f = ('x').dump; f(print)"), HasSubstr("attempt to call a nil value"));
}

TEST_F(SandboxTest, MathRandomIsGone) {
  EXPECT_THAT(run("math.randomseed(1)"), HasSubstr("field 'randomseed'"));
  EXPECT_THAT(run("return math.random()"), HasSubstr("field 'random'"));
}

TEST_F(SandboxTest, BinaryChunksAreRefused) {
  // A precompiled chunk starts with ESC "Lua"; load() is text only whatever mode is asked.
  EXPECT_THAT(run("assert(load('\\27Lua\\83\\0'))"), HasSubstr("attempt to load a binary chunk"));
  EXPECT_THAT(run("assert(load('\\27Lua\\83\\0', 'x', 'b'))"), HasSubstr("binary chunk"));
  EXPECT_THAT(run("assert(load(function() return nil end, 'x', 'bt'))()"), Not(HasSubstr("binary")));
}

TEST_F(SandboxTest, LoadedTextRunsInTheSandbox) {
  EXPECT_THAT(run("load('return io')()"), HasSubstr("unknown global 'io'"));
  EXPECT_THAT(run("load('return os', 'x', 't', nil)()"), HasSubstr("unknown global 'os'"));
}

TEST_F(SandboxTest, GlobalWritesAreRefused) {
  EXPECT_THAT(run("x = 1"), HasSubstr("script.lua:1: assignment to unknown global 'x'"));
  EXPECT_THAT(run("\n\nfunction helper() end"), HasSubstr("script.lua:3: assignment to unknown global 'helper'"));
  EXPECT_EQ(run("function reward() return 1 end"), "");  // the scenario's own functions
}

TEST_F(SandboxTest, EnvironmentMetatableIsLocked) {
  EXPECT_THAT(run("setmetatable(_G, nil)"), HasSubstr("cannot change a protected metatable"));
  EXPECT_THAT(run("setmetatable(_ENV, {__index = function() end})"),
              HasSubstr("cannot change a protected metatable"));
  EXPECT_EQ(run("assert(getmetatable(_G) == 'sandbox')"), "");
  EXPECT_THAT(run("rawset(_G, 'io', 1)"), HasSubstr("rawset on the global environment"));
  EXPECT_THAT(run("return rawget(_ENV, 'os')"), HasSubstr("rawget on the global environment"));
}

TEST_F(SandboxTest, StringMetatableIsHidden) {
  EXPECT_EQ(run("assert(getmetatable('') == 'string')"), "");
  EXPECT_THAT(run("getmetatable('').__index = {}"), HasSubstr("attempt to index"));
  EXPECT_THAT(run("setmetatable('', {})"), HasSubstr("bad argument #1 to 'setmetatable'"));
}

TEST_F(SandboxTest, ImportTakesNamesNotPaths) {
  EXPECT_THAT(run("import '../../etc/passwd'"), HasSubstr("is not a module name"));
  EXPECT_THAT(run("import '/etc/passwd'"), HasSubstr("is not a module name"));
  EXPECT_THAT(run("import 'missing_module'"), HasSubstr("cannot read scenario file"));
}

TEST_F(SandboxTest, ImportLoadsAModuleOnceInTheSandbox) {
  std::ofstream(dir_.file("helper.lua")) << "local M = {} M.n = (M.n or 0) + 1\n"
                                            "function M.twice(x) return 2 * x end return M\n";
  EXPECT_EQ(run("local a = import 'helper' local b = import 'helper'\n"
                "assert(a == b and a.twice(21) == 42)"),
            "");
  std::ofstream(dir_.file("evil.lua")) << "return io";
  EXPECT_THAT(run("import 'evil'"), HasSubstr("evil.lua:1: unknown global 'io'"));
  std::ofstream(dir_.file("loop_a.lua")) << "return import 'loop_b'";
  std::ofstream(dir_.file("loop_b.lua")) << "return import 'loop_a'";
  EXPECT_THAT(run("import 'loop_a'"), HasSubstr("circular import"));
}

TEST_F(SandboxTest, InfiniteLoopIsStopped) {
  EXPECT_THAT(run("while true do end"), HasSubstr("instruction budget of 2000000 exceeded"));
  EXPECT_THAT(run("local function f() return f() end f()"), HasSubstr("instruction budget"));
}

TEST_F(SandboxTest, PcallCannotSwallowTheBudget) {
  EXPECT_THAT(run("pcall(function() while true do end end) ok_after = 1"),
              HasSubstr("instruction budget"));
  EXPECT_THAT(run("while true do pcall(function() while true do end end) end"),
              HasSubstr("instruction budget"));
  EXPECT_THAT(run("xpcall(function() while true do end end, function() while true do end end)"),
              HasSubstr("instruction budget"));
  EXPECT_THAT(run("for i = 1, 10 do pcall(error, 'x') end while true do pcall(pcall, "
                  "function() while true do end end) end"),
              HasSubstr("instruction budget"));
}

TEST_F(SandboxTest, RunawayCoroutinesAreStopped) {
  EXPECT_THAT(run("coroutine.wrap(function() while true do end end)()"),
              HasSubstr("instruction budget"));
  EXPECT_THAT(run("local co = coroutine.create(function() while true do end end)\n"
                  "local ok = coroutine.resume(co) assert(false, 'resumed past the limit')"),
              HasSubstr("instruction budget"));
  // Many coroutines each running a little: the budget is the script's, not each thread's (a
  // generous wall clock, so that the budget is what stops it even in a slow sanitizer build).
  SandboxLimits slow_clock = small_limits();
  slow_clock.seconds = 120;
  EXPECT_THAT(run("while true do coroutine.resume(coroutine.create(function() for i = 1, 100 do end end)) end",
                  slow_clock),
              HasSubstr("instruction budget"));
}

TEST_F(SandboxTest, WallClockLimitStopsLuaCode) {
  SandboxLimits l = small_limits();
  l.instructions = UINT64_MAX;
  l.seconds = 0.2;
  EXPECT_THAT(run("while true do end", l), HasSubstr("wall-clock limit of 0.2 s exceeded"));
}

TEST_F(SandboxTest, MemoryBombsHitTheCap) {
  SandboxLimits l = small_limits();
  l.instructions = UINT64_MAX;
  EXPECT_THAT(run("local t = {} for i = 1, 1e9 do t[i] = {i, i, i} end", l),
              HasSubstr("memory cap of 16 MiB exceeded"));
  EXPECT_THAT(run("local s = ('x'):rep(1e8)", l), HasSubstr("memory cap"));
  EXPECT_THAT(run("pcall(string.rep, 'x', 1e9) ok_after = 1", l), HasSubstr("memory cap"));
  EXPECT_THAT(run("local s = 'x' while true do s = s .. s end", l), HasSubstr("memory cap"));
}

TEST_F(SandboxTest, StackOverflowIsAnError) {
  SandboxLimits l = small_limits();
  l.memory_bytes = std::size_t{256} << 20;  // Lua's own stack limit comes first
  EXPECT_THAT(run("local function f() return 1 + f() end f()", l), HasSubstr("stack overflow"));
}

TEST_F(SandboxTest, HostileErrorObjectsDoNotHangTheHost) {
  // Described by type: the host never runs an error object's metamethods.
  EXPECT_THAT(run("error(setmetatable({}, {__tostring = function() while true do end end}))"),
              HasSubstr("(error object is a table value)"));
  EXPECT_THAT(run("error({})"), HasSubstr("(error object is a table value)"));
  EXPECT_THAT(run("error(42)"), HasSubstr("(error object is 42)"));
}

TEST_F(SandboxTest, FinalizersAreRefused) {
  // Lua runs finalizers with hooks off: one that never returns could not be stopped.
  EXPECT_THAT(run("setmetatable({}, {__gc = function() while true do end end})"),
              HasSubstr("__gc metamethods are not allowed"));
  EXPECT_THAT(run("setmetatable({}, {__gc = true})"), HasSubstr("__gc metamethods are not allowed"));
  // Added after setmetatable, __gc is never called (Lua marks objects only at setmetatable).
  EXPECT_EQ(run("local mt = {} setmetatable({}, mt) mt.__gc = function() while true do end end"), "");
}

TEST_F(SandboxTest, RuntimeErrorsCarryFileLineAndTraceback) {
  const std::string m = run("local function inner() error('boom') end\nlocal function outer() inner() end\nouter()");
  EXPECT_THAT(m, HasSubstr("script.lua:1: boom"));
  EXPECT_THAT(m, HasSubstr("stack traceback"));
  EXPECT_THAT(m, HasSubstr("script.lua:2:"));
  EXPECT_THAT(run("local x = = 1"), HasSubstr("script.lua:1:"));  // syntax error
}

// Exponential backtracking inside a matcher (hours in liblua5.3's): the sandbox's matcher
// counts its steps, so the wall clock stops it like a loop and the sandbox works on.
TEST_F(SandboxTest, BacktrackingPatternStopsAtTheWallClock) {
  SandboxLimits l = small_limits();
  l.instructions = UINT64_MAX / 2;
  l.seconds = 0.3;
  EXPECT_THAT(run("string.find(('a'):rep(40), ('a*'):rep(40) .. 'b')", l),
              HasSubstr("wall-clock limit of 0.3 s exceeded (pattern matching in string.find)"));
}

}  // namespace
}  // namespace fsrl::trainer
