// The in-walk kick environment (fsrl/environments/kick_environment.h) through its records, without
// Lua: what a start and an observation hold, an episode that ends at the touch with the ball's
// outcome in its events, decisions at a fixed period, pictures, and starts it refuses.
#include "fsrl/environments/kick_environment.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <string>
#include <vector>

#include "fsrl/error.h"
#include "fsrl/learning/record.h"
#include "field_start.h"

namespace fsrl::trainer {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

// The paper's start (world_test.cc): goal centre at (0, 0), ball 1.5 m from it, the robot 1 m
// behind the ball facing it, `lateral` to the side.
void write_start(Record& start, double lateral = 0.05, double ball_x = 1.5) {
  testing_env::write_field_start(start, {2.5, lateral, M_PI}, {ball_x, 0}, {0, 0});
}

// Walks straight at 0.12 m/s until the episode ends; the number of steps.
int walk_until_over(KickEnvironment& env, int limit = 200) {
  const std::vector<double> forward = {0.12, 0, 0};
  int steps = 0;
  while (!env.ended() && steps < limit) {
    env.step(forward);
    ++steps;
  }
  return steps;
}

TEST(KickEnvironmentTest, DescribesTheFieldAndObservesTheStart) {
  KickEnvironment env(0);
  Record world("world");
  env.describe(world);
  EXPECT_EQ(world.get("field_length"), 9.0);
  EXPECT_EQ(world.get("goal_width"), kGoalWidth);
  EXPECT_EQ(world.get("half_step"), env.world().params().walk.half_step);
  Record start("start");
  write_start(start);
  env.reset(start);
  Record obs("obs");
  env.observe(obs);
  EXPECT_EQ(obs.sub("robot").get("x"), 2.5);
  EXPECT_EQ(obs.sub("robot").get("theta"), M_PI);
  EXPECT_EQ(obs.sub("ball").get("x"), 1.5);
  EXPECT_LT(obs.sub("ball").get("z"), env.world().params().ball.radius);  // pressed into the carpet
  EXPECT_EQ(obs.get("time"), 0);
  EXPECT_FALSE(env.ended());
  std::vector<double> m(env.metric_names().size());
  env.metrics(m);
  EXPECT_THAT(env.metric_names(), ElementsAre("distance_error", "angle_error", "touched", "goal", "sim_time"));
  EXPECT_EQ(m[2], 0);  // not touched
}

TEST(KickEnvironmentTest, AnEpisodeEndsAtTheTouchWithTheOutcomeInItsEvents) {
  KickEnvironment env(0);
  Record start("start");
  write_start(start);
  env.reset(start);
  const int steps = walk_until_over(env);
  ASSERT_TRUE(env.ended()) << "no touch in " << steps << " half-steps";
  Record event("event");
  env.events(event);
  EXPECT_EQ(event.get("touched"), 1);
  EXPECT_EQ(event.text("foot"), "left");  // the left foot lines up (robot facing -x)
  EXPECT_GT(event.get("distance"), 0.05);
  EXPECT_EQ(event.get("psi_error"), env.kick().psi_error);
  EXPECT_LT(event.sub("rest").get("x"), 1.5);  // towards the goal
  std::vector<double> m(5);
  env.metrics(m);
  EXPECT_EQ(m[0], env.kick().distance_error);
  EXPECT_EQ(m[2], 1);
  EXPECT_EQ(m[4], env.observation().time);
  // A new episode clears the last one's events.
  env.reset(start);
  Record after("event");
  env.events(after);
  EXPECT_EQ(after.get("touched"), 0);
  EXPECT_FALSE(after.has("psi_error"));
  EXPECT_FALSE(env.ended());
}

// soccer_field: the same world plays on. Walking straight through the ball, the robot pushes
// it again and again: each touch is an event with its foot and counted, nothing ends the
// episode but the world's time limit, and the ball travels towards the goal.
TEST(KickEnvironmentTest, OnTheSoccerFieldTheWorldPlaysOnAfterATouch) {
  KickEnvironment env(0, sim::WorldParams{}, KickRules::kPlayOn);
  EXPECT_EQ(env.oracle(), nullptr);
  EXPECT_THAT(env.metric_names(), ElementsAre("touches", "ball_travel", "sim_time"));
  Record start("start");
  write_start(start, 0.05, 2.2);  // the ball 0.3 m in front of the robot
  env.reset(start);
  const std::vector<double> forward = {0.12, 0, 0};
  int touch_steps = 0, first_touch = -1, last_touches = 0;
  std::set<std::string> feet;
  for (int step = 0; step < 120; ++step) {
    env.step(forward);
    ASSERT_FALSE(env.ended()) << "ended at step " << step;
    Record event("event"), obs("obs");
    env.events(event);
    env.observe(obs);
    if (event.get("touched") == 1) {
      ++touch_steps;
      if (first_touch < 0) first_touch = step;
      feet.insert(event.text("foot"));
    } else {
      EXPECT_FALSE(event.has("foot"));
    }
    EXPECT_EQ(obs.get("touches"), touch_steps);
    last_touches = static_cast<int>(obs.get("touches"));
  }
  EXPECT_GE(first_touch, 0);
  EXPECT_GE(touch_steps, 3) << "pushed once only";  // touched again after the first
  EXPECT_FALSE(feet.empty());
  std::vector<double> m(3);
  env.metrics(m);
  EXPECT_EQ(m[0], last_touches);
  EXPECT_GT(m[1], 0.5);  // pushed along
  EXPECT_LT(env.observation().ball.x, 2.2 - 0.5);  // towards the goal line at x = 0
  EXPECT_NEAR(m[2], 120 * env.world().params().walk.half_step, 1e-9);
}

// soccer_field with a decision period: the same walk (the walk engine reads the command once per
// phase, so a constant command walks the same whatever the period) seen every 0.1 s. Each touch
// reaches the first decision at or after its contact time, once: at every decision the count of
// touches is the world's count of contacts up to that time, and the observation is the world's at
// that time.
TEST(KickEnvironmentTest, OnTheSoccerFieldADecisionPeriodSeesEveryTouchOnce) {
  // The world itself, phase by phase: its contacts' times and every observation it reports.
  sim::World world;
  std::vector<sim::Observation> reports;
  world.set_trace([&](const sim::Observation& o) { reports.push_back(o); });
  world.reset({{2.5, 0.05, M_PI}, 2.2, 0, 0, 0});
  std::vector<double> contact_times;
  for (int step = 0; step < 120; ++step) {
    const sim::StepResult r = world.step({0.12, 0, 0});
    if (r.events.contact) contact_times.push_back(r.events.contact_time);
  }
  ASSERT_GE(contact_times.size(), 3u);
  const std::vector<double> forward = {0.12, 0, 0};
  Record start("start");
  write_start(start, 0.05, 2.2);
  const double period = 0.1;
  KickEnvironment env(period, sim::WorldParams{}, KickRules::kPlayOn);
  env.reset(start);
  const double half_step = env.world().params().walk.half_step;
  int seen = 0;
  for (int i = 1; env.observation().time < 120 * half_step - 1e-9; ++i) {
    env.step(forward);
    ASSERT_FALSE(env.ended());
    const double t = env.observation().time;
    EXPECT_NEAR(t, i * period, 0.011) << "decision " << i;
    Record event("event"), obs("obs");
    env.events(event);
    env.observe(obs);
    seen += event.get("touched") == 1 ? 1 : 0;
    const auto up_to_now = std::count_if(contact_times.begin(), contact_times.end(),
                                         [&](double c) { return c <= t + 1e-9; });
    EXPECT_EQ(seen, up_to_now) << "at " << t << " s";
    EXPECT_EQ(obs.get("touches"), seen);
    const auto report = std::find_if(reports.begin(), reports.end(),
                                     [&](const sim::Observation& o) { return std::abs(o.time - t) < 1e-9; });
    ASSERT_NE(report, reports.end()) << "no report at " << t << " s";
    EXPECT_EQ(env.observation().ball.x, report->ball.x) << "at " << t << " s";
    EXPECT_EQ(env.observation().ball.y, report->ball.y) << "at " << t << " s";
    EXPECT_EQ(env.observation().robot.x, report->robot.x) << "at " << t << " s";
  }
  EXPECT_EQ(seen, static_cast<int>(contact_times.size()));
  std::vector<double> m(3);
  env.metrics(m);
  EXPECT_EQ(m[0], seen);
}

TEST(KickEnvironmentTest, AFixedPeriodDecidesInsideAPhase) {
  const double period = 0.1;
  KickEnvironment env(period);
  const double half_step = env.world().params().walk.half_step;
  ASSERT_GT(half_step, period);  // else every decision starts a phase
  Record start("start");
  write_start(start, 0.5);  // well beside the ball: no touch
  env.reset(start);
  const std::vector<double> forward = {0.05, 0, 0};
  for (int i = 1; i <= 6; ++i) {
    env.step(forward);
    EXPECT_NEAR(env.observation().time, i * period, 0.011) << "decision " << i;  // 10 ms reports
  }
}

TEST(KickEnvironmentTest, RecordsAPictureOfTheEpisode) {
  KickEnvironment env(0);
  EXPECT_EQ(env.picture("nothing yet"), "");
  env.set_recording(true);
  Record start("start");
  write_start(start);
  env.reset(start);
  walk_until_over(env);
  ASSERT_TRUE(env.notable());  // touched
  const std::string svg = env.picture("straight walk");
  EXPECT_THAT(svg, HasSubstr("<svg"));
  EXPECT_THAT(svg, HasSubstr("straight walk"));
  // The episode's start and outcome for the map of starts: a touch, no goal or a goal.
  const auto mark = env.start_mark();
  EXPECT_EQ(mark.x, 2.5);
  EXPECT_EQ(mark.y, 0.05);
  EXPECT_EQ(mark.outcome, env.kick().goal ? 2 : 1);
  const std::string thumb = env.thumbnail("episode 1");
  // The full picture's caption names both errors in full, the thumbnail's in short.
  char errors[96];
  std::snprintf(errors, sizeof errors, "DistanceError %.3f, AngleError %.3f", env.kick().distance_error,
                env.kick().angle_error);
  EXPECT_THAT(svg, HasSubstr(errors));
  std::snprintf(errors, sizeof errors, " m; DE %.3f, AE %.3f", env.kick().distance_error, env.kick().angle_error);
  EXPECT_THAT(thumb, HasSubstr(errors));
  // A new episode starts a new picture; thumbnails keep their size.
  env.reset(start);
  env.step(std::vector<double>{0, 0, 0});
  EXPECT_LT(env.picture("one step").size(), svg.size());
  const std::string other = env.thumbnail("episode 2");
  EXPECT_EQ(thumb.substr(0, thumb.find('\n')), other.substr(0, other.find('\n')));
  EXPECT_EQ(env.start_mark().outcome, 0);  // not touched yet
  EXPECT_THAT(env.start_map({mark, env.start_mark()}, "two"), HasSubstr("white: goal ("));
}

TEST(KickEnvironmentTest, RefusesBadStartsAndKeepsTheEpisodeItHad) {
  KickEnvironment env(0);
  Record start("start");
  write_start(start);
  env.reset(start);
  env.step(std::vector<double>{0.05, 0, 0});
  const double time = env.observation().time;
  auto refusal = [&](Record& bad) {
    try {
      env.reset(bad);
    } catch (const ScriptError& e) {
      return "script: " + std::string(e.what());
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  Record under_foot("start");
  write_start(under_foot, 0.05, 2.52);
  EXPECT_EQ(refusal(under_foot), "episode start: the ball must not lie under or inside a foot");
  Record off_carpet("start");
  write_start(off_carpet);
  off_carpet.child("robot").number("x", 40);
  EXPECT_EQ(refusal(off_carpet), "episode start: the robot must stand on the carpet");
  Record non_finite("start");
  write_start(non_finite);
  non_finite.child("ball").number("y", NAN);
  EXPECT_THAT(refusal(non_finite), HasSubstr("script: "));  // a record's number must be finite
  EXPECT_THAT(refusal(non_finite), HasSubstr("ball.y"));
  Record extra("start");
  write_start(extra);
  extra.child("ball").number("spin", 3);
  EXPECT_THAT(refusal(extra), HasSubstr("spin"));
  Record missing("start");
  missing.child("robot").number("x", 2.5);
  EXPECT_THAT(refusal(missing), HasSubstr("robot.y"));
  // The episode it had goes on.
  EXPECT_EQ(env.observation().time, time);
  env.step(std::vector<double>{0.05, 0, 0});
  EXPECT_GT(env.observation().time, time);
}

}  // namespace
}  // namespace fsrl::trainer
