// The kick's oracle (fsrl/environments/kick_oracle.h): its candidates, and a scripted kick that walks
// round the ball when it must, lines a foot up and sends the ball along the target line, within
// the command ranges it is given.
#include "fsrl/environments/kick_oracle.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <tuple>
#include <vector>

#include "fsrl/learning/record.h"
#include "field_start.h"

namespace fsrl::trainer {
namespace {

// The learner's ranges in the default scenario: vx [0, 120] mm/s, vy [-70, 70] mm/s,
// vtheta [-30, 30] deg/s.
const std::vector<CommandRange> kRanges = {{0, 0.12}, {-0.07, 0.07}, {-M_PI / 6, M_PI / 6}};

// Ball 1.5 m from the goal centre, the robot 1 m from the ball at angle phi off the line.
void start_at(KickEnvironment& env, double phi) {
  const double heading = M_PI - phi;  // robot -> ball direction
  Record start("start");
  testing_env::write_field_start(start, {1.5 - std::cos(heading), -std::sin(heading), heading}, {1.5, 0}, {0, 0});
  env.reset(start);
}

// Runs the oracle until the episode ends; every command it gave.
std::vector<std::vector<double>> kick(KickEnvironment& env, const KickOracleParams& p) {
  KickOracle oracle(env, p, kRanges);
  std::vector<double> command(3);
  std::vector<std::vector<double>> given;
  oracle.begin({}, command);
  for (int i = 0; i < 800 && !env.ended(); ++i) {
    given.push_back(command);
    env.step(command);
    oracle.next(std::array<double, 1>{0}, {}, env.ended() ? Ending::kStepCap : Ending::kNone, command);
  }
  return given;
}

TEST(KickOracleTest, CandidatesCoverBothFeetOffsetsAndStandoffs) {
  std::set<std::tuple<int, double, double>> seen;
  KickOracleParams p;
  int n = 0;
  while (kick_oracle_candidate(n, p)) {
    seen.insert({p.foot, p.offset, p.standoff});
    ++n;
  }
  EXPECT_EQ(n, 48);
  EXPECT_EQ(seen.size(), 48u);
  EXPECT_FALSE(kick_oracle_candidate(-1, p));
}

// Every candidate kicks the ball along the line; the best (the search's pick) rolls it as far as
// the best straight kick (1.57 m, docs/simulator.md): a goal.
TEST(KickOracleTest, FromAStraightStartTheSearchFindsAGoalWithinTheRanges) {
  KickEnvironment env(0);
  KickOracleParams p;
  double farthest = 0;
  bool goal = false;
  for (int i = 0; kick_oracle_candidate(i, p); ++i) {
    start_at(env, 0);
    const auto given = kick(env, p);
    ASSERT_TRUE(env.kick().touched) << "candidate " << i;
    EXPECT_LT(env.kick().alpha_error, 3 * M_PI / 180) << "candidate " << i;
    Record event("event");
    env.events(event);
    farthest = std::max(farthest, event.get("distance"));
    goal = goal || env.kick().goal;
    for (const auto& c : given) {
      for (std::size_t k = 0; k < 3; ++k) {
        ASSERT_GE(c[k], kRanges[k].min);
        ASSERT_LE(c[k], kRanges[k].max);
      }
    }
  }
  EXPECT_GT(farthest, 1.5);
  EXPECT_TRUE(goal);
}

TEST(KickOracleTest, AStartBesideTheBallGoesRoundItFirst) {
  KickEnvironment env(0);
  start_at(env, 85 * M_PI / 180);  // almost level with the ball
  KickOracleParams p;
  p.foot = -1, p.offset = 0.05, p.standoff = 0.5;
  kick(env, p);
  ASSERT_TRUE(env.kick().touched);
  EXPECT_LT(env.kick().alpha_error, 5 * M_PI / 180);  // from behind, along the line
}

TEST(KickOracleTest, TheEnvironmentHandsOutItsCandidates) {
  KickEnvironment env(0);
  EXPECT_NE(env.candidate(0, kRanges), nullptr);
  EXPECT_NE(env.candidate(47, kRanges), nullptr);
  EXPECT_EQ(env.candidate(48, kRanges), nullptr);
  EXPECT_EQ(env.success_metric(), "goal");
}

}  // namespace
}  // namespace fsrl::trainer
