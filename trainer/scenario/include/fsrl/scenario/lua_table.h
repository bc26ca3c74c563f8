#pragma once
/// @file
/// The neutral records (record.h) over Lua tables: a TableWriter fills a reused table
/// (observations, events, the world description) without allocating after the first call; a
/// TableReader checks a table a script returned (types, finite numbers, no unknown or missing key), naming the key and the
/// script function's file and line in every error (ScriptError). Both use raw accesses only,
/// so no metamethod a script sets on these tables runs; use them inside a Sandbox::HostScope.
/// Thread safety: as the Sandbox they belong to.

#include <memory>
#include <set>
#include <string>

#include "fsrl/scenario/lua_sandbox.h"
#include "fsrl/learning/record.h"

namespace fsrl::trainer {

/// A short description of the Lua value at `index` for a message, written to `out` (always
/// terminated): a string quoted, escaped and cut at 48 bytes ('na\x1bme'), a number, true,
/// false, nil, or the type ("a table value"). Runs no metamethod and never raises.
void describe_value(lua_State* L, int index, char* out, std::size_t size);

class TableWriter final : public RecordWriter {
 public:
  /// Writes into the table at stack `index` of `L`.
  TableWriter(lua_State* L, int index);
  ~TableWriter();
  void number(const char* key, double value) override;
  void boolean(const char* key, bool value) override;
  void string(const char* key, const char* value) override;
  void clear(const char* key) override;
  /// Pushes the subtable `key` (created on first use, then reused) and returns its writer.
  RecordWriter& child(const char* key) override;
  /// Pops the subtable child() pushed.
  void done() override;

 private:
  lua_State* L_;
  int index_;
  std::unique_ptr<TableWriter> child_;  // made on first use, retargeted after
};

class TableReader final : public RecordReader {
 public:
  /// Reads the table at stack `index`; `where` prefixes every error ("file:12: reset returned").
  TableReader(lua_State* L, int index, std::string where, std::string path = {});
  ~TableReader();
  TableReader(const TableReader&) = delete;
  TableReader& operator=(const TableReader&) = delete;
  /// A required finite number. @throws ScriptError naming the key
  double number(const char* key) override;
  /// Pushes the required subtable `key` (popping the one read before) and returns its reader.
  RecordReader& table(const char* key) override;
  /// @throws ScriptError if the table has a key that was not read.
  void finish() override;
  /// Whether the table holds `key` (read rawly).
  bool present(const char* key) override;

 private:
  [[noreturn]] void fail(const std::string& key, const std::string& what) const;
  void release_child();
  lua_State* L_;
  int index_;
  std::string where_, path_;
  std::set<std::string> read_;
  bool pushed_ = false;                 // this reader's table was pushed by its parent
  std::unique_ptr<TableReader> child_;  // the subtable read last, if still pushed
};

}  // namespace fsrl::trainer
