// Training runs: the written model decides in the runtime exactly as in training; the same seed
// gives the same model; stopping, SIGKILL and resuming change nothing; script errors stop a run
// cleanly with nothing half-written.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include "fsrl/error.h"
#include "fsrl/model_file.h"
#include "fsrl/policy.h"
#include "fsrl/run/checkpoint.h"
#include "fsrl/learning/environment.h"
#include "fsrl/run/evaluate.h"
#include "fsrl/run/training_run.h"
#include "fsrl/scenario/scenario.h"
#include "scripts.h"
#include "test_util.h"

namespace fsrl::trainer {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

TrialOptions short_trial(const std::string& checkpoint = "") {
  TrialOptions o;
  o.scenario = kKick;
  o.seed = 11;
  o.episodes = 12;
  o.checkpoint = checkpoint;
  o.checkpoint_every = 4;
  return o;
}

std::vector<float> all_weights(const Model& m) {
  std::vector<float> w;
  for (const auto& a : m.agents) w.insert(w.end(), a.weights.begin(), a.weights.end());
  return w;
}

TEST(TrialTest, DeployedModelDecidesBitForBitAsInTraining) {
  test::TempDir dir;
  const TrialResult r = run_trial(short_trial());
  ASSERT_TRUE(r.complete);
  EXPECT_EQ(r.curve.size(), 12u);
  const std::string path = dir.file("model.h5");
  write_model_file(path, r.model);
  // The runtime loads it (validating, and checking the golden examples with its plugin) ...
  auto policy = Policy::load(path);
  Workspace ws(*policy);
  const GoldenExamples& g = r.model.golden;
  const std::size_t dims = policy->model().state.size();
  ASSERT_GE(g.count(dims), 10u);  // the last distinct states the trial decided on
  for (std::size_t i = 0; i < g.count(dims); ++i) {
    ASSERT_EQ(decide(*policy, std::span(g.states).subspan(i * dims, dims), ws), DecideStatus::kOk);
    // ... and decides them with exactly the learner's Q-values and greedy actions.
    const auto q = ws.q_values();
    for (std::size_t a = 0; a < q.size(); ++a) {
      ASSERT_EQ(static_cast<double>(q[a]), g.q_values[i * q.size() + a]) << "state " << i << " action " << a;
    }
    for (std::size_t k = 0; k < policy->num_agents(); ++k) {
      ASSERT_EQ(ws.actions()[k], g.actions[i * policy->num_agents() + k]);
    }
  }
  EXPECT_EQ(std::get<std::string>(r.model.provenance.at("scenario")), "inwalk_kick.lua");
  EXPECT_EQ(std::get<std::int64_t>(r.model.provenance.at("episodes")), 12);
  EXPECT_FALSE(std::get<std::string>(r.model.provenance.at("scenario_hash")).empty());
}

TEST(TrialTest, LearningChangesTheWeights) {
  const TrialResult r = run_trial(short_trial());
  std::size_t nonzero = 0;
  for (const float w : all_weights(r.model)) nonzero += w != 0.0f;
  EXPECT_GT(nonzero, 100u);
  // Every episode's row: return, decisions, epsilon, then the kick's metrics.
  EXPECT_EQ(r.columns, (std::vector<std::string>{"return", "decisions", "epsilon", "distance_error",
                                                 "angle_error", "touched", "goal", "sim_time"}));
  EXPECT_EQ(r.curve.front()[2], 1.0);  // epsilon = exp(0)
  EXPECT_NEAR(r.curve.back()[2], std::exp(-15.0 * 11 / 12), 1e-12);
}

TEST(TrialTest, SameSeedSameModelBitForBit) {
  test::TempDir dir;
  setenv("SOURCE_DATE_EPOCH", "1700000000", 1);
  const TrialResult a = run_trial(short_trial()), b = run_trial(short_trial());
  TrialOptions other = short_trial();
  other.seed = 12;
  const TrialResult c = run_trial(other);
  EXPECT_EQ(all_weights(a.model), all_weights(b.model));
  EXPECT_EQ(a.curve, b.curve);
  EXPECT_NE(all_weights(a.model), all_weights(c.model));
  write_model_file(dir.file("a.h5"), a.model);
  write_model_file(dir.file("b.h5"), b.model);
  unsetenv("SOURCE_DATE_EPOCH");
  EXPECT_EQ(test::read_file(dir.file("a.h5")), test::read_file(dir.file("b.h5")));  // the file too
}

// A trial of a run checks that it reads the sources the run started from: a script edited during
// the run is refused before training, naming both hashes.
TEST(TrialTest, AScenarioEditedDuringTheRunIsRefused) {
  test::TempDir dir;
  const std::string copy = dir.file("kick.lua");
  fs::copy_file(kKick, copy);
  fs::copy_file(fs::path(kKick).parent_path() / "inwalk_kick_common.lua", dir.file("inwalk_kick_common.lua"));
  TrialOptions o = short_trial();
  o.scenario = copy;
  o.episodes = 2;
  o.scenario_hash = Scenario::load(copy)->spec().hash;
  EXPECT_TRUE(run_trial(o).complete);  // the same sources
  std::ofstream(copy, std::ios::app) << "\n-- edited\n";
  EXPECT_THAT([&] { run_trial(o); }, ::testing::ThrowsMessage<fsrl::Error>(HasSubstr(
                                         "kick.lua: the scenario changed since the run started (hash " +
                                         o.scenario_hash + ", now ")));
  // An imported module counts as well.
  o.scenario_hash = Scenario::load(copy)->spec().hash;
  std::ofstream(dir.file("inwalk_kick_common.lua"), std::ios::app) << "\n-- edited\n";
  EXPECT_THROW(run_trial(o), fsrl::Error);
}

// The authors' dribbling settings in a trial: softmax over a box (tabular) basis. Reproducible,
// the curves' epsilon column holds the episode's temperature, and the model decides greedily.
TEST(TrialTest, SoftmaxOverABoxBasisTrainsReproducibly) {
  test::TempDir dir;
  std::ofstream(dir.file("softmax.lua"))
      << "local car = import 'mountain_car_common'\n"
         "scenario { name = 'softmax_box', environment = 'mountain_car_3d' }\n"
         "basis { kernel = 'box' }\n"
         "learning { alpha = 0.5, gamma = 0.99, lambda = 0.9, selection = 'softmax', temperature = 20, "
         "decay = math.log(20) * 6, episodes = 8 }\n"
         "state(car.state)\n"
         "agents { decomposition = 'decentralized', agent { name = 'fx', values = { -1, 0, 1 } },\n"
         "  agent { name = 'fy', values = { -1, 0, 1 } } }\n"
         "reset, features, terminal = car.reset, car.features, car.terminal\n"
         "reward = car.reward_per_axis\n";
  fs::copy_file(std::string(FSRL_SCRIPTS_DIR) + "/mountain_car_common.lua", dir.file("mountain_car_common.lua"));
  TrialOptions o;
  o.scenario = dir.file("softmax.lua");
  o.seed = 5;
  const TrialResult a = run_trial(o), b = run_trial(o);
  ASSERT_TRUE(a.complete);
  EXPECT_EQ(all_weights(a.model), all_weights(b.model));
  EXPECT_EQ(a.curve, b.curve);
  EXPECT_EQ(a.model.basis.kernel, "box");
  ASSERT_EQ(a.columns[2], "epsilon");
  ASSERT_EQ(a.curve.size(), 8u);
  EXPECT_DOUBLE_EQ(a.curve[0][2], 21.0);  // 1 + 20
  EXPECT_NEAR(a.curve[7][2], 1.0 + 20.0 * std::pow(0.05, 6.0 * 7 / 8), 1e-9);
  o.seed = 6;
  EXPECT_NE(all_weights(run_trial(o).model), all_weights(a.model));
}

TEST(TrialTest, StopAndResumeGiveTheUninterruptedModel) {
  test::TempDir dir;
  const TrialResult reference = run_trial(short_trial());
  std::atomic<bool> stop{false};
  TrialOptions o = short_trial(dir.file("ckpt.h5"));
  o.stop = &stop;
  o.on_episode = [&](std::int64_t ep, const std::vector<double>&) { stop = ep == 6; };
  const TrialResult first = run_trial(o);
  EXPECT_FALSE(first.complete);
  EXPECT_EQ(first.curve.size(), 7u);
  const Checkpoint c = read_checkpoint(o.checkpoint);
  EXPECT_EQ(c.next_episode, 7);
  stop = false;
  o.on_episode = {};
  o.resume = true;
  const TrialResult resumed = run_trial(o);
  ASSERT_TRUE(resumed.complete);
  EXPECT_EQ(all_weights(resumed.model), all_weights(reference.model));
  EXPECT_EQ(resumed.curve, reference.curve);
  EXPECT_EQ(resumed.model.golden.states, reference.model.golden.states);
}

TEST(TrialTest, IntermediateModelsHoldTheLearnerAtTheirEpisode) {
  test::TempDir dir;
  const TrialResult reference = run_trial(short_trial());
  // Stopped after 8 episodes: the checkpoint holds the learner's weights at that point.
  std::atomic<bool> stop{false};
  TrialOptions stopped = short_trial(dir.file("ckpt.h5"));
  stopped.stop = &stop;
  stopped.on_episode = [&](std::int64_t ep, const std::vector<double>&) { stop = ep == 7; };
  ASSERT_FALSE(run_trial(stopped).complete);
  const Checkpoint c = read_checkpoint(stopped.checkpoint);
  ASSERT_EQ(c.next_episode, 8);

  TrialOptions o = short_trial();
  o.models_every = 4;
  o.models_prefix = dir.file("trial-01");
  const TrialResult r = run_trial(o);
  ASSERT_TRUE(r.complete);
  EXPECT_EQ(all_weights(r.model), all_weights(reference.model));  // writing them changes nothing
  EXPECT_EQ(r.curve, reference.curve);
  EXPECT_TRUE(fs::exists(dir.file("trial-01-episode-000004.h5")));
  EXPECT_FALSE(fs::exists(dir.file("trial-01-episode-000012.h5")));  // the final model is the trial's
  // The runtime loads the model after 8 episodes (its golden examples checked against its own
  // decisions), and its fused weights are the checkpoint's.
  auto policy = Policy::load(dir.file("trial-01-episode-000008.h5"));
  EXPECT_EQ(std::get<std::int64_t>(policy->model().provenance.at("trained_episodes")), 8);
  EXPECT_EQ(std::get<std::int64_t>(policy->model().provenance.at("episodes")), 12);
  ASSERT_EQ(policy->num_views(), 1u);
  const Policy::View& view = policy->view(0);
  ASSERT_EQ(view.features().num_features() * view.row_stride(), c.weights.size());
  EXPECT_TRUE(std::equal(c.weights.begin(), c.weights.end(), view.weights()));
  EXPECT_NE(all_weights(policy->model()), all_weights(r.model));
  o.models_prefix.clear();  // nowhere to write them: refused before any episode
  EXPECT_THAT([&] { run_trial(o); }, ::testing::ThrowsMessage<Error>(HasSubstr("models_every = 4 needs models_prefix")));
}

TEST(TrialTest, ResumeRefusesAChangedScenario) {
  test::TempDir dir;
  const std::string script = dir.file("kick.lua");
  fs::copy_file(kKick, script);
  fs::copy_file(kScripts + "/inwalk_kick_common.lua", dir.file("inwalk_kick_common.lua"));
  std::atomic<bool> stop{true};
  TrialOptions o = short_trial(dir.file("ckpt.h5"));
  o.scenario = script;
  o.stop = &stop;
  run_trial(o);  // stops at once, checkpointing episode 0
  ASSERT_TRUE(fs::exists(o.checkpoint));
  std::ofstream(dir.file("inwalk_kick_common.lua"), std::ios::app) << "\n-- edited\n";
  o.stop = nullptr;
  o.resume = true;
  try {
    run_trial(o);
    FAIL() << "resumed with a changed module";
  } catch (const fsrl::Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("cannot resume: the scenario changed"));
  }
}

TEST(TrialTest, ScriptErrorStopsTheRunWithNothingHalfWritten) {
  test::TempDir dir;
  fs::copy_file(kScripts + "/inwalk_kick_common.lua", dir.file("inwalk_kick_common.lua"));
  // The proposed model, whose reward fails in the fourth episode.
  std::ofstream(dir.file("kick.lua")) << R"(local kick = import "inwalk_kick_common"
kick.proposed { name = "broken" }
local calls, paper_reward = 0, reward
function reward(obs, event)
  if obs.time == obs.phase_time then calls = calls + 1 end
  if calls == 4 then error('reward broke') end
  return paper_reward(obs, event)
end
)";
  RunOptions o;
  o.scenario = dir.file("kick.lua");
  o.out = dir.file("out");
  o.episodes = 40;
  o.checkpoint_every = 1;
  try {
    run_training(o);
    FAIL() << "the run went on";
  } catch (const ScriptError& e) {
    EXPECT_THAT(e.what(), HasSubstr("kick.lua:"));
    EXPECT_THAT(e.what(), HasSubstr("reward broke"));
    EXPECT_THAT(e.what(), HasSubstr("stack traceback"));
  }
  EXPECT_FALSE(fs::exists(o.out + "/model.h5"));
  EXPECT_FALSE(fs::exists(o.out + "/curves.h5"));
  const Checkpoint c = read_checkpoint(o.out + "/checkpoints/trial-01.ckpt.h5");  // intact
  EXPECT_GT(c.next_episode, 0);
  for (const auto& entry : fs::directory_iterator(o.out + "/checkpoints")) {
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos);
  }
}

TEST(TrialTest, ParallelTrialsEqualSequentialOnes) {
  test::TempDir dir;
  RunOptions o;
  o.scenario = kKick;
  o.episodes = 6;
  o.trials = 3;
  o.seed = 5;
  o.jobs = 3;
  o.out = dir.file("parallel");
  const RunResult parallel = run_training(o);
  o.jobs = 1;
  o.out = dir.file("sequential");
  const RunResult sequential = run_training(o);
  ASSERT_TRUE(parallel.complete && sequential.complete);
  for (int t = 0; t < 3; ++t) {
    EXPECT_EQ(parallel.curves.trials[t], sequential.curves.trials[t]);
    const Model a = read_model_file(dir.file("parallel") + "/trial-0" + std::to_string(t + 1) + ".h5");
    const Model b = read_model_file(dir.file("sequential") + "/trial-0" + std::to_string(t + 1) + ".h5");
    EXPECT_EQ(all_weights(a), all_weights(b));
  }
  EXPECT_NE(parallel.curves.trials[0], parallel.curves.trials[1]);  // seeds 5, 6, 7
  const Curves back = read_curves(dir.file("parallel") + "/curves.h5");
  EXPECT_EQ(back.trials, parallel.curves.trials);
  EXPECT_EQ(back.seeds, (std::vector<std::uint64_t>{5, 6, 7}));
  EXPECT_TRUE(fs::exists(dir.file("parallel") + "/model.h5"));
}

TEST(TrialTest, KilledAtAnyMomentResumesToTheSameModel) {
  test::TempDir dir;
  const std::string out = dir.file("killed");
  auto args = [&](const std::string& folder, bool resume) {
    std::vector<std::string> a = {FSRL_TRAIN_CLI, "train", kKick, "-o", folder, "--episodes", "200",
                                  "--seed", "3", "--checkpoint-every", "5", "-q", "--no-plot"};
    if (resume) a.push_back("--resume");
    return a;
  };
  // The uninterrupted run, timed, so that the kills land anywhere inside a run on any machine.
  const auto t0 = std::chrono::steady_clock::now();
  test::ChildProcess reference(args(dir.file("reference"), false), dir.file("out2.txt"), dir.file("err2.txt"));
  ASSERT_EQ(reference.wait(), 0) << test::read_file(dir.file("err2.txt"));
  const auto run_ms = std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - t0).count();
  std::mt19937 rng(7);
  int kills = 0;
  for (int round = 0; round < 6; ++round) {
    test::ChildProcess child(args(out, round > 0), dir.file("out.txt"), dir.file("err.txt"));
    std::this_thread::sleep_for(std::chrono::milliseconds(run_ms / 20 + rng() % (run_ms / 4 + 1)));
    child.kill(SIGKILL);
    const int code = child.wait();
    if (child.signal() == SIGKILL) {
      ++kills;
    } else {
      ASSERT_EQ(code, 0) << test::read_file(dir.file("err.txt"));
    }
    const std::string ckpt = out + "/checkpoints/trial-01.ckpt.h5";
    if (fs::exists(ckpt)) read_checkpoint(ckpt);  // always complete, never torn
  }
  EXPECT_GE(kills, 3);
  test::ChildProcess last(args(out, true), dir.file("out.txt"), dir.file("err.txt"));
  ASSERT_EQ(last.wait(), 0) << test::read_file(dir.file("err.txt"));
  const Model a = read_model_file(out + "/trial-01.h5");
  const Model b = read_model_file(dir.file("reference") + "/trial-01.h5");
  EXPECT_EQ(all_weights(a), all_weights(b));
  EXPECT_EQ(a.golden.q_values, b.golden.q_values);
  EXPECT_EQ(read_curves(out + "/curves.h5").trials, read_curves(dir.file("reference") + "/curves.h5").trials);
}

}  // namespace
}  // namespace fsrl::trainer
