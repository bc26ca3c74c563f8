// fsrl-runtime end to end: exit codes, output formats, error lines; and both API examples.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>

#include <fstream>

#include "fsrl/model_file.h"
#include "test_util.h"

namespace fsrl {
namespace {

using ::testing::HasSubstr;

const std::string kCli = FSRL_CLI;

TEST(CliTest, HelpListsEveryCommand) {
  const auto r = test::run_command(kCli + " --help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* c : {"inspect", "check", "decide", "make-model"}) EXPECT_THAT(r.output, HasSubstr(c));
  EXPECT_EQ(test::run_command(kCli + " frobnicate 2>/dev/null").exit_code, 2);
}

TEST(CliTest, MakeInspectCheckDecide) {
  test::TempDir dir;
  const std::string m = dir.file("m.h5");
  ASSERT_EQ(test::run_command(kCli + " make-model -o " + m + " --kernel cosine --seed 5").exit_code, 0);
  const auto inspect = test::run_command(kCli + " inspect " + m);
  EXPECT_EQ(inspect.exit_code, 0);
  EXPECT_THAT(inspect.output, HasSubstr("4290 features"));
  EXPECT_THAT(inspect.output, HasSubstr("0.824 MB"));
  EXPECT_THAT(inspect.output, HasSubstr("kernel 'cosine'"));
  const auto json = test::run_command(kCli + " inspect --json " + m);
  EXPECT_THAT(json.output, HasSubstr("\"weights_bytes\": 823680"));
  EXPECT_EQ(test::run_command(kCli + " check -q " + m).exit_code, 0);

  std::ofstream(dir.file("states.csv")) << "# rho,gamma,phi,phaseType\n400,10,-20,1\nnan,0,0,0\n"
                                           "1,2\n0,0,0,1\n";
  const auto d = test::run_command(kCli + " decide " + m + " -i " + dir.file("states.csv") +
                                   " 2>" + dir.file("err.txt"));
  EXPECT_EQ(d.exit_code, 1);  // two bad lines, answered in place
  EXPECT_EQ(std::count(d.output.begin(), d.output.end(), '\n'), 4);
  EXPECT_THAT(d.output, HasSubstr("\nerror: line 3: state value is NaN or infinite\nerror: line 4: state has the "
                                  "wrong number of values\n"));
  std::ifstream err(dir.file("err.txt"));
  const std::string errors((std::istreambuf_iterator<char>(err)), {});
  EXPECT_THAT(errors, HasSubstr("line 3: state value is NaN or infinite"));
  EXPECT_THAT(errors, HasSubstr("line 4: state has the wrong number of values"));

  const auto j = test::run_command("echo '{\"rho\":400,\"gamma\":10,\"phi\":-20,\"phaseType\":1}' | " +
                                   kCli + " decide --format jsonl --q " + m);
  EXPECT_EQ(j.exit_code, 0);
  EXPECT_THAT(j.output, HasSubstr("\"actions\":{"));
  EXPECT_THAT(j.output, HasSubstr("\"q\":{"));
  const auto bad_json = test::run_command("echo '{\"rho\":1,\"speed\":2}' | " + kCli +
                                          " decide --format jsonl " + m + " 2>&1");
  EXPECT_EQ(bad_json.exit_code, 1);
  EXPECT_THAT(bad_json.output, HasSubstr("missing state value 'gamma'"));
}

TEST(CliTest, AVersion2ModelFromALayoutShowsWhatEachAgentObserves) {
  test::TempDir dir;
  std::ofstream(dir.file("own.json"))
      << R"({"state": [{"name": "x", "min": 0, "max": 1, "cores": 5}, {"name": "y", "min": 0, "max": 1, "cores": 4}],
             "agents": [{"name": "a", "min": -1, "max": 1, "actions": 3, "observes": ["x"]},
                        {"name": "b", "min": -1, "max": 1, "actions": 2}]})";
  const std::string m = dir.file("m.h5");
  ASSERT_EQ(test::run_command(kCli + " make-model -o " + m + " --layout " + dir.file("own.json") +
                              " --kernel cosine").exit_code, 0);
  const auto inspect = test::run_command(kCli + " inspect " + m);
  EXPECT_THAT(inspect.output, HasSubstr("(fsrl.policy v2)"));
  EXPECT_THAT(inspect.output, HasSubstr("observes x (5 features)"));
  const auto json = test::run_command(kCli + " inspect --json " + m);
  EXPECT_THAT(json.output, HasSubstr("\"schema_version\": 2"));
  EXPECT_EQ(test::run_command(kCli + " check -q " + m).exit_code, 0);
  const auto d = test::run_command("echo '0.5,0.25' | " + kCli + " decide " + m);
  EXPECT_EQ(d.exit_code, 0);
  std::ofstream(dir.file("bad.json"))
      << R"({"state": [{"name": "x", "min": 0, "max": 1, "cores": 5}],
             "agents": [{"name": "a", "min": -1, "max": 1, "actions": 3, "observes": ["z"]}]})";
  const auto bad = test::run_command(kCli + " make-model -o " + dir.file("n.h5") + " --layout " +
                                     dir.file("bad.json") + " 2>&1");
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_THAT(bad.output, HasSubstr("agents[0].observes: \"z\" is not a state dimension"));
  // v1 models still say so.
  ASSERT_EQ(test::run_command(kCli + " make-model -o " + dir.file("p.h5") + " --kernel cosine").exit_code, 0);
  EXPECT_THAT(test::run_command(kCli + " inspect " + dir.file("p.h5")).output, HasSubstr("(fsrl.policy v1)"));
}

TEST(CliTest, MakeModelTakesALayoutFile) {
  test::TempDir dir;
  std::ofstream(dir.file("layout.json"))
      << R"({"state": [{"name": "x", "unit": "m", "min": -1.2, "max": 0.6, "cores": 9},
                       {"name": "mode", "values": 3}],
             "agents": [{"name": "ax", "min": -1, "max": 1, "actions": 3},
                        {"name": "ay", "unit": "N", "min": -1, "max": 1, "actions": 5}],
             "centralized": true, "basis": {"width": 4, "normalised": false}})";
  const std::string m = dir.file("m.h5");
  ASSERT_EQ(test::run_command(kCli + " make-model --kernel triangular -o " + m + " --layout " +
                              dir.file("layout.json")).exit_code, 0);
  const auto j = test::run_command(kCli + " inspect --json " + m);
  EXPECT_THAT(j.output, HasSubstr("\"features\": 27"));
  EXPECT_THAT(j.output, HasSubstr("\"actions\": 15"));  // 3 x 5 joint actions
  EXPECT_THAT(j.output, HasSubstr("\"width\": 4.0"));
  EXPECT_EQ(test::run_command(kCli + " check -q " + m).exit_code, 0);
  EXPECT_EQ(test::run_command("echo '0.1,2' | " + kCli + " decide " + m).exit_code, 0);

  std::ofstream(dir.file("bad.json")) << R"({"state": [], "agents": [], "colour": 1})";
  const auto bad = test::run_command(kCli + " make-model -o " + m + " --layout " +
                                     dir.file("bad.json") + " 2>&1");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_THAT(bad.output, HasSubstr("unknown key 'colour'"));
}

TEST(CliTest, CheckFailsWithExitCodeOneAndAReason) {
  test::TempDir dir;
  std::ofstream(dir.file("bad.h5")) << "garbage";
  const auto r = test::run_command(kCli + " check " + dir.file("bad.h5") + " 2>&1");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("invalid: "));
  EXPECT_THAT(r.output, HasSubstr("no HDF5 signature"));
}

// check, inspect and decide read what people just received: isolated by default, so a plugin
// that crashes or hangs is a message and exit code 1, never a signal or a hang; --in-process
// opts out (and then the crash is this process's).
TEST(CliTest, CheckInspectAndDecideAreIsolatedByDefault) {
  test::TempDir dir;
  write_model_file(dir.file("m.h5"), test::valid_model("cosine"));
  const std::string cli = FSRL_CLI;
  const std::string crash = " --plugin " + test::test_plugin_path("crash") + " --allow-kernel-mismatch";
  auto r = test::run_command(cli + " check " + dir.file("m.h5") + crash + " 2>&1");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("validator crashed with signal 11"));
  r = test::run_command("echo 400,10,-20,1 | " + cli + " decide " + dir.file("m.h5") + crash + " 2>&1");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("validator crashed with signal 11"));
  const auto start = std::chrono::steady_clock::now();
  r = test::run_command(cli + " check " + dir.file("m.h5") + " --plugin " + test::test_plugin_path("hang") +
                        " --allow-kernel-mismatch --check-timeout-ms 500 2>&1");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("validator timed out after 500 ms (killed)"));
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
  r = test::run_command(cli + " inspect --json " + dir.file("m.h5") + " 2>&1");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_THAT(r.output, HasSubstr("\"kernel\": \"cosine\""));
  std::ofstream(dir.file("bad.h5")) << "not a model";
  r = test::run_command(cli + " inspect " + dir.file("bad.h5") + " 2>&1");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("no HDF5 signature"));
  // The opt-out runs the plugin here: its crash is this command's (a signal, or the shell's
  // 128 + 11 for it).
  r = test::run_command(cli + " check --in-process " + dir.file("m.h5") + crash + " 2>/dev/null");
  EXPECT_TRUE(r.exit_code == 128 + 11 || r.exit_code == -1) << r.exit_code;
}

TEST(CliTest, ExamplesDecide) {
  test::TempDir dir;
  const std::string m = dir.file("m.h5");
  ASSERT_EQ(test::run_command(kCli + " make-model -o " + m).exit_code, 0);
  const auto cpp = test::run_command(std::string(FSRL_EXAMPLE_CPP) + " " + m);
  EXPECT_EQ(cpp.exit_code, 0);
  EXPECT_THAT(cpp.output, HasSubstr("vx: vx="));
  const auto c = test::run_command(std::string(FSRL_EXAMPLE_C) + " " + m);
  EXPECT_EQ(c.exit_code, 0);
  EXPECT_THAT(c.output, HasSubstr("agent 2: action"));
}

}  // namespace
}  // namespace fsrl
