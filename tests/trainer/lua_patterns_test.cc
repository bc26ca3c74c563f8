// The sandbox's pattern matching (trainer/scenario/src/lua_patterns.cc): the same results and
// errors as liblua5.3's string library on generated patterns and subjects, and the limits stop a
// backtracking pattern that liblua5.3 would run for hours.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <fstream>
#include <lua.hpp>
#include <random>
#include <thread>

#include "fsrl/scenario/lua_sandbox.h"
#include "test_util.h"

namespace fsrl::trainer {
namespace {

using ::testing::HasSubstr;
using Clock = std::chrono::steady_clock;

// Every way to call the four functions on (s, p, init, repl), as one line of text per call:
// the values returned (type and text) or the error. `features` is a name the sandbox lets a
// script define.
constexpr const char* kHarness = R"(
local function line(ok, ...)
  local t = { ok and "ok" or "error" }
  for i = 1, select("#", ...) do
    local v = select(i, ...)
    t[#t + 1] = type(v) .. ":" .. tostring(v)
  end
  return table.concat(t, "|")
end
local function all_matches(s, p)
  local t = {}
  for a, b in string.gmatch(s, p) do
    t[#t + 1] = tostring(a) .. "," .. tostring(b)
    if #t > 40 then break end
  end
  return table.concat(t, ";")
end
local lookup = { a = "A", ab = false, [""] = "E", b = 7 }
local function bracket(a, b) if b then return "<" .. tostring(a) .. tostring(b) .. ">" end return nil end
function features(s, p, init, repl)
  return table.concat({
    line(pcall(string.find, s, p, init)),
    line(pcall(string.find, s, p, init, true)),
    line(pcall(string.match, s, p, init)),
    line(pcall(all_matches, s, p)),
    line(pcall(string.gsub, s, p, repl)),
    line(pcall(string.gsub, s, p, repl, 2)),
    line(pcall(string.gsub, s, p, bracket)),
    line(pcall(string.gsub, s, p, lookup)),
  }, "\n")
end
)";

// The pieces patterns are made of: every item kind, the malformed ones included.
const std::vector<std::string> kTokens = {
    "a", "b", "c", ".", "%a", "%d", "%s", "%w", "%W", "%p", "%l", "%U", "%x", "%c", "%g", "%.", "%%", "[ab]",
    "[^a]", "[a-c]", "[%d_]", "[]]", "[^]]", "[a-]", "[%a-z]", "*", "+", "-", "?", "(", ")", "()", "%1", "%2",
    "%0", "%b()", "%bab", "%b", "%f[%w]", "%f[%W]", "%f[a]", "%f", "^", "$", "%", "[", "]", std::string(1, '\0')};
const std::string kSubjectChars = std::string("ab1 ()_c.%]") + '\0';
const std::vector<std::string> kReplacements = {"x", "%0", "%1", "%2", "%%", "%", "[%1]", "%a", ""};

std::string pattern(std::mt19937& rng) {
  std::string p;
  const int n = std::uniform_int_distribution<int>(0, 7)(rng);
  for (int i = 0; i < n; ++i) p += kTokens[std::uniform_int_distribution<std::size_t>(0, kTokens.size() - 1)(rng)];
  return p;
}

std::string subject(std::mt19937& rng) {
  std::string s;
  const int n = std::uniform_int_distribution<int>(0, 12)(rng);
  for (int i = 0; i < n; ++i) s += kSubjectChars[std::uniform_int_distribution<std::size_t>(0, kSubjectChars.size() - 1)(rng)];
  return s;
}

std::string call_features(lua_State* L, const std::string& s, const std::string& p, lua_Integer init,
                          const std::string& repl, Sandbox* sandbox) {
  if (sandbox) {
    sandbox->push_env();
    lua_getfield(L, -1, "features");
    lua_remove(L, -2);
  } else {
    lua_getglobal(L, "features");
  }
  lua_pushlstring(L, s.data(), s.size());
  lua_pushlstring(L, p.data(), p.size());
  lua_pushinteger(L, init);
  lua_pushlstring(L, repl.data(), repl.size());
  if (sandbox) {
    sandbox->call("features", 4, 1);
  } else if (lua_pcall(L, 4, 1, 0) != LUA_OK) {
    ADD_FAILURE() << lua_tostring(L, -1);
  }
  std::size_t n = 0;
  const char* text = lua_tolstring(L, -1, &n);
  std::string out(text ? text : "", n);
  lua_pop(L, 1);
  return out;
}

class PatternTest : public ::testing::Test {
 protected:
  std::string run(const std::string& code, SandboxLimits limits) {
    const std::string path = dir_.file("script.lua");
    std::ofstream(path) << code;
    Sandbox sandbox(dir_.path().string(), limits);
    const auto t0 = Clock::now();
    try {
      sandbox.run_file(path);
    } catch (const ScriptError& e) {
      seconds = std::chrono::duration<double>(Clock::now() - t0).count();
      return e.what();
    }
    seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    return "";
  }
  static SandboxLimits limits() {
    SandboxLimits l;
    l.on_stuck = [](int code, const char* message) {  // a test that hangs in C fails loudly
      std::fprintf(stderr, "%s\n", message);
      test::exit_now(code);
    };
    l.instructions = 5'000'000;
    l.seconds = 5;
    return l;
  }
  double seconds = 0;
  test::TempDir dir_;
};

// 20,000 generated (subject, pattern, init, replacement) cases through find (patterns and
// plain), match, gmatch, gsub (string, count, function, table): the sandbox's text equals
// liblua5.3's, errors included.
TEST_F(PatternTest, SameResultsAndErrorsAsLiblua) {
  const std::string path = dir_.file("harness.lua");
  std::ofstream(path) << kHarness;
  Sandbox sandbox(dir_.path().string(), limits());
  sandbox.run_file(path);
  lua_State* plain = luaL_newstate();
  luaL_openlibs(plain);
  ASSERT_EQ(luaL_dofile(plain, path.c_str()), LUA_OK) << lua_tostring(plain, -1);

  std::mt19937 rng(20261224);
  int errors = 0, matches = 0;
  for (int i = 0; i < 20000; ++i) {
    const std::string s = subject(rng), p = pattern(rng);
    const lua_Integer init = std::uniform_int_distribution<int>(-15, 15)(rng);
    const std::string repl = kReplacements[std::uniform_int_distribution<std::size_t>(0, kReplacements.size() - 1)(rng)];
    const std::string want = call_features(plain, s, p, init, repl, nullptr);
    const std::string got = call_features(sandbox.state(), s, p, init, repl, &sandbox);
    ASSERT_EQ(got, want) << "case " << i << ": subject '" << s << "' pattern '" << p << "' init " << init
                         << " replacement '" << repl << "'";
    errors += want.find("error|") != std::string::npos;
    matches += want.rfind("ok|number:", 0) == 0;
  }
  lua_close(plain);
  // The generator reaches both sides: malformed patterns and real matches.
  EXPECT_GT(errors, 2000);
  EXPECT_GT(matches, 2000);
}

// The issue's repro: liblua5.3 would backtrack for hours; the sandbox stops it at the budget,
// naming the function, within the wall clock, and pcall cannot swallow it.
TEST_F(PatternTest, BacktrackingHitsTheInstructionBudget) {
  const char* code = R"(
local s = string.rep("a", 200000)
local ok = pcall(string.find, s, ".-.-.-.-.-.-.-.-.-.-b")
error("pcall returned " .. tostring(ok))
)";
  const std::string e = run(code, limits());
  EXPECT_THAT(e, HasSubstr("instruction budget of 5000000 exceeded (pattern matching in string.find)"));
  EXPECT_LT(seconds, 2.0);
}

TEST_F(PatternTest, EveryFunctionIsStoppedWithItsName) {
  for (const std::string f : {"find", "match", "gsub", "gmatch"}) {
    const std::string call = f == "gmatch" ? "for x in s:gmatch('.-.-.-.-.-.-b') do end"
                             : f == "gsub"   ? "s:gsub('(.-)(.-)(.-)(.-)(.-)(.-)b', 'x')"
                                             : "s:" + f + "('.-.-.-.-.-.-b')";
    const std::string e = run("local s = ('a'):rep(30000)\n" + call, limits());
    EXPECT_THAT(e, HasSubstr("exceeded (pattern matching in string." + f + ")")) << call;
  }
}

TEST_F(PatternTest, BacktrackingHitsTheWallClock) {
  SandboxLimits l = limits();
  l.instructions = UINT64_MAX / 2;
  l.seconds = 0.3;
  const std::string e = run("string.find(('a'):rep(200000), '.-.-.-.-.-.-.-.-.-.-b')", l);
  EXPECT_THAT(e, HasSubstr("wall-clock limit of 0.3 s exceeded (pattern matching in string.find)"));
  EXPECT_LT(seconds, 1.0);
}

TEST_F(PatternTest, AStopInterruptsAPatternAtOnce) {
  static std::atomic<bool> stop{false};
  stop = false;
  SandboxLimits l = limits();
  l.instructions = UINT64_MAX / 2;
  l.seconds = 60;
  l.stop = &stop;
  std::thread stopper([] {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    stop = true;
  });
  const std::string e = run("string.gsub(('a'):rep(200000), '.-.-.-.-.-.-.-.-.-.-b', '')", l);
  stopper.join();
  EXPECT_THAT(e, HasSubstr("interrupted (a stop was requested"));
  EXPECT_LT(seconds, 0.1 + kStopSeconds + 0.5);
}

// What matching costs counts as instructions: a loop of cheap matches meets the budget too.
TEST_F(PatternTest, MatchingCountsAgainstTheBudget) {
  SandboxLimits l = limits();
  l.instructions = 200'000;
  const std::string many = R"(
local s = ("ab"):rep(5000)
for i = 1, 20 do s:gsub("a", "b") end
)";
  EXPECT_THAT(run(many, l), HasSubstr("instruction budget of 200000 exceeded"));
  l.instructions = 2'000'000;
  EXPECT_EQ(run(many, l), "");
}

// A plain find is linear (no backtracking), so the pattern-free worst case costs nothing.
TEST_F(PatternTest, PlainFindOfAHardNeedleIsQuick) {
  const std::string e = run(R"(
local s = ("a"):rep(2000000)
local needle = ("a"):rep(100000) .. "b"
assert(s:find(needle, 1, true) == nil)
assert(select(2, (s .. "b"):find(needle, 1, true)) == 2000001)
)",
                            limits());
  EXPECT_EQ(e, "");
  EXPECT_LT(seconds, 1.0);
}

}  // namespace
}  // namespace fsrl::trainer
