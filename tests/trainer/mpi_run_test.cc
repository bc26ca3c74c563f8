// fsrl-train under mpirun (trainer/mpi/mpi_cluster.h, docs/scale-out.md), run as a user runs it:
// the outputs of any number of ranks are those of one process, byte for byte; a rank killed
// with SIGKILL fails the job, and --resume then gives the same outputs again; an error in a
// trial on another rank reaches rank 0 and the exit code. Open MPI on localhost, oversubscribed.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <map>
#include <thread>

#include "fsrl/run/checkpoint.h"
#include "scripts.h"
#include "test_util.h"

namespace fsrl::trainer {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

// The date every model records, so that files of different runs can be compared byte for byte.
const std::string kEnv = "SOURCE_DATE_EPOCH=1700000000 ";

std::string mpirun(int ranks) {
  return kEnv + "mpirun --allow-run-as-root --oversubscribe -n " + std::to_string(ranks) + " ";
}

std::string train(const std::string& scenario, const std::string& out, const std::string& extra) {
  return std::string(FSRL_TRAIN_CLI) + " train " + scenario + " -o " + out + " -q --no-plot " + extra;
}

// Every file under `dir`, by its path relative to it.
std::map<std::string, std::string> files_under(const std::string& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file()) files[fs::relative(e.path(), dir).string()] = test::read_file(e.path().string());
  }
  return files;
}

void expect_same_files(const std::string& a, const std::string& b) {
  const auto fa = files_under(a), fb = files_under(b);
  std::vector<std::string> na, nb;
  for (const auto& [name, _] : fa) na.push_back(name);
  for (const auto& [name, _] : fb) nb.push_back(name);
  ASSERT_EQ(na, nb);
  ASSERT_GT(na.size(), 3u);
  for (const auto& [name, bytes] : fa) EXPECT_TRUE(bytes == fb.at(name)) << name << " differs";
}

// The pid of the fsrl-train process that is MPI rank `rank` of the run writing to `out`.
int rank_pid(int rank, const std::string& out) {
  const std::string want = "OMPI_COMM_WORLD_RANK=" + std::to_string(rank);
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string pid = e.path().filename().string();
    if (pid.find_first_not_of("0123456789") != std::string::npos) continue;
    std::string cmdline = test::read_file("/proc/" + pid + "/cmdline");
    std::replace(cmdline.begin(), cmdline.end(), '\0', ' ');
    if (cmdline.find("fsrl-train") == std::string::npos || cmdline.find(out) == std::string::npos) continue;
    std::string environ = test::read_file("/proc/" + pid + "/environ");
    std::replace(environ.begin(), environ.end(), '\0', '\n');
    if (("\n" + environ).find("\n" + want + "\n") != std::string::npos) return std::stoi(pid);
  }
  return -1;
}

TEST(MpiRunTest, AShortFigure5OnThreeRanksWritesWhatOneProcessWrites) {
  test::TempDir dir;
  const std::string args = " experiment figure5 --trials 2 --episodes 12 -q -o ";
  const auto one = test::run_command(kEnv + FSRL_TRAIN_CLI + args + dir.file("one") + " -j 2 2>&1");
  ASSERT_EQ(one.exit_code, 0) << one.output;
  const auto three = test::run_command(mpirun(3) + FSRL_TRAIN_CLI + args + dir.file("three") + " -j 1 2>&1");
  ASSERT_EQ(three.exit_code, 0) << three.output;
  expect_same_files(dir.file("one"), dir.file("three"));  // models, curves, checkpoints, tables, plot
}

TEST(MpiRunTest, AnyNumberOfRanksTrainsTheSameModels) {
  test::TempDir dir;
  const std::string extra = "--trials 5 --episodes 20 --validate 5 --random-level 5 ";
  ASSERT_EQ(test::run_command(kEnv + train(kKick, dir.file("plain"), extra + "-j 2")).exit_code, 0);
  for (const int ranks : {1, 4}) {
    const std::string out = dir.file("ranks" + std::to_string(ranks));
    const auto r = test::run_command(mpirun(ranks) + train(kKick, out, extra + "-j 2") + " 2>&1");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    expect_same_files(dir.file("plain"), out);
  }
}

TEST(MpiRunTest, ARankKilledMidRunThenResumeGivesTheSameOutputs) {
  test::TempDir dir;
  const std::string extra = "--trials 4 --episodes 200 --checkpoint-every 10 --validate 10 --random-level 10 ";
  const auto reference = test::run_command(kEnv + train(kKick, dir.file("reference"), extra + "-j 2"));
  ASSERT_EQ(reference.exit_code, 0);

  const std::string out = dir.file("run");
  test::ChildProcess job({"/bin/sh", "-c", mpirun(3) + train(kKick, out, extra + "-j 1")}, dir.file("out.txt"),
                         dir.file("err.txt"));
  // Once trials have checkpointed, SIGKILL rank 2 (a worker: rank 0 would be the same).
  int victim = -1;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < deadline) {
    if (fs::exists(out + "/checkpoints") &&
        std::distance(fs::directory_iterator(out + "/checkpoints"), fs::directory_iterator{}) >= 2) {
      victim = rank_pid(2, out);
      if (victim > 0) break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_GT(victim, 0) << test::read_file(dir.file("err.txt"));
  ASSERT_EQ(::kill(victim, SIGKILL), 0);
  EXPECT_NE(job.wait(), 0);  // MPI's model: a lost rank ends the job
  // The ranks mpirun ends say at once how to go on.
  const std::string said = test::read_file(dir.file("err.txt"));
  EXPECT_THAT(said, HasSubstr("mpirun ending the job because a rank was lost): every trial keeps its last "
                              "checkpoint; to go on, run under mpirun (any number of ranks) "));
  EXPECT_THAT(said, HasSubstr(out + " -q --no-plot " + extra + "-j 1 --resume"));
  EXPECT_FALSE(fs::exists(out + "/model.h5"));
  int unfinished = 0;
  for (const auto& e : fs::directory_iterator(out + "/checkpoints")) {
    if (e.path().filename().string()[0] == '.') continue;  // a write the kill cut short
    const Checkpoint c = read_checkpoint(e.path().string());
    unfinished += c.next_episode < c.episodes;
  }
  EXPECT_GE(unfinished, 1);  // so the resume below continues trials mid-way

  const auto resumed = test::run_command(mpirun(2) + train(kKick, out, extra + "-j 1 --resume") + " 2>&1");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  expect_same_files(dir.file("reference"), out);
}

TEST(MpiRunTest, AnErrorInAnotherRanksTrialEndsTheJobWithItsMessage) {
  test::TempDir dir;
  std::ofstream(dir.file("late.lua"))
      << "scenario { name = 'late', environment = 'mountain_car_3d' }\n"
         "basis { kernel = 'gaussian', sigma = 0.5 }\n"
         "learning { episodes = 50 }\n"
         "state {\n"
         "  continuous { name = 'x', min = -1.2, max = 0.6, cores = 3 },\n"
         "  continuous { name = 'vx', min = -0.07, max = 0.07, cores = 3 },\n"
         "  continuous { name = 'y', min = -1.2, max = 0.6, cores = 3 },\n"
         "  continuous { name = 'vy', min = -0.07, max = 0.07, cores = 3 },\n"
         "}\n"
         "agents { decomposition = 'decentralized',\n"
         "  agent { name = 'fx', values = { -1, 0, 1 } }, agent { name = 'fy', values = { -1, 0, 1 } } }\n"
         "local steps = 0\n"
         "function reset(rng, world) return { x = -0.5, vx = 0, y = -0.5, vy = 0 } end\n"
         "function features(obs) return { obs.x, obs.vx, obs.y, obs.vy } end\n"
         "function terminal(obs) return obs.x >= 0.5 and obs.y >= 0.5 end\n"
         "function reward(obs, event)\n"
         "  steps = steps + 1\n"
         "  if steps > 12000 then error('late failure') end\n"
         "  return -1\n"
         "end\n";
  const auto r = test::run_command(mpirun(3) + train(dir.file("late.lua"), dir.file("o"), "--trials 3 -j 1") + " 2>&1");
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_THAT(r.output, HasSubstr("late.lua:18: late failure"));
  EXPECT_FALSE(fs::exists(dir.file("o") + "/model.h5"));
}

}  // namespace
}  // namespace fsrl::trainer
