// Plain records (fsrl/learning/record.h): what C++ tasks hand to environments.
#include "fsrl/learning/record.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace fsrl::trainer {
namespace {

using ::testing::HasSubstr;

template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const ScriptError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(RecordTest, WritesAndReadsBack) {
  Record r("obs");
  r.number("x", 1.5);
  r.boolean("goal", true);
  r.string("foot", "left");
  RecordWriter& pose = r.child("pose");
  pose.number("theta", 0.25);
  pose.done();
  EXPECT_EQ(r.get("x"), 1.5);
  EXPECT_EQ(r.get("goal"), 1);
  EXPECT_EQ(r.text("foot"), "left");
  EXPECT_EQ(r.sub("pose").get("theta"), 0.25);
  // A child is reused, and clear removes a key.
  r.child("pose").number("x", 2);
  EXPECT_EQ(r.sub("pose").get("theta"), 0.25);
  r.clear("foot");
  EXPECT_FALSE(r.has("foot"));
  EXPECT_THAT(error_of([&] { r.text("foot"); }), HasSubstr("obs.foot: missing"));
  EXPECT_THAT(error_of([&] { r.sub("x"); }), HasSubstr("obs.x: expected a table"));
}

TEST(RecordTest, ReadingChecksKeysAsAScriptsTableIsChecked) {
  Record start("start");
  start.child("robot").number("x", 1);
  start.number("nan", std::nan(""));
  start.boolean("flag", true);
  start.number("extra", 3);
  RecordReader& reader = start;
  RecordReader& robot = reader.table("robot");
  EXPECT_EQ(robot.number("x"), 1);
  robot.finish();
  EXPECT_THAT(error_of([&] { robot.number("y"); }), HasSubstr("start.robot.y: missing (expected a number)"));
  EXPECT_THAT(error_of([&] { reader.number("nan"); }), HasSubstr("start.nan: expected a finite number"));
  EXPECT_THAT(error_of([&] { reader.number("flag"); }), HasSubstr("start.flag: expected a number, got a boolean"));
  EXPECT_THAT(error_of([&] { reader.table("flag"); }), HasSubstr("start.flag: expected a table"));
  EXPECT_THAT(error_of([&] { reader.finish(); }), HasSubstr("start.extra: unknown key"));
}

}  // namespace
}  // namespace fsrl::trainer
