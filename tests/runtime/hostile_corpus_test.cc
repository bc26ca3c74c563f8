// The hostile model corpus (tests/runtime/make_hostile_corpus.py): every file is refused with
// its expected message by the out-of-process check that `serve` uses, by the default load entry
// points (Policy::load, fsrl_policy_load), and the structured ones by the in-process reader too. Built and run under AddressSanitizer and UBSan as well.
//
// Invariants: no file crashes or hangs this process; every message names the file; a file that
// may pass (a bit flip in padding) is accepted by both paths or by neither.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>

#include "fsrl/error.h"
#include "fsrl/fsrl.h"
#include "fsrl/isolated_check.h"
#include "fsrl/model_file.h"
#include "fsrl/policy.h"

namespace fsrl {
namespace {

nlohmann::json manifest() {
  const char* path = std::getenv("FSRL_CORPUS_MANIFEST");
  if (path == nullptr) return nlohmann::json::array();
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

std::string plugin() {
  return std::string(FSRL_BUILD_PLUGIN_DIR) + "/" + BasisPlugin::file_name("epanechnikov");
}

TEST(HostileCorpusTest, HasAtLeastFiftyFiles) {
  ASSERT_NE(std::getenv("FSRL_CORPUS_MANIFEST"), nullptr)
      << "run through ctest (test hostile_model_corpus), which generates the corpus";
  EXPECT_GE(manifest().size(), 50u);
}

TEST(HostileCorpusTest, EveryFileIsRefusedWithItsMessage) {
  IsolationLimits limits;
  limits.timeout = std::chrono::milliseconds(20000);  // generous: sanitizer builds are slow
  int checked = 0;
  for (const auto& entry : manifest()) {
    const std::string file = entry["file"];
    const std::regex expect(entry["expect"].get<std::string>());
    SCOPED_TRACE(file);
    const CheckResult isolated = check_isolated(file, plugin(), false, limits);
    if (entry["may_pass"].get<bool>() && isolated.ok) {
      EXPECT_NO_THROW(Policy::create(read_model_file(file), BasisPlugin::load(plugin())));
      ++checked;
      continue;
    }
    EXPECT_FALSE(isolated.ok);
    EXPECT_THAT(isolated.message, testing::HasSubstr(file));
    EXPECT_TRUE(std::regex_search(isolated.message, expect)) << isolated.message;
    EXPECT_THAT(isolated.message, testing::Not(testing::HasSubstr("timed out")));
    // The default load entry points, C++ and C, refuse it with the same reason.
    try {
      Policy::load(file);
      ADD_FAILURE() << "Policy::load accepted " << file;
    } catch (const Error& e) {
      EXPECT_THAT(e.what(), testing::HasSubstr(file));
      EXPECT_TRUE(std::regex_search(e.what(), expect)) << e.what();
    }
    char error[1024];
    EXPECT_EQ(fsrl_policy_load(file.c_str(), nullptr, error, sizeof error), nullptr);
    EXPECT_TRUE(std::regex_search(error, expect)) << error;
    if (entry["structured"].get<bool>()) {
      try {
        Policy::create(read_model_file(file), BasisPlugin::load(plugin()));
        ADD_FAILURE() << "in-process load accepted " << file;
      } catch (const Error& e) {
        EXPECT_TRUE(std::regex_search(e.what(), expect)) << e.what();
      }
    }
    ++checked;
  }
  EXPECT_EQ(checked, static_cast<int>(manifest().size()));
}

}  // namespace
}  // namespace fsrl
