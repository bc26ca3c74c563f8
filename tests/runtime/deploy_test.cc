// Untrusted files: checked in a child process first. A plugin that crashes, hangs or aborts in
// its self-test is a clean rejection; a plugin file replaced on disk is loaded anew.
#include "fsrl/deploy.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "fsrl/error.h"
#include "fsrl/model_file.h"
#include "test_util.h"

namespace fsrl {
namespace {

using ::testing::HasSubstr;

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
  EXPECT_EQ(installed->features().plugin().name(), "epanechnikov");
  const auto given = load_untrusted(dir.file("m.h5"), plugin_file("epanechnikov"));
  EXPECT_EQ(given->features().plugin().path(), plugin_file("epanechnikov"));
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
  const std::string copies = BasisPlugin::private_copy_folder();
  EXPECT_TRUE(std::filesystem::is_empty(copies));
  struct stat st {};
  ASSERT_EQ(lstat(copies.c_str(), &st), 0);
  EXPECT_TRUE(S_ISDIR(st.st_mode));
  EXPECT_EQ(st.st_mode & 0777, 0700u);
  EXPECT_EQ(copies.find("fsrl-plugins-" + std::to_string(getpid())), std::string::npos);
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
