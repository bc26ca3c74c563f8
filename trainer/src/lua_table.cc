#include "fsrl/trainer/lua_table.h"

#include <lua.hpp>

#include <cmath>
#include <sstream>

namespace fsrl::trainer {

TableWriter::TableWriter(lua_State* L, int index) : L_(L), index_(lua_absindex(L, index)) {}

void TableWriter::number(const char* key, double value) {
  lua_pushnumber(L_, value);
  lua_setfield(L_, index_, key);
}

void TableWriter::boolean(const char* key, bool value) {
  lua_pushboolean(L_, value);
  lua_setfield(L_, index_, key);
}

void TableWriter::string(const char* key, const char* value) {
  lua_pushstring(L_, value);
  lua_setfield(L_, index_, key);
}

void TableWriter::clear(const char* key) {
  lua_pushnil(L_);
  lua_setfield(L_, index_, key);
}

TableWriter TableWriter::child(const char* key) {
  if (lua_getfield(L_, index_, key) != LUA_TTABLE) {
    lua_pop(L_, 1);
    lua_newtable(L_);
    lua_pushvalue(L_, -1);
    lua_setfield(L_, index_, key);
  }
  return TableWriter(L_, -1);
}

void TableWriter::done() { lua_remove(L_, index_); }

TableReader::TableReader(lua_State* L, int index, std::string where, std::string path)
    : L_(L), index_(lua_absindex(L, index)), where_(std::move(where)), path_(std::move(path)) {
  if (!lua_istable(L_, index_)) {
    fail("", std::string("expected a table, got ") + luaL_typename(L_, index_));
  }
}

TableReader::~TableReader() {
  if (pushed_) lua_remove(L_, index_);
}

TableReader::TableReader(TableReader&& other) noexcept
    : L_(other.L_), index_(other.index_), where_(std::move(other.where_)),
      path_(std::move(other.path_)), read_(std::move(other.read_)), pushed_(other.pushed_) {
  other.pushed_ = false;
}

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

TableReader TableReader::table(const char* key) {
  read_.insert(key);
  lua_pushstring(L_, key);
  const int type = lua_rawget(L_, index_);
  if (type != LUA_TTABLE) {
    lua_pop(L_, 1);
    fail(key, type == LUA_TNIL ? "missing (expected a table)"
                               : std::string("expected a table, got ") + lua_typename(L_, type));
  }
  TableReader child(L_, -1, where_, path_.empty() ? key : path_ + "." + key);
  child.pushed_ = true;
  return child;
}

void TableReader::finish() {
  lua_pushnil(L_);
  while (lua_next(L_, index_) != 0) {
    lua_pop(L_, 1);
    std::string key;
    if (lua_type(L_, -1) == LUA_TSTRING) {
      key = lua_tostring(L_, -1);
      if (read_.count(key)) continue;
    } else {
      lua_pushvalue(L_, -1);
      key = std::string("[") + luaL_tolstring(L_, -1, nullptr) + "]";
      lua_pop(L_, 2);
    }
    lua_pop(L_, 1);
    std::string known;
    for (const auto& k : read_) known += (known.empty() ? "" : ", ") + k;
    fail(key, "unknown key (expected: " + known + ")");
  }
}

}  // namespace fsrl::trainer
