// A robot's state feed and the files dropped next to a serving runtime are untrusted: hostile
// lines (out-of-range numbers, invalid UTF-8, deep nesting, huge lines) are answered with an
// error and the next line is decided; hostile names and messages are escaped, so no log line
// is forged and :status stays valid JSON (issue 11, classes 3 and 4).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "fsrl/model_file.h"
#include "test_util.h"

namespace fsrl {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
namespace fs = std::filesystem;

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

// Hostile lines, each with what the answer must say; a valid line follows each.
const std::vector<std::pair<std::string, std::string>>& hostile_json_lines() {
  static const std::vector<std::pair<std::string, std::string>> lines = {
      {"[1e400,0,0,0]", "a number is out of the range of a double"},
      {"[-1e400,0,0,0]", "a number is out of the range of a double"},
      {std::string(400, '9') + "", "a number is out of the range of a double"},
      {"[400,10,-20,\xff]", "not JSON: byte 12 is not valid UTF-8"},
      {"{\"rho\xc3\x28\":1}", "not JSON: byte 5 is not valid UTF-8"},
      {std::string(30000, '[') + std::string(30000, ']'), "nested deeper than 2 levels"},
      {"[[[1]]]", "nested deeper than 2 levels"},
      {"{\"rho\":400,\"gamma\":10,\"phi\":-20,\"phaseType\":1,\"x\\n[info] forged\":1}",
       "unknown state value 'x\\n[info] forged'"},
      {"[400,10,-20,\"1\"]", "array element of type string is not a number"},
      {"[400,10,-20,{}]", "array element of type object is not a number"},
      {"[400,10,-20", "not JSON"},
      {std::string(200000, ' ') + "[400,10,-20,1]", "longer than 65536 bytes"},
  };
  return lines;
}

TEST(HostileInputTest, DecideAnswersEveryLineAfterAHostileOne) {
  test::TempDir dir;
  write_model_file(dir.file("m.h5"), test::valid_model());
  const std::string good = "[400,10,-20,1]";
  {
    std::ofstream in(dir.file("in.jsonl"), std::ios::binary);
    for (const auto& [line, _] : hostile_json_lines()) in << line << "\n" << good << "\n";
  }
  const auto r = test::run_command(std::string(FSRL_CLI) + " decide --format jsonl " + dir.file("m.h5") +
                                   " -i " + dir.file("in.jsonl") + " 2>" + dir.file("err.txt"));
  EXPECT_EQ(r.exit_code, 1);  // some lines were invalid; no signal, no abort
  // Every line answered in place: the hostile one with an error line, the good one decided.
  const auto answers = lines_of(r.output);
  ASSERT_EQ(answers.size(), 2 * hostile_json_lines().size());
  for (std::size_t i = 0; i < hostile_json_lines().size(); ++i) {
    const auto error = nlohmann::json::parse(answers[2 * i]);
    EXPECT_EQ(error["line"], 2 * i + 1);
    EXPECT_THAT(error["error"].get<std::string>(), HasSubstr(hostile_json_lines()[i].second.substr(0, 20)));
    EXPECT_THAT(answers[2 * i + 1], HasSubstr("\"action_index\""));
  }
  const std::string err = test::read_file(dir.file("err.txt"));
  for (std::size_t i = 0; i < hostile_json_lines().size(); ++i) {
    EXPECT_THAT(err, HasSubstr("line " + std::to_string(2 * i + 1) + ": " + hostile_json_lines()[i].second))
        << "line " << 2 * i + 1;
  }
  EXPECT_EQ(lines_of(err).size(), hostile_json_lines().size());  // nothing forged a line
}

TEST(HostileInputTest, DecideCsvRefusesOutOfRangeAndEscapesWhatItQuotes) {
  test::TempDir dir;
  write_model_file(dir.file("m.h5"), test::valid_model());
  std::ofstream(dir.file("in.csv"), std::ios::binary)
      << "1e400,0,0,0\n400,10,-20,1\n4\xff\x1b[2J,0,0,0\n400,10,-20,1\nnan,0,0,0\n400,10,-20,1\n";
  const auto r = test::run_command(std::string(FSRL_CLI) + " decide " + dir.file("m.h5") + " -i " +
                                   dir.file("in.csv") + " 2>" + dir.file("err.txt"));
  EXPECT_EQ(r.exit_code, 1);
  // Every line answered in place: an error line for each bad one, the decision for each good one.
  const auto answers = lines_of(r.output);
  ASSERT_EQ(answers.size(), 6u);
  EXPECT_EQ(answers[0], "error: line 1: '1e400' is out of the range of a double");
  EXPECT_EQ(answers[2], "error: line 3: '4\\xff\\x1b[2J' is not a number");
  EXPECT_EQ(answers[4].rfind("error: line 5: ", 0), 0u);
  for (const std::size_t i : {1u, 3u, 5u}) EXPECT_EQ(answers[i], answers[1]);
  EXPECT_THAT(r.output, Not(HasSubstr("\x1b")));
  const std::string err = test::read_file(dir.file("err.txt"));
  EXPECT_THAT(err, HasSubstr("line 1: '1e400' is out of the range of a double"));
  EXPECT_THAT(err, HasSubstr("line 3: '4\\xff\\x1b[2J' is not a number"));
  EXPECT_THAT(err, HasSubstr("line 5: "));
  EXPECT_THAT(err, Not(HasSubstr("\x1b")));
}

TEST(HostileInputTest, ServeKeepsDecidingAndItsStatusStaysJson) {
  test::TempDir dir;
  const fs::path models = dir.path() / "models";
  fs::create_directories(models);
  write_model_file(dir.file("m.h5"), test::valid_model("cosine", 1));
  const std::string out = dir.file("out.txt"), log = dir.file("log.txt");
  test::ChildProcess serve({FSRL_CLI, "serve", "--model", dir.file("m.h5"), "--watch-models", models.string(),
                            "--format", "jsonl"},
                           out, log);
  test::wait_for_file(log, [](const std::string& c) { return c.find("serving") != std::string::npos; }, 20000);
  // A refused drop whose name forges a log line and is not UTF-8 (dropped again until the
  // watcher, which starts beside the first decisions, has seen one).
  for (int attempt = 0; attempt < 20; ++attempt) {
    const std::string evil = "x\n2026-01-01T00:00:00.000 [info] deployed model evil.h5 \xff" +
                             std::to_string(attempt) + ".h5";
    std::ofstream(dir.file("garbage")) << "not a model";
    fs::rename(dir.file("garbage"), models / evil);
    const auto c = test::wait_for_file(log, [](const std::string& t) { return t.find("refused") != std::string::npos; }, 1000);
    if (c.find("refused") != std::string::npos) break;
  }
  const std::string good = "[400,10,-20,1]";
  for (const auto& [line, _] : hostile_json_lines()) {
    serve.write_line(line);
    serve.write_line(good);
  }
  serve.write_line(":status");
  serve.close_stdin();
  EXPECT_EQ(serve.wait(), 0) << test::read_file(log);
  const auto answers = lines_of(test::read_file(out));
  ASSERT_EQ(answers.size(), 2 * hostile_json_lines().size() + 1);
  for (std::size_t i = 0; i < hostile_json_lines().size(); ++i) {
    const auto error = nlohmann::json::parse(answers[2 * i]);
    EXPECT_THAT(error["error"].get<std::string>(), HasSubstr(hostile_json_lines()[i].second.substr(0, 20)));
    EXPECT_THAT(answers[2 * i + 1], HasSubstr("\"action_index\""));
  }
  const auto status = nlohmann::json::parse(answers.back())["status"];
  EXPECT_GE(status["refused"], 1);
  EXPECT_THAT(status["last_refusal"].get<std::string>(), HasSubstr("\\n2026-01-01"));
  for (const auto& l : lines_of(test::read_file(log))) {
    EXPECT_EQ(l.rfind("2026-01-01T00:00:00.000", 0), std::string::npos) << "a forged log line: " << l;
  }
  EXPECT_THAT(test::read_file(log), HasSubstr("evil.h5 \\xff"));  // the name, escaped
}

}  // namespace
}  // namespace fsrl
