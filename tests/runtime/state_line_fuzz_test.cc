// A generated stdin fuzz of `decide` and `serve` (built and run under AddressSanitizer and UBSan
// in .ci/run as well): thousands of hostile state lines (random bytes, invalid UTF-8, deep and
// unbalanced nesting, huge and tiny numbers, NaN spellings, long lines, valid lines mutated at
// one byte), each followed by a valid line. Neither command may end by a signal, and every line
// gets exactly one answer or one error (issue 11, class 4).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <random>
#include <sstream>

#include "fsrl/model_file.h"
#include "test_util.h"

namespace fsrl {
namespace {

// One hostile line from `rng` (never containing a newline: each is one input line).
std::string hostile_line(std::mt19937_64& rng, bool json) {
  auto pick = [&](std::size_t n) { return static_cast<std::size_t>(rng() % n); };
  const char* numbers[] = {"1e400", "-1e400", "1e-400", "nan", "inf", "-inf", "NaN", "0x1p1024",
                           "400", "-0", "1e308", "4.9e-324", "99999999999999999999999", "1.",
                           ".5", "+3", "--1", "1e", "0", "1"};
  std::string s;
  switch (pick(7)) {
    case 0: {  // random bytes
      const std::size_t n = pick(200);
      for (std::size_t i = 0; i < n; ++i) {
        char c = static_cast<char>(rng() & 0xff);
        s.push_back(c == '\n' ? ' ' : c);
      }
      break;
    }
    case 1: {  // deep or unbalanced nesting
      const std::size_t depth = pick(2) ? pick(40000) : pick(5);
      s.assign(depth, pick(2) ? '[' : '{');
      if (pick(2)) s.append(pick(depth + 1), ']');
      break;
    }
    case 2: {  // four numbers from the edge list
      s = json ? "[" : "";
      for (int i = 0; i < 4; ++i) s += std::string(i ? "," : "") + numbers[pick(std::size(numbers))];
      if (json) s += "]";
      break;
    }
    case 3:  // a long line
      s.assign(60000 + pick(20000), pick(2) ? ' ' : '9');
      break;
    case 4: {  // an object with hostile keys
      s = "{\"rho\":400,\"gamma\":10,\"phi\":-20,\"phaseType\":1,\"";
      for (std::size_t i = 0, n = pick(30); i < n; ++i) s.push_back(static_cast<char>(0x80 + pick(128)));
      s += "\":1}";
      break;
    }
    default: {  // a valid line mutated at one byte
      s = json ? "{\"rho\":400,\"gamma\":10,\"phi\":-20,\"phaseType\":1}" : "400,10,-20,1";
      s[pick(s.size())] = static_cast<char>(pick(2) ? (rng() & 0xff) : "[]{}\",:\\e."[pick(11)]);
      if (s.find('\n') != std::string::npos) s[s.find('\n')] = ' ';
    }
  }
  return s;
}

class StateLineFuzzTest : public ::testing::TestWithParam<const char*> {};

TEST_P(StateLineFuzzTest, DecideAndServeAnswerEveryLine) {
  const std::string format = GetParam();
  const bool json = format == "jsonl";
  test::TempDir dir;
  write_model_file(dir.file("m.h5"), test::valid_model("cosine"));
  std::mt19937_64 rng(json ? 17 : 18);
  constexpr int kLines = 3000;
  const std::string good = json ? "[400,10,-20,1]" : "400,10,-20,1";
  {
    std::ofstream in(dir.file("in.txt"), std::ios::binary);
    for (int i = 0; i < kLines; ++i) in << hostile_line(rng, json) << "\n" << good << "\n";
  }
  for (const std::string& command : {"decide --format " + format + " " + dir.file("m.h5"),
                                    "serve --format " + format + " --model " + dir.file("m.h5")}) {
    SCOPED_TRACE(command);
    const auto r = test::run_command(std::string(FSRL_CLI) + " " + command + " < " + dir.file("in.txt") +
                                     " 2>" + dir.file("err.txt"));
    ASSERT_GE(r.exit_code, 0) << "ended by a signal";
    ASSERT_LE(r.exit_code, 1) << test::read_file(dir.file("err.txt")).substr(0, 2000);
    // Every valid line is decided; a hostile line is answered with an error or (when its
    // mutation left a valid state, or blank or a comment) decided or skipped.
    std::istringstream out(r.output);
    int decided = 0, errors = 0;
    for (std::string l; std::getline(out, l);) {
      if (l.find("\"error\"") != std::string::npos || l.rfind("error: line ", 0) == 0) {
        ++errors;
      } else {
        ++decided;
      }
    }
    const std::string err = test::read_file(dir.file("err.txt"));
    if (command.rfind("decide", 0) == 0) {  // decide also says each bad line on stderr
      EXPECT_EQ(errors, static_cast<int>(std::count(err.begin(), err.end(), '\n')));
    }
    EXPECT_GE(decided, kLines);
    EXPECT_LE(decided + errors, 2 * kLines);
    EXPECT_GE(errors, kLines / 2);
  }
}

INSTANTIATE_TEST_SUITE_P(Formats, StateLineFuzzTest, ::testing::Values("jsonl", "csv"));

}  // namespace
}  // namespace fsrl
