#include "fsrl/scenario/lua_table.h"

#include <lua.hpp>

#include <cmath>
#include <cstdio>
#include <sstream>

#include "fsrl/text.h"

namespace fsrl::trainer {

void describe_value(lua_State* L, int index, char* out, std::size_t size) {
  if (size == 0) return;
  switch (lua_type(L, index)) {
    case LUA_TSTRING: {
      std::size_t len = 0;
      const char* s = lua_tolstring(L, index, &len);
      std::snprintf(out, size, "'%s'", fsrl::escape_text(std::string_view(s, len), 48).c_str());
      break;
    }
    case LUA_TNUMBER:
      if (lua_isinteger(L, index)) {
        std::snprintf(out, size, "%lld", static_cast<long long>(lua_tointeger(L, index)));
      } else {
        std::snprintf(out, size, "%.14g", static_cast<double>(lua_tonumber(L, index)));
      }
      break;
    case LUA_TBOOLEAN:
      std::snprintf(out, size, "%s", lua_toboolean(L, index) ? "true" : "false");
      break;
    case LUA_TNIL:
    case LUA_TNONE:
      std::snprintf(out, size, "nil");
      break;
    default:
      std::snprintf(out, size, "a %s value", lua_typename(L, lua_type(L, index)));
  }
}

TableWriter::TableWriter(lua_State* L, int index) : L_(L), index_(lua_absindex(L, index)) {}
TableWriter::~TableWriter() = default;

// Every write is raw: a script's __index or __newindex on the tables it is handed never runs.
void TableWriter::number(const char* key, double value) {
  lua_pushstring(L_, key);
  lua_pushnumber(L_, value);
  lua_rawset(L_, index_);
}

void TableWriter::boolean(const char* key, bool value) {
  lua_pushstring(L_, key);
  lua_pushboolean(L_, value);
  lua_rawset(L_, index_);
}

void TableWriter::string(const char* key, const char* value) {
  lua_pushstring(L_, key);
  lua_pushstring(L_, value);
  lua_rawset(L_, index_);
}

void TableWriter::clear(const char* key) {
  lua_pushstring(L_, key);
  lua_pushnil(L_);
  lua_rawset(L_, index_);
}

RecordWriter& TableWriter::child(const char* key) {
  lua_checkstack(L_, 4);
  lua_pushstring(L_, key);
  if (lua_rawget(L_, index_) != LUA_TTABLE) {
    lua_pop(L_, 1);
    lua_newtable(L_);
    lua_pushstring(L_, key);
    lua_pushvalue(L_, -2);
    lua_rawset(L_, index_);
  }
  if (!child_) child_ = std::make_unique<TableWriter>(L_, -1);
  child_->index_ = lua_absindex(L_, -1);
  return *child_;
}

void TableWriter::done() { lua_remove(L_, index_); }

TableReader::TableReader(lua_State* L, int index, std::string where, std::string path)
    : L_(L), index_(lua_absindex(L, index)), where_(std::move(where)), path_(std::move(path)) {
  if (!lua_istable(L_, index_)) {
    fail("", std::string("expected a table, got ") + luaL_typename(L_, index_));
  }
}

TableReader::~TableReader() {
  release_child();  // above this table on the stack: first
  if (pushed_) lua_remove(L_, index_);
}

void TableReader::release_child() { child_.reset(); }

void TableReader::fail(const std::string& key, const std::string& what) const {
  std::string name = path_;
  if (!key.empty()) name += (name.empty() ? "" : ".") + key;
  throw ScriptError(where_ + (name.empty() ? "" : " " + name) + ": " + what);
}

double TableReader::number(const char* key) {
  read_.insert(key);
  lua_pushstring(L_, key);
  const int type = lua_rawget(L_, index_);
  if (type == LUA_TNIL) {
    lua_pop(L_, 1);
    fail(key, "missing (expected a number)");
  }
  if (type != LUA_TNUMBER) {
    const std::string got = lua_typename(L_, type);
    lua_pop(L_, 1);
    fail(key, "expected a number, got " + got);
  }
  const double v = lua_tonumber(L_, -1);
  lua_pop(L_, 1);
  if (!std::isfinite(v)) {
    std::ostringstream s;
    s << "expected a finite number, got " << v;
    fail(key, s.str());
  }
  return v;
}

bool TableReader::present(const char* key) {
  lua_pushstring(L_, key);
  const bool there = lua_rawget(L_, index_) != LUA_TNIL;
  lua_pop(L_, 1);
  return there;
}

RecordReader& TableReader::table(const char* key) {
  release_child();
  read_.insert(key);
  lua_pushstring(L_, key);
  const int type = lua_rawget(L_, index_);
  if (type != LUA_TTABLE) {
    lua_pop(L_, 1);
    fail(key, type == LUA_TNIL ? "missing (expected a table)"
                               : std::string("expected a table, got ") + lua_typename(L_, type));
  }
  child_ = std::make_unique<TableReader>(L_, -1, where_, path_.empty() ? key : path_ + "." + key);
  child_->pushed_ = true;
  return *child_;
}

void TableReader::finish() {
  lua_pushnil(L_);
  while (lua_next(L_, index_) != 0) {
    lua_pop(L_, 1);
    std::string key;
    if (lua_type(L_, -1) == LUA_TSTRING) {
      std::size_t len = 0;
      const char* s = lua_tolstring(L_, -1, &len);
      key.assign(s, len);
      if (read_.count(key)) continue;
      key = fsrl::escape_text(key, 48);
    } else {
      char shown[96];
      describe_value(L_, -1, shown, sizeof shown);
      key = std::string("[") + shown + "]";
    }
    lua_pop(L_, 1);
    std::string known;
    for (const auto& k : read_) known += (known.empty() ? "" : ", ") + k;
    fail(key, "unknown key (expected: " + known + ")");
  }
}

}  // namespace fsrl::trainer
