// The Lua sandbox against attack scripts: one test per class of attack (issue 12). Each asserts
// the message, that the call ends by itself within its limit plus a margin, and, where the
// attack is on memory, that the memory stays bounded.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <sys/stat.h>

#include <atomic>
#include <csignal>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <lua.hpp>
#include <thread>

#include "fsrl/run/checkpoint.h"
#include "fsrl/scenario/lua_sandbox.h"
#include "fsrl/scenario/lua_table.h"
#include "fsrl/environments/mountain_car_3d.h"
#include "fsrl/scenario/scenario.h"
#include "test_util.h"

namespace fsrl::trainer {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// What the command line does with a call stuck in C (trainer/cli: exit_stuck).
void exit_like_the_cli(int code, const char* message) {
  std::fprintf(stderr, "%s\n", message);
  test::exit_now(code);
}

SandboxLimits small_limits() {
  SandboxLimits l;
  l.on_stuck = exit_like_the_cli;
  l.instructions = 2'000'000;
  l.memory_bytes = std::size_t{16} << 20;
  l.seconds = 5;
  return l;
}

// `stall(seconds)`: a host C function that cannot be interrupted (as a binding of a slow
// library would be): what the watchdog reports, since every C function of the safe library
// is bounded or counted against the limits. The watchdog cannot name a host function ("a single
// operation"); the safe library's own C functions it names.
int stall(lua_State* L) {
  const double seconds = luaL_checknumber(L, 1);
  const auto t0 = Clock::now();
  while (seconds_since(t0) < seconds) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  return 0;
}

void add_stall(Sandbox& sandbox) {
  lua_State* L = sandbox.state();
  Sandbox::HostScope host(sandbox);
  sandbox.push_env();
  lua_pushliteral(L, "stall");
  lua_pushcfunction(L, stall);
  lua_rawset(L, -3);
  lua_pop(L, 1);
}

class AttackTest : public ::testing::Test {
 protected:
  std::string write(const std::string& text, const std::string& name = "script.lua") {
    const std::string path = dir_.file(name);
    std::ofstream(path) << text;
    return path;
  }
  // Runs `code` as a script; returns the error message or "". `seconds` is the time it took.
  std::string run(const std::string& code, SandboxLimits limits = small_limits()) {
    Sandbox sandbox(dir_.path().string(), limits);
    add_stall(sandbox);
    const auto t0 = Clock::now();
    try {
      sandbox.run_file(write(code));
    } catch (const ScriptError& e) {
      seconds = seconds_since(t0);
      return e.what();
    }
    seconds = seconds_since(t0);
    return "";
  }
  // A mountain-car scenario (a cheap environment) with `body` as its four functions.
  std::string scenario(const std::string& body) {
    return R"(scenario { name = "attack", environment = "mountain_car_3d" }
state {
  continuous { name = "x", min = -1.2, max = 0.6, cores = 3 },
  continuous { name = "y", min = -1.2, max = 0.6, cores = 3 },
  continuous { name = "vx", min = -0.07, max = 0.07, cores = 3 },
  continuous { name = "vy", min = -0.07, max = 0.07, cores = 3 },
}
agents {
  agent { name = "fx", values = { -1, 0, 1 } },
  agent { name = "fy", values = { -1, 0, 1 } },
}
)" + body;
  }
  // Loads `text` as a scenario and runs `steps` decisions of one episode; the error or "".
  std::string episode(const std::string& text, int steps = 3, SandboxLimits limits = small_limits()) {
    const auto t0 = Clock::now();
    try {
      auto s = Scenario::load(write(text, "scenario.lua"), limits);
      MountainCar3D env;
      s->bind(env);
      Rng rng(1);
      std::vector<double> state(s->spec().state.size());
      s->reset(rng, env);
      s->observe(env);
      s->state(state);
      for (int i = 0; i < steps; ++i) {
        const double command[] = {1.0, 0.0};
        env.step(command);
        s->observe(env);
        double reward[1];
        s->reward(reward);
        s->terminal();
        s->state(state);
      }
    } catch (const ScriptError& e) {
      seconds = seconds_since(t0);
      return e.what();
    }
    seconds = seconds_since(t0);
    return "";
  }
  test::TempDir dir_;
  double seconds = 0;
};

const char* kPlainFunctions = R"(
function reset(rng, world) return { x = -0.5, y = -0.5, vx = 0, vy = 0 } end
function features(obs) return { obs.x, obs.y, obs.vx, obs.vy } end
function reward(obs, event) return -1 end
function terminal(obs, event) return false end
)";

// 1. Host C functions push only after checking the stack.
TEST_F(AttackTest, PrintWithThousandsOfArgumentsIsCutNotCorrupting) {
  ::testing::internal::CaptureStderr();
  EXPECT_EQ(run("local t = {} for i = 1, 200000 do t[i] = i end print(table.unpack(t))"), "");
  const std::string out = ::testing::internal::GetCapturedStderr();
  EXPECT_THAT(out, HasSubstr("1\t2\t3\t4\t"));
  EXPECT_THAT(out, HasSubstr("more bytes)"));
  EXPECT_LT(out.size(), 2 * kPrintCallBytes);
}

// 8. print is escaped and bounded per call and per episode.
TEST_F(AttackTest, PrintIsEscapedAndBoundedPerEpisode) {
  ::testing::internal::CaptureStderr();
  EXPECT_EQ(run("print('line\\n[info] forged', '\\27[2J', '\\255')\n"
                "for i = 1, 1000 do print(('x'):rep(1000)) end"),
            "");
  const std::string out = ::testing::internal::GetCapturedStderr();
  EXPECT_THAT(out, HasSubstr("] line\\n[info] forged\t\\x1b[2J\t\\xff\n"));
  EXPECT_THAT(out, HasSubstr("print: 64 KiB this episode; further output of this episode is dropped"));
  EXPECT_LT(out.size(), kPrintEpisodeBytes + 2 * kPrintCallBytes);
}

// 2. Host arithmetic on script integers never overflows.
TEST_F(AttackTest, RngIntegerTakesTheWholeIntegerRange) {
  EXPECT_EQ(episode(scenario(R"(
function reset(rng, world)
  local a = rng:integer(math.mininteger, math.maxinteger)
  local b = rng:integer(math.maxinteger, math.maxinteger)
  local c = rng:integer(math.mininteger, math.mininteger + 1)
  assert(math.type(a) == 'integer' and b == math.maxinteger)
  assert(c == math.mininteger or c == math.mininteger + 1)
  assert(rng:integer(-1, 1) >= -1)
  return { x = -0.5, y = -0.5, vx = 0, vy = 0 }
end
function features(obs) return { obs.x, obs.y, obs.vx, obs.vy } end
function reward(obs, event) return -1 end
function terminal(obs, event) return false end
)")),
            "");
}

// The generator a script keeps from reset is unbound afterwards (it would point at a generator
// the host may have destroyed).
TEST_F(AttackTest, KeptRngHandleIsRefusedOutsideReset) {
  EXPECT_THAT(episode(scenario(R"(
local kept
function reset(rng, world) kept = rng return { x = -0.5, y = -0.5, vx = 0, vy = 0 } end
function features(obs) return { obs.x + kept:uniform() * 0, obs.y, obs.vx, obs.vy } end
function reward(obs, event) return -1 end
function terminal(obs, event) return false end
)")),
              HasSubstr("rng: the generator is only usable while reset runs"));
}

// 3. Host code neither recurses nor copies unbounded script data.
TEST_F(AttackTest, HugeImportNamesAndDeclarationStringsAreRefusedCheaply) {
  EXPECT_THAT(run("import(('a'):rep(100000))"), HasSubstr("is not a module name (1 to 64"));
  EXPECT_LT(seconds, 1.0);
  EXPECT_THAT(episode("scenario { name = ('n'):rep(1000000), environment = 'mountain_car_3d' }"),
              HasSubstr("scenario.lua:1: scenario: 'name' is 1000000 bytes long, more than the limit of 256"));
  EXPECT_THAT(episode("for i = 1, 1e6 do continuous { name = 'x', min = 0, max = 1, cores = 2 } end"),
              HasSubstr("more than 256 continuous, discrete, agent and metric declarations"));
  EXPECT_THAT(episode("agent { name = 'a', min = 0, max = 1, count = 1e9 }"),
              HasSubstr("count = 1000000000 is more than the limit of 4096 actions"));
  EXPECT_THAT(episode("local v = {} for i = 1, 100000 do v[i] = i end agent { name = 'a', values = v }"),
              HasSubstr("values lists 100000 values, more than the limit of 4096"));
  // Names end up in model files: NUL, control characters and invalid UTF-8 are refused.
  EXPECT_THAT(episode("continuous { name = 'x\\0evil', min = 0, max = 1, cores = 2 }"),
              HasSubstr("'name' is not clean text: byte 1 is a control character (0x00)"));
  EXPECT_THAT(episode("agent { name = 'vx', unit = 'mm\\255', min = 0, max = 1, count = 2 }"),
              HasSubstr("'unit' is not clean text: byte 2 is not valid UTF-8"));
  // Names must be names of the model format: refused here, not after training.
  EXPECT_THAT(episode("agent { name = 'v x', min = 0, max = 1, count = 2 }"),
              HasSubstr("agent: name 'v x' is not a name of the model format"));
  EXPECT_THAT(episode("continuous { name = 'x', [('k'):rep(100000)] = 1 }"),
              HasSubstr("unknown key 'kkkk"));
}

// 4. The host's accesses to the tables it hands over are raw: a script's metamethods on obs,
// world and event never run in the host, and non-string keys are described, not converted.
TEST_F(AttackTest, MetamethodsOnHandedTablesNeverRunInTheHost) {
  EXPECT_EQ(episode(scenario(R"(
local trap = { __index = function() error('host read through __index') end,
               __newindex = function() error('host wrote through __newindex') end }
function reset(rng, world)
  setmetatable(world, trap)
  return { x = -0.5, y = -0.5, vx = 0, vy = 0 }
end
function features(obs)
  local s = { rawget(obs, 'x'), rawget(obs, 'y'), rawget(obs, 'vx'), rawget(obs, 'vy') }
  for k in pairs(obs) do rawset(obs, k, nil) end  -- the host must write every key again
  setmetatable(obs, trap)
  return s
end
function reward(obs, event) setmetatable(event, trap) return -1 end
function terminal(obs, event) return false end
)"),
                    5),
            "");
  EXPECT_THAT(episode(scenario(R"(
local loud = setmetatable({}, { __tostring = function() while true do end end })
function reset(rng, world) return { x = -0.5, y = -0.5, vx = 0, vy = 0, [loud] = 1 } end
function features(obs) return { obs.x, obs.y, obs.vx, obs.vy } end
function reward(obs, event) return -1 end
function terminal(obs, event) return false end
)")),
              HasSubstr("[a table value]: unknown key"));
  EXPECT_LT(seconds, 2.0);
}

// 4. Host allocations are not refused by the cap (they would raise outside a protected call and
// reach Lua's panic handler); the script's next allocation is.
TEST_F(AttackTest, HostWorkAtTheMemoryCapNeverPanics) {
  SandboxLimits l = small_limits();
  l.instructions = UINT64_MAX;
  Sandbox sandbox(dir_.path().string(), l);
  sandbox.run_file(write("local hog = {}\nfunction reward() hog[#hog + 1] = ('x'):rep(4000) .. #hog end"));
  lua_State* L = sandbox.state();
  // Fill the state to within a page of the cap, one 4 kB string per call.
  while (sandbox.memory_used() + 8192 < l.memory_bytes) {
    sandbox.push_env();
    lua_getfield(L, -1, "reward");
    lua_remove(L, -2);
    sandbox.call("reward", 0, 0);
  }
  {
    Sandbox::HostScope host(sandbox);  // the host fills a table past the cap: no panic
    lua_newtable(L);
    TableWriter w(L, -1);
    for (int i = 0; i < 300000; ++i) w.number(("key" + std::to_string(i)).c_str(), i);
    luaL_ref(L, LUA_REGISTRYINDEX);  // kept, so no collection makes room again
  }
  EXPECT_GT(sandbox.memory_used(), l.memory_bytes + (std::size_t{4} << 20));
  sandbox.push_env();
  lua_getfield(L, -1, "reward");
  lua_remove(L, -2);
  for (int i = 0; i < 10; ++i) {
    try {
      sandbox.call("reward", 0, 0);
    } catch (const ScriptError& e) {
      EXPECT_THAT(e.what(), HasSubstr("reward: stopped: memory cap of 16 MiB exceeded at"));
      EXPECT_THAT(e.what(), HasSubstr("script.lua:2"));
      return;
    }
    sandbox.push_env();
    lua_getfield(L, -1, "reward");
    lua_remove(L, -2);
  }
  FAIL() << "the script's allocations past the cap were not refused";
}

// Lua 5.3 frees the new metatable of an all-weak table while it is in use (a use after free
// found by fsrl_lua_fuzz, reproduced with the plain lua5.3 interpreter): a weak table's
// metatable cannot be replaced.
TEST_F(AttackTest, WeakTableMetatablesAreNeverReplaced) {
  EXPECT_THAT(run("local t = setmetatable({}, {__mode = 'kv'}) setmetatable(t, {__mode = 'kv'})"),
              HasSubstr("setmetatable: the metatable of a weak table (__mode) cannot be replaced"));
  EXPECT_THAT(run("local mt = {} local t = setmetatable({}, mt) mt.__mode = 'kv' setmetatable(t, nil)"),
              HasSubstr("cannot be replaced"));
  // The fuzzer's scenario: it crashed the trainer within two episodes; now a clean error.
  SandboxLimits l = small_limits();
  l.instructions = UINT64_MAX;
  EXPECT_THAT(episode(scenario(R"(
local world_kept
function reset(rng, world) world_kept = world return { x = -0.5, y = -0.5, vx = 0, vy = 0 } end
function features(obs)
  setmetatable(world_kept, {__mode = 'kv'})
  return { obs.x, obs.y, obs.vx, obs.vy }
end
function reward(obs, event) return -1 end
function terminal(obs, event) local s = 'x' for k = 1, 20 do s = s .. s end return false end
)"), 20, l),
              HasSubstr("cannot be replaced"));
  // Weak tables themselves still work.
  EXPECT_EQ(run("local cache = setmetatable({}, {__mode = 'k'}) cache[{}] = 1 local mt = getmetatable(cache)"), "");
}

// 5. C loops on script-controlled sizes: refused up front, in well under a second.
TEST_F(AttackTest, CLoopsOnScriptSizesAreBoundedUpFront) {
  SandboxLimits l = small_limits();
  l.seconds = 30;  // the watchdog must not be what stops these
  EXPECT_EQ(run("assert(string.rep('', math.maxinteger) == '' and ('x'):rep(0) == '')", l), "");
  EXPECT_EQ(run("assert(('ab'):rep(3, ',') == 'ab,ab,ab')", l), "");
  EXPECT_THAT(run("local s = string.rep('x', math.maxinteger)", l),
              HasSubstr("memory cap of 16 MiB exceeded (string.rep of 9223372036854775807 copies of 1 bytes)"));
  EXPECT_THAT(run("pcall(string.rep, '', 2, ('x'):rep(1e9)) ok = 1", l), HasSubstr("memory cap"));
  const char* huge_len = "local t = setmetatable({}, { __len = function() return 2^62 end })\n";
  EXPECT_THAT(run(std::string(huge_len) + "table.insert(t, 1, 'x')", l),
              HasSubstr("table.insert: 4611686018427387904 elements exceed the sandbox's limit of 1048576"));
  EXPECT_THAT(run(std::string(huge_len) + "table.remove(t, 1)", l), HasSubstr("table.remove: 4611686018427387904 elements"));
  EXPECT_THAT(run(std::string(huge_len) + "table.sort(t)", l), HasSubstr("table.sort: 4611686018427387904 elements"));
  EXPECT_THAT(run("table.move({}, 1, math.maxinteger, 2)", l), HasSubstr("table.move: 9223372036854775807 elements"));
  EXPECT_THAT(run("table.move({}, math.mininteger, math.maxinteger, 1)", l),
              HasSubstr("table.move: 18446744073709551616 elements"));
  EXPECT_THAT(run("table.concat(setmetatable({}, { __index = rawlen }), '', 1, math.maxinteger)", l),
              HasSubstr("table.concat: 9223372036854775807 elements"));
  EXPECT_EQ(run("local t = {3, 1, 2} table.sort(t) assert(t[1] == 1 and table.concat(t, ',') == '1,2,3')\n"
                "table.insert(t, 4) table.insert(t, 1, 0) assert(table.remove(t) == 4 and #t == 4)\n"
                "assert(table.move({1, 2}, 1, 2, 2)[2] == 1)", l),
            "");
  EXPECT_LT(seconds, 1.0);
}

// 6. The wall-clock limit holds whatever one instruction costs: after the deadline the very next
// instruction stops the call, in the main thread and in coroutines.
TEST_F(AttackTest, SlowInstructionsCannotStretchTheWallClockLimit) {
  SandboxLimits l = small_limits();
  l.memory_bytes = std::size_t{64} << 20;
  l.instructions = UINT64_MAX;
  l.seconds = 0.3;
  // Comparing two 8 MiB strings of NUL bytes costs milliseconds per instruction.
  const std::string slow = "local a = ('\\0'):rep(8e6) local b = ('\\0'):rep(8e6)\n";
  EXPECT_THAT(run(slow + "while true do local _ = a < b end", l), HasSubstr("wall-clock limit of 0.3 s exceeded"));
  EXPECT_LT(seconds, 0.3 + 0.5);
  EXPECT_THAT(run(slow + "coroutine.wrap(function() while true do local _ = a < b end end)()", l),
              HasSubstr("wall-clock limit of 0.3 s exceeded"));
  EXPECT_LT(seconds, 0.3 + 0.5);
  EXPECT_THAT(run(slow + "local co = coroutine.create(function() while true do local _ = a <= b end end)\n"
                  "coroutine.resume(co)", l),
              HasSubstr("wall-clock limit of 0.3 s exceeded"));
  EXPECT_LT(seconds, 0.3 + 0.5);
  // A load whose reader hands over large pieces: each reader call is a Lua call the hook stops.
  EXPECT_THAT(run("local piece = ('local x = 1 '):rep(2e5)\n"
                  "while true do load(function() return piece end) end", l),
              HasSubstr("wall-clock limit of 0.3 s exceeded"));
  EXPECT_LT(seconds, 0.3 + 0.5);
}

// 6. A stop request interrupts a running call within kStopSeconds plus the watchdog's period.
TEST_F(AttackTest, StopInterruptsARunningCall) {
  std::atomic<bool> stop{false};
  SandboxLimits l = small_limits();
  l.instructions = UINT64_MAX;
  l.seconds = 60;
  l.stop = &stop;
  std::thread signal([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    stop = true;
  });
  Sandbox sandbox(dir_.path().string(), l);
  const auto t0 = Clock::now();
  try {
    sandbox.run_file(write("while true do end"));
    ADD_FAILURE() << "not interrupted";
  } catch (const Interrupted& e) {
    EXPECT_THAT(e.what(), HasSubstr("stopped: interrupted (a stop was requested: Ctrl-C or SIGTERM)"));
  }
  signal.join();
  EXPECT_LT(seconds_since(t0), 0.2 + kStopSeconds + 0.5);
}

// A valid 160 x 160 x 160 x 2 grid for the kick's three agents: 393 million weights.
const char* const kBigGrid = R"(scenario { name = "big", environment = "inwalk_kick" }
state {
  continuous { name = "rho", min = 0, max = 1, cores = 160 },
  continuous { name = "gamma", min = 0, max = 1, cores = 160 },
  continuous { name = "phi", min = 0, max = 1, cores = 160 },
  discrete { name = "phaseType", values = 2 },
}
agents {
  agent { name = "vx", unit = "mm/s", min = 0, max = 1, count = 16 },
  agent { name = "vy", unit = "mm/s", min = 0, max = 1, count = 15 },
  agent { name = "vtheta", unit = "deg/s", min = 0, max = 1, count = 17 },
}
)";

// 7. Sizes from declarations are checked before anything is allocated from them.
TEST_F(AttackTest, ModelSizeIsCheckedFromTheDeclarations) {
  EXPECT_THAT(episode(kBigGrid),
              HasSubstr("scenario.lua:8: agents: the model would have 8192000 features (state at line 2) x 48 "
                        "actions (the agents' actions together, agents at line 8) = 393216000 weights, more "
                        "than the limit of 268435456"));
  EXPECT_THAT(episode(R"(scenario { name = "joint", environment = "inwalk_kick" }
agents { decomposition = "centralized",
  agent { name = "vx", min = 0, max = 1, count = 4096 },
  agent { name = "vy", min = 0, max = 1, count = 4096 },
  agent { name = "vtheta", min = 0, max = 1, count = 4096 },
}
state { continuous { name = "rho", min = 0, max = 1, cores = 3 } }
)"),
              HasSubstr("scenario.lua:7: state: a centralized agent over the product of the agents' actions "
                        "would have more than 65536 joint actions"));
  EXPECT_LT(seconds, 1.0);
}

// The same grid through the CLI under a 2 GB address-space cap: a message, never bad_alloc.
TEST_F(AttackTest, OversizedModelFailsUnderAnAddressSpaceCap) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "AddressSanitizer reserves terabytes of shadow memory: no address-space cap";
#endif
  const std::string path = write(kBigGrid, "big.lua");
  const auto r = test::run_command("ulimit -v 2000000; " + std::string(FSRL_TRAIN_CLI) + " train " + path +
                                   " -o " + dir_.file("o") + " -q --no-plot 2>&1");
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_THAT(r.output, HasSubstr("big.lua:8: agents: the model would have 8192000 features"));
  EXPECT_THAT(r.output, Not(HasSubstr("bad_alloc")));
}

// 8. A memory-cap stop names the script and line.
TEST_F(AttackTest, MemoryCapStopNamesScriptAndLine) {
  SandboxLimits l = small_limits();
  l.instructions = UINT64_MAX;
  const std::string m = run("local t = {}\nfor i = 1, 1e9 do t[i] = {i} end", l);
  EXPECT_THAT(m, HasSubstr("stopped: memory cap of 16 MiB exceeded at "));
  EXPECT_THAT(m, HasSubstr("script.lua:2"));
}

// 9. Every module a scenario uses is in its hash: imports happen only while it loads.
TEST_F(AttackTest, ImportAfterLoadingIsRefused) {
  write("return { bonus = 1 }", "late.lua");
  EXPECT_THAT(episode(scenario(R"(
function reset(rng, world) return { x = -0.5, y = -0.5, vx = 0, vy = 0 } end
function features(obs) return { obs.x, obs.y, obs.vx, obs.vy } end
function reward(obs, event) return -import('late').bonus end
function terminal(obs, event) return false end
)")),
              HasSubstr("import: modules are imported while the scenario loads"));
  // Imported at the top level, the module is part of the hash.
  const std::string with = scenario(std::string("local late = import 'late'\n") + kPlainFunctions);
  const std::string path = write(with, "hashed.lua");
  const std::string before = Scenario::load(path)->spec().hash;
  write("return { bonus = 2 }", "late.lua");
  EXPECT_NE(Scenario::load(path)->spec().hash, before);
}

// Script files are regular files of bounded size: a FIFO or a device cannot block or stream.
TEST_F(AttackTest, ScriptFilesMustBeSmallRegularFiles) {
  EXPECT_THAT(run("import 'fifo'"), HasSubstr("cannot read scenario file"));
  ASSERT_EQ(mkfifo(dir_.file("fifo.lua").c_str(), 0600), 0);
  EXPECT_THAT(run("import 'fifo'"), HasSubstr("fifo.lua': not a regular file"));
  std::filesystem::create_symlink("/dev/zero", dir_.file("zero.lua"));
  EXPECT_THAT(run("import 'zero'"), HasSubstr("zero.lua': not a regular file"));
  std::ofstream(dir_.file("big.lua")) << std::string(kMaxScriptBytes + 1, '-');
  EXPECT_THAT(run("import 'big'"), HasSubstr("more than the limit of 4 MiB"));
  EXPECT_LT(seconds, 1.0);
}

using AttackDeathTest = AttackTest;

// A C function that cannot be interrupted ends the process (exit code, message) within the
// limit plus kWatchdogGraceSeconds, never by a signal.
TEST_F(AttackDeathTest, UninterruptibleCEndsTheProcessWithinTheGrace) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  SandboxLimits l = small_limits();
  l.seconds = 0.3;
  EXPECT_EXIT(
      {
        const auto t0 = Clock::now();
        std::thread timer([t0] {  // a second exit code if the grace does not hold
          while (seconds_since(t0) < 0.3 + kWatchdogGraceSeconds + 1.0) {
            std::this_thread::sleep_for(std::chrono::milliseconds(10));
          }
          test::exit_now(99);
        });
        timer.detach();
        run("stall(60)", l);
      },
      ::testing::ExitedWithCode(kWatchdogExitCode),
      "scenario .*script.lua: a single operation ran longer than the wall-clock limit of 0.3 s");
}

// The owner decides what a stuck call means: the library reports it with the exit code it
// suggests and never ends the process itself.
TEST_F(AttackDeathTest, AStuckCallIsReportedToItsOwnerWhoDecides) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  SandboxLimits l = small_limits();
  l.seconds = 0.3;
  l.on_stuck = [](int code, const char* message) {
    std::fprintf(stderr, "owner got code %d: %s\n", code, message);
    test::exit_now(42);
  };
  EXPECT_EXIT(run("stall(60)", l), ::testing::ExitedWithCode(42),
              "owner got code 3: fsrl: scenario .*script.lua: a single operation ran longer");
  // No handler: the message, and the process goes on (here a timer ends it with its own code).
  l.on_stuck = nullptr;
  EXPECT_EXIT(
      {
        std::thread([] {
          std::this_thread::sleep_for(std::chrono::duration<double>(0.3 + kWatchdogGraceSeconds + 1.0));
          test::exit_now(7);
        }).detach();
        run("stall(60)", l);
      },
      ::testing::ExitedWithCode(7), "cannot be interrupted.*\\[no handler: the call runs on\\]");
}

TEST_F(AttackDeathTest, StopEndsAProcessStuckInC) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        static std::atomic<bool> stop{false};
        SandboxLimits l = small_limits();
        l.seconds = 60;
        l.stop = &stop;
        std::thread([] {
          std::this_thread::sleep_for(std::chrono::milliseconds(100));
          stop = true;
          std::this_thread::sleep_for(std::chrono::milliseconds(1000));
          test::exit_now(99);  // the stop took longer than a second
        }).detach();
        run("stall(60)", l);
      },
      ::testing::ExitedWithCode(kInterruptExitCode), "a single operation was running when a stop was requested");
}

// Ctrl-C and SIGTERM stop a training run within a second while its script is busy matching
// patterns (counted against the limits, so interrupted like a Lua loop), and the last
// checkpoint is intact.
class StopSignalTest : public AttackTest, public ::testing::WithParamInterface<int> {};

TEST_P(StopSignalTest, StopsATrainingBusyInPatternsWithinASecond) {
  const std::string path = write(scenario(R"(
local episodes = 0
local s = ("a"):rep(1500)
function reset(rng, world) episodes = episodes + 1 return { x = -0.5, y = -0.5, vx = 0, vy = 0 } end
function features(obs)
  if episodes > 3 then s:find(".-b") end
  return { obs.x, obs.y, obs.vx, obs.vy }
end
function reward(obs, event) return -1 end
function terminal(obs, event) return obs.x > 0.5 or obs.steps > 20 end
)"), "busy.lua");
  const std::string out = dir_.file("run");
  test::ChildProcess child({FSRL_TRAIN_CLI, "train", path, "-o", out, "--episodes", "1000",
                            "--checkpoint-every", "1", "-q", "--no-plot"},
                           dir_.file("out.txt"), dir_.file("err.txt"));
  const std::string ckpt = out + "/checkpoints/trial-01.ckpt.h5";
  for (int i = 0; i < 500 && !std::filesystem::exists(ckpt); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // now in string.find
  const auto t0 = Clock::now();
  child.kill(GetParam());
  EXPECT_EQ(child.wait(), kInterruptExitCode) << test::read_file(dir_.file("err.txt"));
  EXPECT_LT(seconds_since(t0), 1.0);
  EXPECT_GE(read_checkpoint(ckpt).next_episode, 3);
}

INSTANTIATE_TEST_SUITE_P(Signals, StopSignalTest, ::testing::Values(SIGINT, SIGTERM));

}  // namespace
}  // namespace fsrl::trainer
