// The neutral records over Lua tables (fsrl/scenario/lua_table.h) in a real Lua state: a writer
// fills and reuses tables with raw accesses, a reader checks types, finiteness and unknown keys
// with the key's path in the message, and neither runs a metamethod a script has set.
#include "fsrl/scenario/lua_table.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <lua.hpp>

#include <cmath>
#include <string>

namespace fsrl::trainer {
namespace {

using ::testing::HasSubstr;

class LuaTableTest : public ::testing::Test {
 protected:
  LuaTableTest() : L_(luaL_newstate()) { luaL_openlibs(L_); }
  ~LuaTableTest() override { lua_close(L_); }
  // Runs `chunk`, which returns one value, and leaves it on the stack.
  void push(const char* chunk) {
    ASSERT_EQ(luaL_dostring(L_, chunk), LUA_OK) << lua_tostring(L_, -1);
  }
  // The error reading the table on top of the stack with `read`, or "".
  template <class Read>
  std::string read_error(Read&& read) {
    try {
      TableReader r(L_, -1, "s.lua:3: reset returned");
      read(r);
      r.finish();
    } catch (const ScriptError& e) {
      return e.what();
    }
    return "";
  }
  lua_State* L_;
};

// A metatable whose every metamethod raises: any non-raw access would fail the test.
constexpr const char* kTrapped = R"(
  local trap = function() error("a metamethod ran") end
  return setmetatable({}, { __index = trap, __newindex = trap, __len = trap, __pairs = trap,
                            __tostring = trap, __name = "evil" })
)";

TEST_F(LuaTableTest, TheWriterFillsAndReusesTablesRawly) {
  push(kTrapped);
  {
    TableWriter w(L_, -1);
    w.number("x", 1.5);
    w.boolean("touched", true);
    w.string("foot", "left");
    RecordWriter& ball = w.child("ball");
    ball.number("z", -2);
    ball.done();
  }
  const void* ball_table = nullptr;
  lua_pushstring(L_, "ball");
  ASSERT_EQ(lua_rawget(L_, -2), LUA_TTABLE);
  ball_table = lua_topointer(L_, -1);
  lua_pushstring(L_, "z");
  lua_rawget(L_, -2);
  EXPECT_EQ(lua_tonumber(L_, -1), -2);
  lua_pop(L_, 2);
  {
    TableWriter w(L_, -1);
    RecordWriter& ball = w.child("ball");  // the same table again: nothing allocated
    ball.number("z", 7);
    ball.done();
    w.clear("foot");
  }
  lua_pushstring(L_, "ball");
  lua_rawget(L_, -2);
  EXPECT_EQ(lua_topointer(L_, -1), ball_table);
  lua_pop(L_, 1);
  lua_pushstring(L_, "foot");
  EXPECT_EQ(lua_rawget(L_, -2), LUA_TNIL);
  lua_pop(L_, 1);
  lua_pushstring(L_, "touched");
  lua_rawget(L_, -2);
  EXPECT_TRUE(lua_toboolean(L_, -1));
}

TEST_F(LuaTableTest, TheReaderChecksEveryKeyAndNamesItsPath) {
  push("return { robot = { x = 1, y = 2 }, n = 3 }");
  double sum = 0;
  EXPECT_EQ(read_error([&](TableReader& r) {
              RecordReader& robot = r.table("robot");
              sum = robot.number("x") + robot.number("y");
              robot.finish();
              sum += r.number("n");
            }),
            "");
  EXPECT_EQ(sum, 6);
  push("return { robot = { x = 1, y = 0/0 } }");
  EXPECT_THAT(read_error([](TableReader& r) { r.table("robot").number("y"); }),
              HasSubstr("s.lua:3: reset returned robot.y: expected a finite number, got"));
  push("return { robot = { x = '1' } }");
  EXPECT_EQ(read_error([](TableReader& r) { r.table("robot").number("x"); }),
            "s.lua:3: reset returned robot.x: expected a number, got string");
  push("return { robot = 5 }");
  EXPECT_EQ(read_error([](TableReader& r) { r.table("robot"); }),
            "s.lua:3: reset returned robot: expected a table, got number");
  push("return { }");
  EXPECT_EQ(read_error([](TableReader& r) { r.number("n"); }),
            "s.lua:3: reset returned n: missing (expected a number)");
  push("return { n = 1, spin = 2 }");
  EXPECT_EQ(read_error([](TableReader& r) { r.number("n"); }),
            "s.lua:3: reset returned spin: unknown key (expected: n)");
  push("return { n = 1, [true] = 2 }");
  EXPECT_EQ(read_error([](TableReader& r) { r.number("n"); }),
            "s.lua:3: reset returned [true]: unknown key (expected: n)");
}

TEST_F(LuaTableTest, TheReaderRunsNoMetamethod) {
  push(kTrapped);
  // __index would answer every key; a raw read finds none.
  EXPECT_EQ(read_error([](TableReader& r) { r.number("x"); }),
            "s.lua:3: reset returned x: missing (expected a number)");
}

TEST_F(LuaTableTest, DescribedValuesAreShortCleanAndRunNoMetamethod) {
  char out[96];
  auto described = [&](const char* chunk) {
    push(chunk);
    describe_value(L_, -1, out, sizeof out);
    lua_pop(L_, 1);
    return std::string(out);
  };
  EXPECT_EQ(described("return 'na\\27me'"), "'na\\x1bme'");
  EXPECT_EQ(described("return 42"), "42");
  EXPECT_EQ(described("return 0.5"), "0.5");
  EXPECT_EQ(described("return false"), "false");
  EXPECT_EQ(described("return nil"), "nil");
  EXPECT_EQ(described(kTrapped), "a table value");  // neither __tostring nor __name
  EXPECT_EQ(described("return ('x'):rep(10000)"), "'" + std::string(48, 'x') + "... (9952 more bytes)'");
  char tiny[4];
  push("return 'abcdef'");
  describe_value(L_, -1, tiny, sizeof tiny);
  EXPECT_EQ(std::string(tiny), "'ab");  // cut to the buffer, always terminated
}

}  // namespace
}  // namespace fsrl::trainer
