#pragma once
/// @file
/// The neutral records an environment and a task exchange: an environment writes observations,
/// events and its world description into a RecordWriter and reads an episode's start from a
/// RecordReader, without knowing who is on the other side. The Lua scenario implements them
/// over Lua tables (lua_table.h); C++ tasks and bindings implement them over their own data.
///
/// A record maps string keys to numbers, booleans, strings and sub-records. One sub-record is
/// open at a time per record: child()/table() open it, done()/finish() close it.
/// Thread safety: as the object implementing them.

#include <map>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>

#include "fsrl/error.h"

namespace fsrl::trainer {

/// Bad data from a task or script: a missing, unknown or mistyped key, a value out of range.
/// The message names the key and, for scripts, the file and line. The kind of fsrl::Error that
/// callers tell apart (the command line: exit code 3, other Errors 1).
class ScriptError : public Error {
 public:
  using Error::Error;
};

class RecordWriter {
 public:
  virtual void number(const char* key, double value) = 0;
  virtual void boolean(const char* key, bool value) = 0;
  virtual void string(const char* key, const char* value) = 0;
  /// Removes `key` (a value of an earlier write that no longer holds).
  virtual void clear(const char* key) = 0;
  /// The sub-record `key` (created on first use, then reused), written until its done().
  virtual RecordWriter& child(const char* key) = 0;
  /// Closes this sub-record.
  virtual void done() = 0;

 protected:
  ~RecordWriter() = default;
};

class RecordReader {
 public:
  /// A required finite number. @throws ScriptError naming the key.
  virtual double number(const char* key) = 0;
  /// A required sub-record, read until its finish(). @throws ScriptError naming the key.
  virtual RecordReader& table(const char* key) = 0;
  /// @throws ScriptError if the record has a key that was not read.
  virtual void finish() = 0;
  /// Whether the record holds `key`, for an optional value (read it then, or finish() refuses it).
  virtual bool present(const char* key) = 0;

 protected:
  ~RecordReader() = default;
};

/// A record as plain C++ data, for tasks written in C++ (and bindings): write a start into it
/// for Environment::reset, or hand it to Environment::observe and read what was written.
/// Booleans read as numbers 1 and 0 with get(). Not real-time (it allocates on first writes).
class Record final : public RecordWriter, public RecordReader {
 public:
  /// `name` prefixes the keys in error messages ("start.robot.x: missing").
  explicit Record(std::string name = "record") : name_(std::move(name)) {}
  Record(const Record&) = delete;
  Record& operator=(const Record&) = delete;

  void number(const char* key, double value) override;
  void boolean(const char* key, bool value) override;
  void string(const char* key, const char* value) override;
  void clear(const char* key) override;
  Record& child(const char* key) override;
  void done() override {}

  double number(const char* key) override;
  Record& table(const char* key) override;
  void finish() override;

  bool has(const std::string& key) const { return values_.count(key) != 0; }
  bool present(const char* key) override { return has(key); }
  /// A number or a boolean (1 or 0). @throws ScriptError if missing or of another type.
  double get(const std::string& key) const;
  /// A string. @throws ScriptError if missing or of another type.
  const std::string& text(const std::string& key) const;
  /// A sub-record. @throws ScriptError if missing or of another type.
  const Record& sub(const std::string& key) const;

 private:
  struct Value {
    enum class Kind { kNumber, kBoolean, kString, kRecord } kind = Kind::kNumber;
    double number = 0;
    std::string text;
    std::unique_ptr<Record> record;
  };
  const Value& find(const std::string& key, Value::Kind kind, const char* expected) const;
  Value& slot(const char* key, Value::Kind kind);
  std::string name_;
  std::map<std::string, Value> values_;
  std::set<std::string> read_;
};

}  // namespace fsrl::trainer
