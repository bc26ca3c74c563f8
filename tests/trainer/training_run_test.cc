// Training runs (fsrl/run/training_run.h): which trial's model becomes model.h5, by the
// training curves or by greedy episodes on validation starts; the random policy's level in the
// curves.
#include "fsrl/learning/metrics.h"
#include "fsrl/run/training_run.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "fsrl/model_file.h"
#include "fsrl/run/curves.h"
#include "fsrl/learning/environment.h"
#include "fsrl/run/evaluate.h"
#include "fsrl/scenario/scenario.h"
#include "scripts.h"
#include "test_util.h"

namespace fsrl::trainer {
namespace {

// The best trial is ranked by what its environment names: the kick's errors (lower wins), or the
// return (higher wins) when the environment names no score metrics.
TEST(BestTrialTest, RanksByTheEnvironmentsScoreMetrics) {
  Curves c;
  c.columns = {"return", "decisions", "epsilon", "distance_error", "angle_error"};
  // Trial 0: high return, large errors; trial 1: low return, small errors. Ten episodes each.
  c.trials = {std::vector<std::vector<double>>(10, {-10, 5, 0, 0.9, 0.9}),
              std::vector<std::vector<double>>(10, {-50, 5, 0, 0.2, 0.3})};
  c.score_metrics = metrics_of(*make_environment("inwalk_kick")).score_metrics();
  EXPECT_EQ(best_trial(c), 1);
  c.score_metrics = metrics_of(*make_environment("mountain_car_3d")).score_metrics();
  EXPECT_TRUE(c.score_metrics.empty());
  EXPECT_EQ(best_trial(c), 0);
  // Only the last tenth counts: trial 0's errors drop to 0 in its last episode.
  c.trials[0].back() = {-10, 5, 0, 0, 0};
  c.score_metrics = {"distance_error", "angle_error"};
  EXPECT_EQ(best_trial(c), 0);
}

// With validation, model.h5 is the trial whose model does best greedily on the validation
// starts, as evaluate() measures it independently: the most goals, then the lowest
// DistanceError + AngleError.
TEST(ValidationTest, PicksTheTrialThatScoresBestOnValidationStarts) {
  test::TempDir dir;
  RunOptions o;
  o.scenario = kKick;
  o.out = dir.path().string();
  o.trials = 3;
  o.jobs = 2;
  o.seed = 11;
  o.episodes = 40;
  o.validation_episodes = 6;
  o.validation_seed = 5;
  const RunResult r = run_training(o);
  ASSERT_TRUE(r.complete);
  ASSERT_EQ(r.validation_score.size(), 3u);
  std::vector<double> scores;
  for (int t = 0; t < 3; ++t) {
    EvaluationOptions e;
    e.model = dir.file("trial-0" + std::to_string(t + 1) + ".h5");
    e.scenario = kKick;
    e.episodes = 6;
    e.seed = 5;
    const EvaluationResult ev = evaluate(e);
    // Score: DistanceError + AngleError, the kick's score metrics.
    const auto mean = [&](const char* name) { return ev.mean_of(name); };
    scores.push_back(mean("distance_error") + mean("angle_error"));
    EXPECT_EQ(r.validation_score[static_cast<std::size_t>(t)], scores.back()) << "trial " << t + 1;
    ASSERT_EQ(r.validation_headline[static_cast<std::size_t>(t)].size(), 3u);  // DE, AE, goal
    EXPECT_EQ(r.validation_headline[static_cast<std::size_t>(t)][2], mean("goal"));
  }
  // The most goals first, then the lowest score.
  int best = 0;
  for (int t = 1; t < 3; ++t) {
    const double g = r.validation_headline[static_cast<std::size_t>(t)][2];
    const double gb = r.validation_headline[static_cast<std::size_t>(best)][2];
    if (g > gb || (g == gb && scores[static_cast<std::size_t>(t)] < scores[static_cast<std::size_t>(best)])) best = t;
  }
  EXPECT_EQ(r.best_trial, best);
  EXPECT_EQ(test::read_file(dir.file("model.h5")), test::read_file(dir.file("trial-0" + std::to_string(best + 1) + ".h5")));
}

// curves.h5 holds a uniformly random policy's level per column, as evaluate() measures it on
// the validation starts (epsilon has none), and the scenario's summary line.
TEST(RandomLevelTest, TheCurvesHoldTheRandomPolicysLevel) {
  test::TempDir dir;
  RunOptions o;
  o.scenario = kKick;
  o.out = dir.path().string();
  o.episodes = 5;
  o.random_policy_episodes = 4;
  o.validation_seed = 9;
  run_training(o);
  const Curves c = read_curves(dir.file("curves.h5"));
  EvaluationOptions e;
  e.scenario = kKick;
  e.random_policy = true;
  e.episodes = 4;
  e.seed = 9;
  const EvaluationResult random = evaluate(e);
  ASSERT_EQ(c.random_policy.size(), c.columns.size());
  EXPECT_EQ(c.random_policy_episodes, 4);
  EXPECT_EQ(c.random_policy[static_cast<std::size_t>(c.column("goal"))], random.mean_of("goal"));
  EXPECT_EQ(c.random_policy[static_cast<std::size_t>(c.column("return"))], random.mean_of("return"));
  EXPECT_EQ(c.random_policy[static_cast<std::size_t>(c.column("distance_error"))], random.mean_of("distance_error"));
  EXPECT_TRUE(std::isnan(c.random_policy[static_cast<std::size_t>(c.column("epsilon"))]));
  EXPECT_EQ(c.summary, Scenario::load(kKick)->spec().summary);
  o.random_policy_episodes = 0;  // none asked for: none written
  o.out = dir.file("none");
  run_training(o);
  EXPECT_TRUE(read_curves(dir.file("none/curves.h5")).random_policy.empty());
}

// A process killed mid-write leaves write_atomically's temporary file; the next run in the folder
// removes those, and nothing else.
TEST(TrainingRunTest, ARunRemovesTheTemporaryFilesOfAKilledOne) {
  test::TempDir dir;
  namespace fs = std::filesystem;
  fs::create_directories(dir.path() / "checkpoints");
  fs::create_directories(dir.path() / "intermediate");
  const std::vector<std::string> stale = {"checkpoints/.trial-01.ckpt.h5.tmp-4242-0", ".model.h5.tmp-17-3",
                                          ".curves.h5.tmp-1-12", "intermediate/.trial-01-episode-000001.h5.tmp-9-1"};
  const std::vector<std::string> kept = {"notes.txt", ".hidden", ".plan.tmp-", ".plan.tmp-12", ".plan.tmp-1-x",
                                         "checkpoints/.tmp-1-2x", "checkpoints/trial-01.ckpt.h5.tmp-1-2"};
  for (const auto& f : stale) std::ofstream(dir.file(f)) << "partial";
  for (const auto& f : kept) std::ofstream(dir.file(f)) << "mine";
  RunOptions o;
  o.scenario = kKick;
  o.out = dir.path().string();
  o.episodes = 2;
  o.random_policy_episodes = 0;
  run_training(o);
  for (const auto& f : stale) EXPECT_FALSE(fs::exists(dir.file(f))) << f;
  for (const auto& f : kept) EXPECT_EQ(test::read_file(dir.file(f)), "mine") << f;
  EXPECT_TRUE(fs::exists(dir.file("model.h5")));
}

// Runs are data: a folder that holds a run is refused without resume or overwrite, naming both
// ways on; overwrite removes that run's outputs (a trial more than now included) and nothing else.
TEST(TrainingRunTest, AFolderThatHoldsARunIsRefusedUnlessResumedOrOverwritten) {
  test::TempDir dir;
  namespace fs = std::filesystem;
  RunOptions o;
  o.scenario = kKick;
  o.out = dir.path().string();
  o.episodes = 2;
  o.trials = 2;
  o.random_policy_episodes = 0;
  run_training(o);
  std::ofstream(dir.file("notes.txt")) << "mine";
  const std::string before = test::read_file(dir.file("model.h5"));
  o.trials = 1;
  EXPECT_THAT([&] { run_training(o); },
              testing::ThrowsMessage<Error>(testing::AllOf(
                  testing::HasSubstr(o.out + " holds a run (checkpoints/trial-01.ckpt.h5 and "),
                  testing::HasSubstr("continue it with --resume, or train into a new folder, or start over with --overwrite"))));
  EXPECT_EQ(test::read_file(dir.file("model.h5")), before);  // nothing touched
  o.overwrite = true;
  run_training(o);
  EXPECT_FALSE(fs::exists(dir.file("trial-02.h5")));
  EXPECT_FALSE(fs::exists(dir.file("checkpoints/trial-02.ckpt.h5")));
  EXPECT_TRUE(fs::exists(dir.file("trial-01.h5")));
  EXPECT_EQ(test::read_file(dir.file("notes.txt")), "mine");
  o.resume = true;
  EXPECT_THROW(run_training(o), UsageError);
  o.overwrite = false;
  EXPECT_NO_THROW(run_training(o));  // resuming a finished run rebuilds its outputs
  o.resume = false;
  o.out = dir.file("a") + std::string(1, '\0') + "b";
  EXPECT_THAT([&] { run_training(o); }, testing::ThrowsMessage<Error>(testing::HasSubstr("holds a NUL byte")));
  EXPECT_FALSE(fs::exists(dir.file("a")));
}

// progress.csv per trial: the curve as it grows (a header, one line per episode, the curves'
// numbers to 17 digits), and after a stop and a resume the same bytes as without.
TEST(TrainingRunTest, EachTrialLogsItsCurveToACsvThatAResumeRewritesTheSame) {
  test::TempDir dir;
  namespace fs = std::filesystem;
  RunOptions o;
  o.scenario = kScripts + "/mountain_car_3d.lua";
  o.episodes = 8;
  o.trials = 2;
  o.checkpoint_every = 3;
  o.random_policy_episodes = 0;
  o.validation_episodes = 0;
  o.out = dir.file("straight");
  run_training(o);
  const Curves c = read_curves(dir.file("straight/curves.h5"));
  for (int t = 0; t < 2; ++t) {
    std::ifstream in(dir.file("straight/trial-0" + std::to_string(t + 1) + ".progress.csv"));
    std::string line;
    std::getline(in, line);
    std::string header = "episode";
    for (const auto& col : c.columns) header += "," + col;
    EXPECT_EQ(line, header);
    for (std::size_t e = 0; e < c.episodes(); ++e) {
      ASSERT_TRUE(std::getline(in, line)) << "episode " << e;
      std::vector<double> values;
      for (std::size_t at = line.find(',') + 1; at != 0; at = line.find(',', at) + 1) values.push_back(std::stod(line.substr(at)));
      EXPECT_EQ(line.substr(0, line.find(',')), std::to_string(e));
      EXPECT_EQ(values, c.trials[static_cast<std::size_t>(t)][e]);  // the curves' numbers, exactly
    }
    EXPECT_FALSE(std::getline(in, line));
  }
  // Stopped after the first episodes, then resumed: the same bytes.
  std::atomic<bool> stop{false};
  o.out = dir.file("resumed");
  o.stop = &stop;
  o.on_episode = [&](int, std::int64_t episode, const std::vector<double>&) {
    if (episode == 4) stop = true;
  };
  EXPECT_FALSE(run_training(o).complete);
  EXPECT_LT(test::read_file(dir.file("resumed/trial-01.progress.csv")).size(),
            test::read_file(dir.file("straight/trial-01.progress.csv")).size());
  stop = false;
  o.on_episode = nullptr;
  o.resume = true;
  EXPECT_TRUE(run_training(o).complete);
  for (const char* f : {"trial-01.progress.csv", "trial-02.progress.csv"}) {
    EXPECT_EQ(test::read_file(dir.file(std::string("resumed/") + f)), test::read_file(dir.file(std::string("straight/") + f))) << f;
  }
}

// --models-every: every trial's model after every N episodes, in intermediate/, before the last.
TEST(TrainingRunTest, IntermediateModelsOfEveryTrial) {
  test::TempDir dir;
  namespace fs = std::filesystem;
  RunOptions o;
  o.scenario = kKick;
  o.out = dir.path().string();
  o.trials = 2;
  o.jobs = 2;
  o.episodes = 5;
  o.models_every = 2;
  o.random_policy_episodes = 0;
  run_training(o);
  std::vector<std::string> names;
  for (const auto& f : fs::directory_iterator(dir.path() / "intermediate")) names.push_back(f.path().filename().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"trial-01-episode-000002.h5", "trial-01-episode-000004.h5",
                                             "trial-02-episode-000002.h5", "trial-02-episode-000004.h5"}));
  const Model m = read_model_file(dir.file("intermediate/trial-02-episode-000004.h5"));
  EXPECT_EQ(std::get<std::int64_t>(m.provenance.at("seed")), 2);
  EXPECT_EQ(std::get<std::int64_t>(m.provenance.at("trained_episodes")), 4);
  EXPECT_FALSE(read_model_file(dir.file("trial-01.h5")).provenance.contains("trained_episodes"));
}

// A scenario's world settings (scenario { world = { ... } }) go into its models' provenance;
// a scenario without them records none.
TEST(TrainingRunTest, TheWorldSettingsAreInTheProvenance) {
  test::TempDir dir;
  RunOptions o;
  o.scenario = kScripts + "/dribble_short_steps.lua";
  o.out = dir.path().string();
  o.trials = 1;
  o.episodes = 2;
  o.random_policy_episodes = 0;
  run_training(o);
  EXPECT_EQ(std::get<std::string>(read_model_file(dir.file("trial-01.h5")).provenance.at("world")), "half_step=0.2");
  test::TempDir kick;
  o.scenario = kKick;
  o.out = kick.path().string();
  run_training(o);
  EXPECT_FALSE(read_model_file(kick.file("trial-01.h5")).provenance.contains("world"));
}

}  // namespace
}  // namespace fsrl::trainer
