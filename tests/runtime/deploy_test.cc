// Untrusted files: checked in a child process first. A plugin that crashes, hangs or aborts in
// its self-test is a clean rejection; a plugin file replaced on disk is loaded anew.
#include "fsrl/untrusted_load.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <thread>
#include <unistd.h>

#include "fsrl/error.h"
#include "fsrl/model_file.h"
#include "test_util.h"

namespace fsrl {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

std::string plugin_file(const std::string& kernel) {
  return std::string(FSRL_BUILD_PLUGIN_DIR) + "/" + BasisPlugin::file_name(kernel);
}

TEST(IsolatedCheckTest, AcceptsValidFiles) {
  test::TempDir dir;
  write_model_file(dir.file("m.h5"), test::valid_model("cosine"));
  EXPECT_TRUE(check_isolated(dir.file("m.h5"), "", false).ok);
  EXPECT_TRUE(check_isolated("", plugin_file("cosine"), false).ok);
  const CheckResult both = check_isolated(dir.file("m.h5"), plugin_file("cosine"), false);
  EXPECT_TRUE(both.ok) << both.message;
}

TEST(IsolatedCheckTest, ReportsTheValidatorsMessage) {
  test::TempDir dir;
  std::ofstream(dir.file("bad.h5")) << "not hdf5 at all";
  const CheckResult r = check_isolated(dir.file("bad.h5"), "", false);
  EXPECT_FALSE(r.ok);
  EXPECT_THAT(r.message, HasSubstr("bad.h5: not a model file: no HDF5 signature"));
  write_model_file(dir.file("m.h5"), test::valid_model("cosine"));
  const CheckResult mismatch = check_isolated(dir.file("m.h5"), plugin_file("triangular"), false);
  EXPECT_FALSE(mismatch.ok);
  EXPECT_THAT(mismatch.message, HasSubstr("explicit kernel override"));
  EXPECT_TRUE(check_isolated(dir.file("m.h5"), plugin_file("triangular"), true).ok);
}

TEST(IsolatedCheckTest, APluginThatCrashesInItsSelfTestIsRejected) {
  const CheckResult r = check_isolated("", test::test_plugin_path("crash"), false);
  EXPECT_FALSE(r.ok);
  EXPECT_THAT(r.message, HasSubstr("libbad_crash.so"));
  EXPECT_THAT(r.message, HasSubstr("validator crashed with signal 11"));
}

TEST(IsolatedCheckTest, APluginThatAbortsIsRejected) {
  const CheckResult r = check_isolated("", test::test_plugin_path("abort"), false);
  EXPECT_FALSE(r.ok);
  EXPECT_THAT(r.message, HasSubstr("validator crashed with signal 6"));
}

TEST(IsolatedCheckTest, APluginThatHangsIsKilledAtTheTimeLimit) {
  IsolationLimits limits;
  limits.timeout = std::chrono::milliseconds(500);
  const auto start = std::chrono::steady_clock::now();
  const CheckResult r = check_isolated("", test::test_plugin_path("hang"), false, limits);
  const auto took = std::chrono::steady_clock::now() - start;
  EXPECT_FALSE(r.ok);
  EXPECT_THAT(r.message, HasSubstr("validator timed out after 500 ms (killed)"));
  EXPECT_LT(took, std::chrono::seconds(5));
}

// Only an explicit verdict passes: "success" as an exit status is a refusal.
TEST(IsolatedCheckTest, ExitZeroWithoutAVerdictIsRefused) {
  for (const char* variant : {"exit0_ctor", "exit0_evaluate"}) {
    const CheckResult r = check_isolated("", test::test_plugin_path(variant), false);
    EXPECT_FALSE(r.ok) << variant;
    EXPECT_THAT(r.message, HasSubstr("validator exited with code 0 without a verdict")) << variant;
  }
}

// A plugin that forks: its grandchild dies with the validator's process group, and the check
// does not wait for it.
TEST(IsolatedCheckTest, AForkedGrandchildIsKilledWithTheValidator) {
  test::TempDir dir;
  setenv("FSRL_TEST_PID_FILE", dir.file("pid").c_str(), 1);
  const auto start = std::chrono::steady_clock::now();
  const CheckResult r = check_isolated("", test::test_plugin_path("fork_ctor"), false);
  unsetenv("FSRL_TEST_PID_FILE");
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
  EXPECT_TRUE(r.ok) << r.message;  // the kernel itself is fine
  const int pid = std::stoi(test::read_file(dir.file("pid")));
  bool gone = false;
  for (int i = 0; i < 200 && !gone; ++i) {  // dead, or a zombie waiting for its reaper
    const std::string stat = test::read_file("/proc/" + std::to_string(pid) + "/stat");
    gone = stat.empty() || stat.find(") Z") != std::string::npos;
    if (!gone) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_TRUE(gone) << "grandchild " << pid << " outlived the validator";
}

// What the child prints is data: never the message, never a log line.
TEST(IsolatedCheckTest, WhatAPluginPrintsIsNeverTheMessage) {
  test::TempDir dir;
  write_model_file(dir.file("m.h5"), test::valid_model("cosine"));
  const CheckResult r = check_isolated(dir.file("m.h5"), test::test_plugin_path("print_invalid"), false);
  EXPECT_FALSE(r.ok);
  EXPECT_THAT(r.message, HasSubstr("explicit kernel override"));
  EXPECT_THAT(r.message, Not(HasSubstr("forged")));
  EXPECT_THAT(r.message, Not(HasSubstr("\xff")));
  EXPECT_TRUE(check_isolated("", test::test_plugin_path("print_invalid"), false).ok);
}

// The limit of testing native code: a kernel that crashes only on a band narrower than the
// self-test's sampling (1/64 of a spacing) passes. SECURITY.md says so; signatures are the
// answer for robots.
TEST(IsolatedCheckTest, ANarrowBandCrashPassesTheSelfTestAsDocumented) {
  EXPECT_TRUE(check_isolated("", test::test_plugin_path("narrow_crash"), false).ok);
}

TEST(IsolatedCheckTest, AMissingValidatorIsAnErrorNotACrash) {
  setenv("FSRL_VALIDATOR", "/nonexistent/fsrl-validate", 1);
  const CheckResult r = check_isolated("", plugin_file("cosine"), false);
  unsetenv("FSRL_VALIDATOR");
  EXPECT_FALSE(r.ok);
  EXPECT_THAT(r.message, HasSubstr("is not executable"));
}

TEST(DeployTest, LoadUntrustedBindsModelAndPlugin) {
  test::TempDir dir;
  write_model_file(dir.file("m.h5"), test::valid_model("epanechnikov"));
  const auto installed = load_untrusted(dir.file("m.h5"), "");
  EXPECT_EQ(installed->plugin().name(), "epanechnikov");
  const auto given = load_untrusted(dir.file("m.h5"), plugin_file("epanechnikov"));
  EXPECT_EQ(given->plugin().path(), plugin_file("epanechnikov"));
  EXPECT_THAT([&] { load_untrusted(dir.file("m.h5"), test::test_plugin_path("crash")); },
              testing::ThrowsMessage<Error>(HasSubstr("validator crashed")));
  std::ofstream(dir.file("t.h5")) << "HDF";
  EXPECT_THAT([&] { load_untrusted(dir.file("t.h5"), ""); },
              testing::ThrowsMessage<Error>(HasSubstr("t.h5: not a model file")));
}

TEST(DeployTest, APluginReplacedOnDiskIsLoadedAnew) {
  test::TempDir dir;
  const std::string path = dir.file("libfsrl_basis_dropped.so");
  std::filesystem::copy_file(plugin_file("epanechnikov"), path);
  const auto first = BasisPlugin::load(path);
  EXPECT_EQ(first->name(), "epanechnikov");
  // Replace the file while the first library is still loaded (atomically, as a deployment would).
  std::filesystem::copy_file(plugin_file("cosine"), dir.file("new.so"));
  std::filesystem::rename(dir.file("new.so"), path);
  // The problem: plain dlopen of the same path hands back the code it already has.
  EXPECT_EQ(BasisPlugin::load(path)->name(), "epanechnikov");
  const auto second = BasisPlugin::load_fresh(path);
  EXPECT_EQ(second->name(), "cosine");
  EXPECT_EQ(second->path(), path);
  EXPECT_EQ(first->name(), "epanechnikov");  // the first still runs its own code
  // No private copies are left behind, in a folder only this user can enter, with a name
  // nobody could plant beforehand.
  const std::string copies = StagedFile::private_folder();
  EXPECT_TRUE(std::filesystem::is_empty(copies));
  struct stat st {};
  ASSERT_EQ(lstat(copies.c_str(), &st), 0);
  EXPECT_TRUE(S_ISDIR(st.st_mode));
  EXPECT_EQ(st.st_mode & 0777, 0700u);
  EXPECT_EQ(copies.find(std::to_string(getpid())), std::string::npos);
}

TEST(DeployTest, APluginIsCopiedFromARegularFileOnly) {
  test::TempDir dir;
  std::filesystem::create_symlink(test::build_plugin("cosine")->path(), dir.file("libfsrl_basis_cosine.so"));
  try {
    BasisPlugin::load_fresh(dir.file("libfsrl_basis_cosine.so"));
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("is a symbolic link (deploy the file itself)"));
  }
  ASSERT_EQ(mkfifo(dir.file("fifo.so").c_str(), 0600), 0);
  try {
    BasisPlugin::load_fresh(dir.file("fifo.so"));  // must not block
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("fifo.so': not a regular file"));
  }
}

}  // namespace
}  // namespace fsrl
