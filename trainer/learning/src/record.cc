#include "fsrl/learning/record.h"

#include <cmath>

namespace fsrl::trainer {

Record::Value& Record::slot(const char* key, Value::Kind kind) {
  Value& v = values_[key];
  v.kind = kind;
  return v;
}

void Record::number(const char* key, double value) { slot(key, Value::Kind::kNumber).number = value; }
void Record::boolean(const char* key, bool value) { slot(key, Value::Kind::kBoolean).number = value ? 1 : 0; }
void Record::string(const char* key, const char* value) { slot(key, Value::Kind::kString).text = value; }
void Record::clear(const char* key) { values_.erase(key); }

Record& Record::child(const char* key) {
  Value& v = values_[key];
  if (v.kind != Value::Kind::kRecord || !v.record) {
    v.kind = Value::Kind::kRecord;
    v.record = std::make_unique<Record>(name_ + "." + key);
  }
  return *v.record;
}

const Record::Value& Record::find(const std::string& key, Value::Kind kind, const char* expected) const {
  const auto it = values_.find(key);
  if (it == values_.end()) throw ScriptError(name_ + "." + key + ": missing (expected " + expected + ")");
  const bool numeric = kind == Value::Kind::kNumber &&
                       (it->second.kind == Value::Kind::kNumber || it->second.kind == Value::Kind::kBoolean);
  if (!numeric && it->second.kind != kind) throw ScriptError(name_ + "." + key + ": expected " + expected);
  return it->second;
}

double Record::number(const char* key) {
  read_.insert(key);
  const Value& v = find(key, Value::Kind::kNumber, "a number");
  if (v.kind != Value::Kind::kNumber) throw ScriptError(name_ + "." + key + ": expected a number, got a boolean");
  if (!std::isfinite(v.number)) throw ScriptError(name_ + "." + key + ": expected a finite number");
  return v.number;
}

Record& Record::table(const char* key) {
  read_.insert(key);
  return *find(key, Value::Kind::kRecord, "a table").record;
}

void Record::finish() {
  for (const auto& [key, value] : values_) {
    if (read_.count(key) == 0) {
      std::string known;
      for (const auto& k : read_) known += (known.empty() ? "" : ", ") + k;
      throw ScriptError(name_ + "." + key + ": unknown key (expected: " + known + ")");
    }
  }
}

double Record::get(const std::string& key) const { return find(key, Value::Kind::kNumber, "a number").number; }
const std::string& Record::text(const std::string& key) const { return find(key, Value::Kind::kString, "a string").text; }
const Record& Record::sub(const std::string& key) const { return *find(key, Value::Kind::kRecord, "a table").record; }

}  // namespace fsrl::trainer
