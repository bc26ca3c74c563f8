// The environment registry (fsrl/learning/environment.h): the built-ins register themselves.
#include "fsrl/learning/environment.h"
#include "fsrl/learning/record.h"
#include "field_start.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <vector>

namespace fsrl::trainer {
namespace {

using ::testing::HasSubstr;

TEST(EnvironmentTest, BuiltInsAreRegisteredByName) {
  const auto names = environment_names();
  EXPECT_THAT(names, ::testing::IsSupersetOf({"inwalk_kick", "mountain_car_3d", "point_field", "soccer_field"}));
  EXPECT_TRUE(std::is_sorted(names.begin(), names.end()));
  const auto car = make_environment("mountain_car_3d");
  ASSERT_EQ(car->outputs().size(), 2u);
  EXPECT_EQ(car->outputs()[0].name, "fx");
  EXPECT_EQ(make_environment("inwalk_kick")->outputs().size(), 3u);
  EXPECT_EQ(make_environment("point_field")->outputs().size(), 3u);
}

TEST(EnvironmentTest, UnknownNamesAndTimingsAreRefused) {
  try {
    make_environment("pong");
    ADD_FAILURE() << "an unknown environment was made";
  } catch (const ScriptError& e) {
    EXPECT_THAT(e.what(), HasSubstr("unknown environment 'pong' (known: inwalk_kick, mountain_car_3d, point_field, soccer_field"));
  }
  EXPECT_THROW(make_environment("mountain_car_3d", {.decision_period = 0.1}), ScriptError);
  EXPECT_THROW(register_environment("mountain_car_3d", [](const EnvironmentOptions&) { return std::unique_ptr<Environment>(); }),
               UsageError);
}

// World settings: each environment takes the ones it knows, checked against their ranges, and
// refuses any other by name, listing what it knows.
TEST(EnvironmentTest, WorldSettingsAreTakenOrRefusedByName) {
  Record world("world");
  make_environment("soccer_field", {.world = {{"half_step", 0.2}}})->describe(world);
  EXPECT_EQ(world.get("half_step"), 0.2);
  Record pushes("world");
  make_environment("point_field", {.world = {{"friction", 0.3}, {"push_radius", 0.05}}})->describe(pushes);
  EXPECT_EQ(pushes.get("push_radius"), 0.05);
  EXPECT_EQ(pushes.get("friction"), 0.3);
  const std::pair<EnvironmentOptions, const char*> bad[] = {
      {{.world = {{"half_step", 0.1}}}, "environment 'soccer_field': world.half_step must be in [0.15, 0.5], got 0.1"},
      {{.world = {{"half_step", 1e300}}}, "world.half_step must be in [0.15, 0.5], got 1e+300"},
      {{.world = {{"gravity", 9.81}}}, "environment 'soccer_field' has no world setting 'gravity' (it knows: half_step, max_change)"},
      {{.world = {{"max_change", 0}}}, "world.max_change must be in [0.05, 1], got 0"},
      {{.world = {{"max_change", 1.5}}}, "world.max_change must be in [0.05, 1], got 1.5"},
  };
  for (const auto& [options, message] : bad) {
    EXPECT_THAT([&] { make_environment("soccer_field", options); },
                ::testing::ThrowsMessage<ScriptError>(HasSubstr(message)));
  }
  EXPECT_THAT([] { make_environment("inwalk_kick", {.world = {{"half_step", 0.6}}}); },
              ::testing::ThrowsMessage<ScriptError>(HasSubstr("environment 'inwalk_kick': world.half_step")));
  EXPECT_THAT([] { make_environment("point_field", {.world = {{"push_radius", 0}}}); },
              ::testing::ThrowsMessage<ScriptError>(HasSubstr("world.push_radius must be in [0.001, 1], got 0")));
  EXPECT_THAT([] { make_environment("point_field", {.world = {{"half_step", 0.2}}}); },
              ::testing::ThrowsMessage<ScriptError>(HasSubstr("has no world setting 'half_step' (it knows: push_radius, friction)")));
  EXPECT_THAT([] { make_environment("mountain_car_3d", {.world = {{"x", 1}}}); },
              ::testing::ThrowsMessage<ScriptError>(HasSubstr("has no world setting 'x' (it knows: none)")));
}

// The gait's max_change: the largest change of each command component from one phase to the
// next, as a fraction of its range (vx: 0.08 back to 0.12 forward). From rest, asked for full
// speed forward, the body walks the first phase at a third of the 0.2 m/s range by default
// (0.0667 m/s) and at the full 0.12 m/s with max_change = 1; the half-step is 0.2625 s.
TEST(EnvironmentTest, TheGaitsMaxChangeLimitsTheFirstPhase) {
  const auto first_phase = [](double max_change) {
    EnvironmentOptions options;
    if (max_change > 0) options.world = {{"max_change", max_change}};
    const auto env = make_environment("soccer_field", options);
    Record world("world");
    env->describe(world);
    EXPECT_EQ(world.get("max_change"), max_change > 0 ? max_change : 1.0 / 3.0);
    Record start("start");
    testing_env::write_field_start(start, {0, 0, 0}, {2, 1}, {4.5, 0});  // the ball off the path
    env->reset(start);
    const std::vector<double> forward = {0.12, 0, 0};
    env->step(forward);
    Record obs("obs");
    env->observe(obs);
    return obs.sub("robot").get("x");
  };
  EXPECT_NEAR(first_phase(0), 0.2 / 3 * 0.2625, 1e-9);
  EXPECT_NEAR(first_phase(1), 0.12 * 0.2625, 1e-9);
}

}  // namespace
}  // namespace fsrl::trainer
