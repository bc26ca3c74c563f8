// fsrl-runtime serve end to end: decisions on stdin while models and plugins are dropped into
// watched folders; bad files are refused with a log line and a counter, serving goes on.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>

#include "fsrl/model_file.h"
#include "fsrl/policy.h"
#include "test_util.h"

namespace fsrl {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

std::size_t count_lines(const std::string& s) {
  return static_cast<std::size_t>(std::count(s.begin(), s.end(), '\n'));
}

// Occurrences of `needle` in `s`: the replies of one kind so far (decisions, status lines), so a
// wait ends on the reply it asked for, not on any line that was still queued.
std::size_t count_of(const std::string& s, const std::string& needle) {
  std::size_t n = 0;
  for (auto at = s.find(needle); at != std::string::npos; at = s.find(needle, at + 1)) ++n;
  return n;
}

TEST(ServeTest, SwapsDroppedFilesAndRefusesBadOnes) {
  test::DeploySetup setup;
  const test::TempDir& dir = setup.dir;
  const fs::path &models = setup.models, &plugins = setup.plugins;
  const Model &a = setup.a, &b = setup.b;
  const std::vector<double> s = {400, 10, -20, 1};
  const std::string line = "[400,10,-20,1]";
  const std::string out = dir.file("out.txt"), log = dir.file("log.txt");
  test::ChildProcess serve({FSRL_CLI, "serve", "--model", dir.file("a.h5"), "--watch-models",
                            models.string(), "--watch-plugins", plugins.string()},
                           out, log);
  auto lines_at_least = [](std::size_t n) {
    return [n](const std::string& c) { return count_lines(c) >= n; };
  };
  auto replies_at_least = [](const char* kind, std::size_t n) {
    return [kind, n](const std::string& c) { return count_of(c, kind) >= n; };
  };
  const char* const kStatus = "{\"status\"";
  const char* const kDecision = "{\"action_index\"";
  auto version_reaches = [&](int v) {
    for (int tries = 0; tries < 200; ++tries) {
      const auto asked = count_of(test::read_file(out), kStatus) + 1;
      serve.write_line(":status");
      const auto c = test::wait_for_file(out, replies_at_least(kStatus, asked), 2000);
      const auto last = c.rfind("\"version\":");
      if (last != std::string::npos && std::stoi(c.substr(last + 10)) >= v) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return false;
  };

  serve.write_line(line);
  auto c = test::wait_for_file(out, lines_at_least(1));
  EXPECT_THAT(c, HasSubstr(test::expected_action_index(a, s)));
  EXPECT_THAT(c, HasSubstr("\"version\":1"));

  // A new model: validated out of process, then swapped in.
  test::drop(dir.file("b.h5"), models, "b.h5");
  ASSERT_TRUE(version_reaches(2)) << test::read_file(log);
  const auto decided = count_of(test::read_file(out), kDecision) + 1;
  serve.write_line(line);
  c = test::wait_for_file(out, replies_at_least(kDecision, decided));
  EXPECT_THAT(c.substr(c.rfind(kDecision)), HasSubstr(test::expected_action_index(b, s)));

  // A corrupt model and a plugin that crashes in its self-test: refused, serving goes on.
  const auto size = fs::file_size(dir.file("a.h5"));
  fs::copy_file(dir.file("a.h5"), dir.file("bad.h5"));
  fs::resize_file(dir.file("bad.h5"), size / 2);
  test::drop(dir.file("bad.h5"), models, "bad.h5");
  test::drop(test::test_plugin_path("crash"), plugins, "libfsrl_basis_cosine.so");
  const auto refusals = test::wait_for_file(log, [](const std::string& l) {
    return count_lines(l) >= 4 && l.find("validator crashed") != std::string::npos;
  });
  EXPECT_THAT(refusals, HasSubstr("refused model " + (models / "bad.h5").string()));
  EXPECT_THAT(refusals, HasSubstr("validator crashed with signal 11"));
  EXPECT_THAT(refusals, HasSubstr("still serving version 2"));

  // A good plugin for the model's kernel: the model is rebound to it.
  fs::remove(plugins / "libfsrl_basis_cosine.so");
  test::drop(std::string(FSRL_BUILD_PLUGIN_DIR) + "/libfsrl_basis_cosine.so", plugins,
       "libfsrl_basis_cosine.so");
  ASSERT_TRUE(version_reaches(3)) << test::read_file(log);
  serve.write_line(":status");
  c = test::wait_for_file(out, [](const std::string& x) { return x.find("\"refused\":2") != std::string::npos; });
  EXPECT_THAT(c, HasSubstr("\"refused\":2"));
  EXPECT_THAT(c, HasSubstr("\"accepted\":2"));

  // A bad state line is an error line, not an exit.
  serve.write_line("[1,2]");
  serve.write_line(line);
  serve.close_stdin();
  EXPECT_EQ(serve.wait(), 0);
  c = test::read_file(out);
  EXPECT_THAT(c, HasSubstr("{\"error\":\"state has the wrong number of values\""));
  EXPECT_THAT(c.substr(c.rfind("{\"action_index\"")), HasSubstr("\"version\":3"));
}

// serve reads a named-field state by the names of the model that decides it: a swap storm
// between two models with the same dimensions in another order never misreads a state.
TEST(ServeTest, ANamedStateIsReadByTheModelThatDecidesItWhileSwapping) {
  test::TempDir dir;
  const fs::path models = dir.path() / "models";
  fs::create_directories(models);
  const Model a = test::valid_model("cosine", 4), b = test::reordered(a);
  write_model_file(dir.file("a.h5"), a);
  write_model_file(dir.file("b.h5"), b);
  const std::vector<std::map<std::string, double>> states = {
      {{"rho", 400}, {"gamma", 10}, {"phi", -20}, {"phaseType", 1}},
      {{"rho", 150}, {"gamma", -30}, {"phi", 40}, {"phaseType", 0}},
      {{"rho", 900}, {"gamma", 5}, {"phi", 0}, {"phaseType", 1}},
      {{"rho", 60}, {"gamma", 60}, {"phi", -60}, {"phaseType", 0}}};
  std::vector<std::string> lines;
  std::vector<std::int32_t> expected[2];  // agent 0's action for each state: a, b
  int told_apart = 0;
  const auto pa = Policy::load_trusted(dir.file("a.h5")), pb = Policy::load_trusted(dir.file("b.h5"));
  for (const auto& named : states) {
    nlohmann::json j;
    for (const auto& [name, value] : named) j[name] = value;
    lines.push_back(j.dump());
    Workspace wa(*pa), wb(*pb), misread(*pb);
    ASSERT_EQ(decide(*pa, test::by_names(a, named), wa), DecideStatus::kOk);
    ASSERT_EQ(decide(*pb, test::by_names(b, named), wb), DecideStatus::kOk);
    ASSERT_EQ(decide(*pb, test::by_names(a, named), misread), DecideStatus::kOk);
    expected[0].push_back(wa.actions()[0]);
    expected[1].push_back(wb.actions()[0]);
    told_apart += misread.actions()[0] != wb.actions()[0];
  }
  ASSERT_GT(told_apart, 0);  // a misread would show

  const std::string out = dir.file("out.txt"), log = dir.file("log.txt");
  test::ChildProcess serve({FSRL_CLI, "serve", "--model", dir.file("a.h5"), "--watch-models", models.string()},
                           out, log);
  test::wait_for_file(log, [](const std::string& c) { return c.find("serving") != std::string::npos; });
  std::size_t written = 0;
  int drops = 0;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(4);
  while (std::chrono::steady_clock::now() < until) {
    test::drop(dir.file(drops % 2 == 0 ? "b.h5" : "a.h5"), models, drops % 2 == 0 ? "b.h5" : "a.h5");
    ++drops;
    for (int k = 0; k < 300; ++k) serve.write_line(lines[written++ % lines.size()]);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  serve.close_stdin();
  EXPECT_EQ(serve.wait(), 0) << test::read_file(log);

  std::istringstream replies(test::read_file(out));
  std::size_t k = 0, from_b = 0;
  std::set<std::uint64_t> versions;
  for (std::string l; std::getline(replies, l); ++k) {
    const auto j = nlohmann::json::parse(l);
    ASSERT_TRUE(j.contains("action_index")) << l;
    const std::string first = a.agents[0].name, output = a.agents[0].outputs[0];
    const bool is_b = j["actions"][output].get<double>() > 500.0;
    from_b += is_b;
    versions.insert(j["version"].get<std::uint64_t>());
    EXPECT_EQ(j["action_index"][first].get<std::int32_t>(), expected[is_b ? 1 : 0][k % lines.size()])
        << "reply " << k << " (" << (is_b ? "b" : "a") << "): " << l;
  }
  EXPECT_EQ(k, written);
  EXPECT_GT(from_b, 0u);
  EXPECT_LT(from_b, k);
  // Swapped while serving: natively about 200 versions in the 4 s, under qemu-user about 10.
  EXPECT_GE(versions.size(), 3u) << test::read_file(log);
  std::printf("serve swap storm: %zu named states, %d drops, %zu versions decided with\n", k, drops, versions.size());
}

}  // namespace
}  // namespace fsrl
