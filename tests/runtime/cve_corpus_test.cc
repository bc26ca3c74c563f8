// The HDF Group's public CVE corpus (tests/data/cve_hdf5, from HDFGroup/cve_hdf5): files that
// crash, hang or corrupt libhdf5. Five of them crash an in-process read with Debian 12's
// libhdf5 (tests/data/cve_hdf5/README.md); through every default load entry point (the CLI's
// check, Policy::load, fsrl_policy_load) each one is an error naming the file, and this process
// lives. Built and run under AddressSanitizer and UBSan as well.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "fsrl/error.h"
#include "fsrl/fsrl.h"
#include "fsrl/policy.h"
#include "test_util.h"

namespace fsrl {
namespace {

using ::testing::HasSubstr;

std::vector<std::string> corpus() {
  std::vector<std::string> files;
  for (const char* folder : {"cvefiles", "fuzzerfiles"}) {
    for (const auto& e : std::filesystem::directory_iterator(std::string(FSRL_CVE_CORPUS_DIR) + "/" + folder)) {
      if (e.is_regular_file() && e.path().extension() != ".md") files.push_back(e.path().string());
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

TEST(CveCorpusTest, HoldsTheWholeCorpus) {
  EXPECT_GE(corpus().size(), 145u);
}

TEST(CveCorpusTest, PolicyLoadRefusesEveryFile) {
  for (const std::string& file : corpus()) {
    SCOPED_TRACE(file);
    try {
      Policy::load(file);
      ADD_FAILURE() << "accepted";
    } catch (const Error& e) {
      EXPECT_THAT(e.what(), HasSubstr(file));
      EXPECT_THAT(e.what(), testing::Not(HasSubstr("timed out")));
    }
  }
}

TEST(CveCorpusTest, TheCApiRefusesEveryFile) {
  for (const std::string& file : corpus()) {
    SCOPED_TRACE(file);
    char error[1024] = "unset";
    EXPECT_EQ(fsrl_policy_load(file.c_str(), nullptr, error, sizeof error), nullptr);
    EXPECT_THAT(error, HasSubstr(file));
  }
}

TEST(CveCorpusTest, TheCommandLineCheckRefusesEveryFileWithoutDying) {
  test::TempDir dir;
  for (const std::string& file : corpus()) {
    SCOPED_TRACE(file);
    test::ChildProcess check({FSRL_RUNTIME_CLI, "check", file}, dir.file("out.txt"), dir.file("err.txt"));
    EXPECT_EQ(check.wait(), 1);
    EXPECT_EQ(check.signal(), 0);
    const std::string err = test::read_file(dir.file("err.txt"));
    EXPECT_THAT(err, testing::StartsWith("invalid: "));
    EXPECT_THAT(err, HasSubstr(file));
  }
}

}  // namespace
}  // namespace fsrl
