// Deploy by content, under a race: files are swapped in and out of a watched folder as fast as
// the file system allows while validations run: good models, crafted models, good and hostile
// plugins renamed over each other under the same names. The server never dies, and every
// decision it prints is one that a validated (model, plugin) pair gives (issue 11, class 1).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>

#include "fsrl/model_file.h"
#include "test_util.h"

namespace fsrl {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

TEST(DeployRaceTest, OnlyValidatedBytesAreEverServed) {
  test::DeploySetup setup;
  const test::TempDir& dir = setup.dir;
  const fs::path &models = setup.models, &plugins = setup.plugins;
  const Model &a = setup.a, &b = setup.b;
  const std::vector<double> state = {400, 10, -20, 1};
  const std::string answer_a = test::expected_action_index(a, state);
  const std::string answer_b = test::expected_action_index(b, state);
  ASSERT_NE(answer_a, answer_b);  // otherwise the test could not tell them apart
  // Crafted models: truncated (libhdf5 fails or crashes on them), not HDF5, a NaN weight.
  const auto size = fs::file_size(dir.file("a.h5"));
  std::vector<std::string> sources = {dir.file("a.h5"), dir.file("b.h5")};
  for (int i = 0; i < 3; ++i) {
    const std::string bad = dir.file("bad" + std::to_string(i) + ".h5");
    fs::copy_file(dir.file("a.h5"), bad);
    fs::resize_file(bad, size * static_cast<std::uintmax_t>(i + 1) / 4);
    sources.push_back(bad);
  }
  std::ofstream(dir.file("text.h5")) << "rho,gamma,phi,phaseType\n";
  sources.push_back(dir.file("text.h5"));
  Model nan = a;
  nan.agents[0].weights[5] = 0;  // made valid to write, then broken on disk below
  write_model_file(dir.file("nan.h5"), nan);
  test::edit_h5(dir.file("nan.h5"), [](hid_t file) {
    const hid_t set = H5Dopen2(file, "/agents/0/weights", H5P_DEFAULT);
    const hid_t space = H5Dget_space(set);
    const hsize_t at[2] = {0, 5};
    H5Sselect_elements(space, H5S_SELECT_SET, 1, at);
    const hsize_t one = 1;
    const hid_t mem = H5Screate_simple(1, &one, nullptr);
    const float value = std::nanf("");
    H5Dwrite(set, H5T_NATIVE_FLOAT, mem, space, H5P_DEFAULT, &value);
    H5Sclose(mem);
    H5Sclose(space);
    H5Dclose(set);
  });
  sources.push_back(dir.file("nan.h5"));
  const std::vector<std::string> plugin_sources = {
      std::string(FSRL_BUILD_PLUGIN_DIR) + "/libfsrl_basis_cosine.so", test::test_plugin_path("crash"),
      test::test_plugin_path("exit0_ctor"), test::test_plugin_path("hang")};

  const std::string out = dir.file("out.txt"), log = dir.file("log.txt");
  test::ChildProcess serve({FSRL_CLI, "serve", "--model", dir.file("a.h5"), "--watch-models", models.string(),
                            "--watch-plugins", plugins.string(), "--check-timeout-ms", "2000"},
                           out, log);
  test::wait_for_file(log, [](const std::string& c) { return c.find("serving") != std::string::npos; }, 20000);

  // Swap for a while: each round puts a file in place under one of two names by rename (a
  // validation may be running on what was there), and decides once.
  std::mt19937 rng(11);
  int rounds = 0;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(12);
  while (std::chrono::steady_clock::now() < until) {
    const bool plugin = rng() % 4 == 0;
    const auto& from = plugin ? plugin_sources[rng() % plugin_sources.size()] : sources[rng() % sources.size()];
    const fs::path folder = plugin ? plugins : models;
    const std::string name = plugin ? "libfsrl_basis_cosine.so" : (rng() % 2 ? "m.h5" : "n.h5");
    const fs::path part = folder / (".part" + std::to_string(rounds));
    fs::copy_file(from, part);
    fs::rename(part, folder / name);
    if (rounds % 20 == 0) serve.write_line("[400,10,-20,1]");
    ++rounds;
  }
  // After the storm, deploying still works: the good plugin, then model b, put in place.
  auto put = [&](const std::string& from, const fs::path& folder, const std::string& name) {
    fs::copy_file(from, folder / ".final");
    fs::rename(folder / ".final", folder / name);
  };
  put(plugin_sources[0], plugins, "libfsrl_basis_cosine.so");
  put(dir.file("b.h5"), models, "final.h5");
  const std::string logged = test::wait_for_file(log, [](const std::string& c) {
    return c.find("deployed model") != std::string::npos && c.find("final.h5 (kernel") != std::string::npos;
  }, 60000);
  EXPECT_THAT(logged, HasSubstr("final.h5 (kernel 'cosine'"));
  serve.write_line("[400,10,-20,1]");
  serve.write_line(":status");
  serve.close_stdin();
  EXPECT_EQ(serve.wait(), 0) << test::read_file(log);
  EXPECT_EQ(serve.signal(), 0);
  std::printf("deploy race: %d swap rounds in 12 s\n", rounds);

  std::istringstream lines(test::read_file(out));
  int decisions = 0, status_lines = 0;
  for (std::string l; std::getline(lines, l);) {
    if (l.find("\"status\"") != std::string::npos) {
      ++status_lines;
      EXPECT_THAT(l, HasSubstr("\"refused\""));
      std::printf("deploy race: final %s\n", l.c_str());
      continue;
    }
    ++decisions;
    EXPECT_TRUE(l.find(answer_a) != std::string::npos || l.find(answer_b) != std::string::npos)
        << "a decision no validated pair gives: " << l;
  }
  EXPECT_EQ(status_lines, 1);
  EXPECT_EQ(decisions, (rounds + 19) / 20 + 1);
  const std::string output = test::read_file(out);
  const auto last = output.rfind("{\"action_index\"");
  ASSERT_NE(last, std::string::npos);
  EXPECT_THAT(output.substr(last), HasSubstr(answer_b));  // the final model decides
  EXPECT_THAT(test::read_file(log), HasSubstr("refused"));
  EXPECT_GT(rounds, 1000);
}

}  // namespace
}  // namespace fsrl
