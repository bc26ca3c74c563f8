#pragma once
/// @file
/// The host's view of Lua tables: a TableWriter fills a reused table (observations, events, the
/// world description) without allocating after the first call; a TableReader checks a table a
/// script returned (types, finite numbers, no unknown or missing key), naming the key and the
/// script function's file and line in every error (ScriptError). Both use raw accesses only,
/// so no metamethod a script sets on these tables runs; use them inside a Sandbox::HostScope.
/// Thread safety: as the Sandbox they belong to.

#include <set>
#include <string>

#include "fsrl/trainer/lua_sandbox.h"

namespace fsrl::trainer {

/// A short description of the Lua value at `index` for a message, written to `out` (always
/// terminated): a string quoted, escaped and cut at 48 bytes ('na\x1bme'), a number, true,
/// false, nil, or the type ("a table value"). Runs no metamethod and never raises.
void describe_value(lua_State* L, int index, char* out, std::size_t size);

class TableWriter {
 public:
  /// Writes into the table at stack `index` of `L`.
  TableWriter(lua_State* L, int index);
  void number(const char* key, double value);
  void boolean(const char* key, bool value);
  void string(const char* key, const char* value);
  void clear(const char* key);
  /// The subtable `key` (created on first use, then reused), to write into.
  TableWriter child(const char* key);
  /// Pops the subtable a child() pushed; call when done with it.
  void done();

 private:
  lua_State* L_;
  int index_;
};

class TableReader {
 public:
  /// Reads the table at stack `index`; `where` prefixes every error ("file:12: reset returned").
  TableReader(lua_State* L, int index, std::string where, std::string path = {});
  ~TableReader();
  TableReader(TableReader&& other) noexcept;
  TableReader(const TableReader&) = delete;
  TableReader& operator=(const TableReader&) = delete;
  TableReader& operator=(TableReader&&) = delete;
  /// A required finite number. @throws ScriptError naming the key
  double number(const char* key);
  /// A required subtable, read by the returned reader (finish() it before reading on).
  TableReader table(const char* key);
  /// @throws ScriptError if the table has a key that was not read.
  void finish();

 private:
  [[noreturn]] void fail(const std::string& key, const std::string& what) const;
  lua_State* L_;
  int index_;
  std::string where_, path_;
  std::set<std::string> read_;
  bool pushed_ = false;
};

}  // namespace fsrl::trainer
