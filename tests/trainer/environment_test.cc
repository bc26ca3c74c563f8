// The environment registry (fsrl/learning/environment.h): the built-ins register themselves.
#include "fsrl/learning/environment.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace fsrl::trainer {
namespace {

using ::testing::HasSubstr;

TEST(EnvironmentTest, BuiltInsAreRegisteredByName) {
  const auto names = environment_names();
  EXPECT_THAT(names, ::testing::IsSupersetOf({"inwalk_kick", "mountain_car_3d", "point_field", "soccer_field"}));
  EXPECT_TRUE(std::is_sorted(names.begin(), names.end()));
  const auto car = make_environment("mountain_car_3d", 0);
  ASSERT_EQ(car->outputs().size(), 2u);
  EXPECT_EQ(car->outputs()[0].name, "fx");
  EXPECT_EQ(make_environment("inwalk_kick", 0)->outputs().size(), 3u);
  EXPECT_EQ(make_environment("point_field", 0)->outputs().size(), 3u);
}

TEST(EnvironmentTest, UnknownNamesAndTimingsAreRefused) {
  try {
    make_environment("pong", 0);
    ADD_FAILURE() << "an unknown environment was made";
  } catch (const ScriptError& e) {
    EXPECT_THAT(e.what(), HasSubstr("unknown environment 'pong' (known: inwalk_kick, mountain_car_3d, point_field, soccer_field"));
  }
  EXPECT_THROW(make_environment("mountain_car_3d", 0.1), ScriptError);
  EXPECT_THROW(register_environment("mountain_car_3d", [](double) { return std::unique_ptr<Environment>(); }),
               UsageError);
}

}  // namespace
}  // namespace fsrl::trainer
