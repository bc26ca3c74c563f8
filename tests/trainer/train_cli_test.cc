// fsrl-train's exit codes: Ctrl-C checkpoints and exits 130, a broken script exits 3 naming the
// file and line, a usage error exits 2; the trials' threads.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <thread>

#include "fsrl/run/checkpoint.h"
#include "fsrl/run/curves.h"
#include "scripts.h"
#include "fsrl/model_file.h"
#include "test_util.h"

namespace fsrl::trainer {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
namespace fs = std::filesystem;

TEST(TrainCliTest, CtrlCCheckpointsAndExits130) {
  test::TempDir dir;
  const std::string out = dir.file("run");
  test::ChildProcess child({FSRL_TRAIN_CLI, "train", kKick, "-o", out, "--episodes", "100000", "-q",
                            "--no-plot"},
                           dir.file("out.txt"), dir.file("err.txt"));
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  child.kill(SIGINT);
  EXPECT_EQ(child.wait(), 130);
  EXPECT_THAT(test::read_file(dir.file("err.txt")), HasSubstr("continue with --resume"));
  const Checkpoint c = read_checkpoint(out + "/checkpoints/trial-01.ckpt.h5");
  EXPECT_GT(c.next_episode, 0);
  EXPECT_FALSE(fs::exists(out + "/model.h5"));
}

TEST(TrainCliTest, BrokenScriptExits3NamingFileAndLine) {
  test::TempDir dir;
  std::ofstream(dir.file("bad.lua")) << "scenario { name = 'x', environment = 'inwalk_kick' }\nstate {\n"
                                        "  continuous { name = 'rho', min = 0, max = 1, core = 3 },\n}\n";
  const auto r = test::run_command(std::string(FSRL_TRAIN_CLI) + " train " + dir.file("bad.lua") + " -o " +
                                   dir.file("o") + " -q 2>&1");
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_THAT(r.output, HasSubstr("bad.lua:3: continuous: unknown key 'core'"));
  const auto usage = test::run_command(std::string(FSRL_TRAIN_CLI) + " train 2>&1");
  EXPECT_EQ(usage.exit_code, 2);
  EXPECT_THAT(usage.output, HasSubstr("scenario is required"));
}

// A scenario named without a path is one of the scenario folder's ($FSRL_SCRIPTS here; an
// install's share/fsrl/scenarios: tests/install), with or without ".lua"; a path is only a path.
TEST(TrainCliTest, AScenarioIsAFileOrTheNameOfAShippedOne) {
  test::TempDir dir;
  fs::create_directories(dir.file("shipped"));
  fs::copy_file(std::string(kScripts) + "/walk_to_pose.lua", dir.file("shipped/walker.lua"));
  fs::copy_file(std::string(kScripts) + "/inwalk_kick_common.lua", dir.file("shipped/inwalk_kick_common.lua"));
  const std::string env = "FSRL_SCRIPTS=" + dir.file("shipped") + " ";
  for (const char* name : {"walker", "walker.lua"}) {
    const auto r = test::run_command(env + FSRL_TRAIN_CLI + " train " + name + " -o " + dir.file(name) +
                                     " --episodes 2 --validate 0 -q --no-plot 2>&1");
    EXPECT_EQ(r.exit_code, 0) << r.output;
    EXPECT_TRUE(fs::exists(dir.file(name) + "/model.h5")) << name;
  }
  const auto e = test::run_command(env + FSRL_TRAIN_CLI + " evaluate --random -s walker -n 1 2>&1");
  EXPECT_EQ(e.exit_code, 0) << e.output;
  for (const std::string missing : {"runner", "./walker", "shipped/../walker", ".."}) {
    const auto r = test::run_command(env + FSRL_TRAIN_CLI + " train " + missing + " -o " + dir.file("x") + " 2>&1");
    EXPECT_EQ(r.exit_code, 2) << missing;
    EXPECT_THAT(r.output, HasSubstr("no scenario file '" + missing + "', nor a scenario of that name in " +
                                    dir.file("shipped")));
  }
}

// --set over the scenario's declarations: recorded in the model's provenance; a resume with
// other overrides is refused (the scenario's hash covers them); a bad one exits 3 naming it;
// evaluate takes them too.
TEST(TrainCliTest, SetOverridesTheScenariosDeclarations) {
  test::TempDir dir;
  const std::string train = std::string(FSRL_TRAIN_CLI) + " train " + kKick +
                            " --episodes 3 --validate 0 --random-level 0 -q --no-plot -o " + dir.file("o");
  const auto r = test::run_command(train + " --set learning.alpha=0.2 --set learning.lambda=0.8 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Model m = read_model_file(dir.file("o/model.h5"));
  EXPECT_EQ(std::get<std::string>(m.provenance.at("overrides")), "learning.alpha=0.2 learning.lambda=0.8");
  const auto resumed = test::run_command(train + " --resume --set learning.alpha=0.3 2>&1");
  EXPECT_EQ(resumed.exit_code, 1);
  EXPECT_THAT(resumed.output, HasSubstr("cannot resume: the scenario changed"));
  EXPECT_EQ(test::run_command(train + " --resume --set learning.alpha=0.2 --set learning.lambda=0.8 2>&1").exit_code, 0);
  const auto bad = test::run_command(train + "2 --set learning.alpha=7 2>&1");
  EXPECT_EQ(bad.exit_code, 3);
  EXPECT_THAT(bad.output, HasSubstr("alpha must be in (0, 1]"));
  const auto e = test::run_command(std::string(FSRL_TRAIN_CLI) + " evaluate --random -s " + kKick +
                                   " -n 2 --set scenario.decision=0.2 --json 2>&1");
  EXPECT_EQ(e.exit_code, 0) << e.output;
  const auto unknown = test::run_command(std::string(FSRL_TRAIN_CLI) + " evaluate --random -s " + kKick +
                                         " -n 2 --set scenario.colour=red 2>&1");
  EXPECT_EQ(unknown.exit_code, 3);
  EXPECT_THAT(unknown.output, HasSubstr("scenario: unknown key 'colour'"));
}

// Without -j the trials run on one thread per core (at most one per trial); -j sets it.
TEST(TrainCliTest, TrialsRunOnTheCoresUnlessToldOtherwise) {
  test::TempDir dir;
  const std::string train = std::string(FSRL_TRAIN_CLI) + " train " + kKick + " --episodes 2 --trials 64 --validate 0 -q --no-plot -o ";
  const auto cores = std::max(1u, std::min(64u, std::thread::hardware_concurrency()));
  const auto by_default = test::run_command(train + dir.file("a") + " 2>&1");
  ASSERT_EQ(by_default.exit_code, 0) << by_default.output;
  EXPECT_THAT(by_default.output, HasSubstr(" on " + std::to_string(cores) + (cores == 1 ? " thread\n" : " threads\n")));
  const auto one = test::run_command(train + dir.file("b") + " -j 1 2>&1");
  EXPECT_THAT(one.output, HasSubstr(" on 1 thread\n"));
}

// An experiment's table takes each condition's first and last tenth of its own episodes, also
// when its conditions train for different lengths (kick-reliability: 1,500 and 6,000).
TEST(TrainCliTest, ExperimentTableTakesEachConditionsOwnLastTenth) {
  test::TempDir dir;
  fs::copy(kScripts, dir.file("scripts"));
  std::ofstream(dir.file("scripts/inwalk_kick_k500.lua"), std::ios::trunc)
      << "local kick = import 'inwalk_kick_common'\nkick.K = 500\n"
         "kick.proposed { name = 'inwalk_kick_k500', episodes = 10 }\nreturn kick\n";
  std::ofstream(dir.file("scripts/inwalk_kick_sharp.lua"), std::ios::trunc)
      << "local kick = import 'inwalk_kick_common'\nkick.K = 500\n"
         "kick.proposed { name = 'inwalk_kick_sharp', episodes = 30 }\nreturn kick\n";
  const auto r = test::run_command(std::string(FSRL_TRAIN_CLI) + " experiment kick-reliability -q --trials 2 " +
                                   "--held-out-episodes 2 --scripts " + dir.file("scripts") + " -o " + dir.file("out") +
                                   " --set learning.alpha=0.25 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // --set reaches every condition: their models' provenance and the table say so.
  for (const char* slug : {"k500", "sharp"}) {
    const Model m = read_model_file(dir.file(std::string("out/") + slug + "/trial-01.h5"));
    EXPECT_EQ(std::get<std::string>(m.provenance.at("overrides")), "learning.alpha=0.25") << slug;
  }
  EXPECT_THAT(test::read_file(dir.file("out/table.md")), HasSubstr("Every condition with --set learning.alpha=0.25."));
  const std::string table = test::read_file(dir.file("out/table.csv"));
  for (const auto& [slug, episodes] : {std::pair{"k500", 10}, std::pair{"sharp", 30}}) {
    const Curves c = read_curves(dir.file(std::string("out/") + slug + "/curves.h5"));
    ASSERT_EQ(c.episodes(), static_cast<std::size_t>(episodes));
    const int de = c.column("distance_error");
    char row[160];
    std::snprintf(row, sizeof row, "%s,2,%d,%.6g,%.6g,%.6g,%.6g", slug, episodes, c.mean(de, 0, episodes / 10),
                  c.standard_error(de, 0, episodes / 10), c.mean(de, episodes - episodes / 10, episodes),
                  c.standard_error(de, episodes - episodes / 10, episodes));
    EXPECT_THAT(table, HasSubstr(row)) << table;
  }
  EXPECT_THAT(test::read_file(dir.file("out/table.md")), HasSubstr("| distance_error first tenth | distance_error last tenth |"));
}

// figure5-factorial: every cell trains with its own basis (width 2 r, sigma r / 3, normalised
// or not, the traces' features), is evaluated on the held-out starts, and is a row of
// factorial.csv with the figures of its curves; a cell whose step size makes learning diverge
// is reported as diverged, and the experiment goes on.
TEST(TrainCliTest, FactorialTrainsEveryCellWithItsBasisAndReportsDivergence) {
  test::TempDir dir;
  fs::copy(kScripts, dir.file("scripts"));
  std::ofstream(dir.file("scripts/inwalk_kick.lua"), std::ios::trunc)
      << "local kick = import 'inwalk_kick_common'\nkick.proposed { name = 'inwalk_kick', episodes = 10 }\nreturn kick\n";
  const auto r = test::run_command(std::string(FSRL_TRAIN_CLI) + " experiment figure5-factorial -q --trials 1 " +
                                   "--held-out-episodes 1 --alphas 1 --scripts " + dir.file("scripts") + " -o " +
                                   dir.file("out") + " 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string csv = test::read_file(dir.file("out/factorial.csv"));
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 5 * 3 * 3 * 2) << csv;
  // A cell at the scenario's step size: its basis in the model, its figures from its curves.
  const Model m = read_model_file(dir.file("out/cosine-r2-unnormalised/trial-01.h5"));
  EXPECT_EQ(m.basis.kernel, "cosine");
  EXPECT_DOUBLE_EQ(m.basis.width, 4.0);
  EXPECT_DOUBLE_EQ(m.basis.sigma, 2.0 / 3);
  EXPECT_FALSE(m.basis.normalised);
  const Model mixed = read_model_file(dir.file("out/gaussian3sigma-r1-traces-unnormalised/trial-01.h5"));
  EXPECT_TRUE(mixed.basis.normalised);
  EXPECT_THAT(std::get<std::string>(mixed.provenance.at("overrides")), HasSubstr("learning.trace_features=unnormalised"));
  const Curves c = read_curves(dir.file("out/cosine-r2-unnormalised/curves.h5"));
  const int de = c.column("distance_error");
  char row[200];
  std::snprintf(row, sizeof row, "cosine,2,unnormalised,0,1,0,");
  const auto at = csv.find(row);
  ASSERT_NE(at, std::string::npos) << csv;
  std::snprintf(row, sizeof row, ",%g,0,", c.mean(de, 0, 10));  // the area: every episode's mean
  EXPECT_THAT(csv.substr(at, csv.find('\n', at) - at), HasSubstr(row));
  // alpha 1 is too large for the unnormalised features of radius 2 (their squares sum to more
  // than 1): that cell diverges, is a row of its own, and its best step size is the scenario's.
  EXPECT_THAT(csv, HasSubstr("epanechnikov,2,unnormalised,1,0,1,"));
  EXPECT_THAT(r.output, HasSubstr("epanechnikov-r2-unnormalised-a1: learning diverged"));
  const std::string md = test::read_file(dir.file("out/factorial.md"));
  const std::string best = md.substr(md.find("## At each cell's best step size"));
  EXPECT_THAT(best, HasSubstr("| epanechnikov | 2 | unnormalised | 0 |"));
}

}  // namespace
}  // namespace fsrl::trainer
