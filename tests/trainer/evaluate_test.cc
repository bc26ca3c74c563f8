// Evaluation through the runtime (fsrl/run/evaluate.h): greedy and seeded, pictures, a
// model of another state space refused, and the oracle's search.
#include "fsrl/run/evaluate.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <map>

#include "fsrl/error.h"
#include "fsrl/model_file.h"
#include "fsrl/run/trial.h"
#include "scripts.h"
#include "test_util.h"

namespace fsrl::trainer {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

TEST(EvaluateTest, RunsTheModelThroughTheRuntime) {
  test::TempDir dir;
  TrialOptions o;
  o.scenario = kKick;
  o.seed = 11;
  o.episodes = 12;
  const TrialResult r = run_trial(o);
  write_model_file(dir.file("m.h5"), r.model);
  EvaluationOptions e;
  e.model = dir.file("m.h5");
  e.scenario = kKick;
  e.episodes = 3;
  e.svg = dir.file("episode.svg");
  const EvaluationResult a = evaluate(e), b = evaluate(e);
  EXPECT_EQ(a.rows, b.rows);  // greedy and seeded: the same episodes
  EXPECT_EQ(a.rows.size(), 3u);
  EXPECT_GT(a.decisions, 3);
  EXPECT_GT(a.decide_ns_median, 0);
  EXPECT_THAT(test::read_file(e.svg), HasSubstr("<svg"));
  // A model of another state space is refused, naming both.
  e.scenario = kScripts + "/inwalk_kick_base.lua";
  try {
    evaluate(e);
    FAIL();
  } catch (const fsrl::Error& err) {
    EXPECT_THAT(err.what(), HasSubstr("its state (rho, gamma, phi, phaseType) is not the scenario's (rho, gamma, phi)"));
  }
  e.random_policy = true;
  e.svg.clear();
  EXPECT_EQ(evaluate(e).rows.size(), 3u);
  // A gallery: the first two episodes as thumbnails, then the map of all three starts.
  e.scenario = kKick;
  e.gallery = dir.file("gallery.svg");
  e.gallery_episodes = 2;
  evaluate(e);
  const std::string gallery = test::read_file(e.gallery);
  EXPECT_THAT(gallery, HasSubstr("random policy, 3 episodes of inwalk_kick (seed 1)"));
  std::size_t nested = 0;
  for (std::size_t p = gallery.find("<svg x='"); p != std::string::npos; p = gallery.find("<svg x='", p + 1)) ++nested;
  EXPECT_EQ(nested, 3u);
  EXPECT_THAT(gallery, HasSubstr(">episode 2</text>"));
  EXPECT_THAT(gallery, HasSubstr("where the 3 episodes started"));
  e.scenario = kScripts + "/mountain_car_3d.lua";
  EXPECT_THAT([&] { evaluate(e); }, testing::ThrowsMessage<fsrl::Error>(HasSubstr("draws no episodes: no gallery")));
  // A picture too is refused, not silently left out (the authors' point field draws none either).
  e.gallery.clear();
  e.svg = dir.file("none.svg");
  e.scenario = kScripts + "/dribble_point.lua";
  EXPECT_THAT([&] { evaluate(e); },
              testing::ThrowsMessage<fsrl::Error>(HasSubstr("the environment 'point_field' draws no episodes: no picture")));
  EXPECT_FALSE(std::filesystem::exists(e.svg));
}

// The oracle kicks from every start, is seeded, draws its pick, and is refused for an environment
// that has none. (Its candidates: kick_oracle_test.cc.)
TEST(EvaluateTest, TheOracleCountsItsBestCandidatePerStart) {
  test::TempDir dir;
  EvaluationOptions e;
  e.scenario = kKick;
  e.episodes = 2;
  e.seed = 4;
  e.oracle = true;
  e.svg = dir.file("oracle.svg");
  const EvaluationResult r = evaluate(e);
  ASSERT_EQ(r.rows.size(), 2u);
  EXPECT_EQ(r.mean_of("touched"), 1.0);
  EXPECT_THAT([&] { r.mean_of("steps"); }, testing::ThrowsMessage<fsrl::Error>(HasSubstr("no metric 'steps'")));
  EXPECT_THAT(test::read_file(e.svg), HasSubstr("oracle, episode 1"));
  EXPECT_EQ(evaluate(e).rows, r.rows);  // seeded
  // The mountain car has no oracle.
  e.scenario = kScripts + "/mountain_car_3d.lua";
  e.svg.clear();
  EXPECT_THAT([&] { evaluate(e); }, testing::ThrowsMessage<fsrl::Error>(HasSubstr("'mountain_car_3d' has no oracle")));
}

// One ranking for the oracle's search and the validation pick: success, then the score metrics'
// sum, or the return when there are none.
TEST(EvaluateTest, RanksBySuccessThenScoreOrReturn) {
  const std::map<std::string, double> goal = {{"goal", 1}, {"distance_error", 0.3}, {"angle_error", 0.3}, {"return", 5}};
  const std::map<std::string, double> close = {{"goal", 0}, {"distance_error", 0.1}, {"angle_error", 0.1}, {"return", 9}};
  const auto kick = [](const std::map<std::string, double>& m) {
    return rank_of("goal", {"distance_error", "angle_error"}, [&](const std::string& k) { return m.at(k); });
  };
  EXPECT_TRUE(outranks(kick(goal), kick(close)));  // a goal beats smaller errors
  EXPECT_FALSE(outranks(kick(close), kick(goal)));
  EXPECT_FALSE(outranks(kick(goal), kick(goal)));  // equals do not
  EXPECT_DOUBLE_EQ(kick(close).score, 0.2);
  const auto by_return = [](const std::map<std::string, double>& m) {
    return rank_of("", {}, [&](const std::string& k) { return m.at(k); });
  };
  EXPECT_TRUE(outranks(by_return(close), by_return(goal)));  // the higher return
}

}  // namespace
}  // namespace fsrl::trainer
