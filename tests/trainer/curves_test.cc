// Learning curves (fsrl/run/curves.h): the statistics the tables print, computed by hand;
// the file round-trips; a broken or hostile file is refused naming the file and the rule.
#include "fsrl/run/curves.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>

#include "fsrl/error.h"
#include "test_util.h"

namespace fsrl::trainer {
namespace {

using ::testing::HasSubstr;

// Two trials of three episodes; columns "return" and "goal".
Curves sample() {
  Curves c;
  c.scenario = "scripts/x.lua";
  c.kernel = "cosine";
  c.label = "x";
  c.summary = "K = 500, psi0 = 100 mm";
  c.columns = {"return", "goal"};
  c.seeds = {1, UINT64_MAX};
  c.trials = {{{1, 0}, {2, 1}, {3, 1}}, {{5, 0}, {6, 0}, {7, 1}}};
  c.random_policy = {-1500, NAN};
  c.random_policy_episodes = 100;
  return c;
}

TEST(CurvesTest, StatisticsAreTheDocumentedOnes) {
  const Curves c = sample();
  EXPECT_EQ(c.column("goal"), 1);
  EXPECT_EQ(c.column("missing"), -1);
  EXPECT_EQ(c.episodes(), 3u);
  EXPECT_DOUBLE_EQ(c.trial_mean(0, 0, 1, 3), 2.5);
  EXPECT_DOUBLE_EQ(c.trial_mean(1, 0, 1, 3), 6.5);
  EXPECT_DOUBLE_EQ(c.mean(0, 1, 3), 4.5);
  // Per-trial means 2.5 and 6.5: sample standard deviation 2 sqrt(2), over sqrt(2) trials.
  EXPECT_DOUBLE_EQ(c.standard_error(0, 1, 3), 2.0);
  Curves one = c;
  one.trials.resize(1);
  EXPECT_EQ(one.standard_error(0, 0, 3), 0);  // undefined for one trial: reported as 0
}

TEST(CurvesTest, TheFileRoundTrips) {
  test::TempDir dir;
  write_curves(dir.file("curves.h5"), sample());
  const Curves b = read_curves(dir.file("curves.h5"));
  EXPECT_EQ(b.scenario, "scripts/x.lua");
  EXPECT_EQ(b.kernel, "cosine");
  EXPECT_EQ(b.label, "x");
  EXPECT_EQ(b.columns, sample().columns);
  EXPECT_EQ(b.seeds, sample().seeds);
  EXPECT_EQ(b.trials, sample().trials);
  EXPECT_EQ(b.summary, "K = 500, psi0 = 100 mm");
  ASSERT_EQ(b.random_policy.size(), 2u);
  EXPECT_EQ(b.random_policy[0], -1500);
  EXPECT_TRUE(std::isnan(b.random_policy[1]));  // no level for this column
  EXPECT_EQ(b.random_policy_episodes, 100);
  // Without a random level: none is written or read.
  Curves plain = sample();
  plain.random_policy.clear();
  write_curves(dir.file("plain.h5"), plain);
  EXPECT_TRUE(read_curves(dir.file("plain.h5")).random_policy.empty());
  // A level that does not fit the columns is not written (and the old file stays).
  Curves bad = sample();
  bad.random_policy = {1};
  EXPECT_THAT([&] { write_curves(dir.file("curves.h5"), bad); },
              testing::ThrowsMessage<Error>(HasSubstr("the random policy's level has 1 values for 2 columns")));
  EXPECT_EQ(read_curves(dir.file("curves.h5")).random_policy_episodes, 100);
}

// Version 1 files (before the summary and the random level) are still read.
TEST(CurvesTest, VersionOneFilesAreRead) {
  test::TempDir dir;
  const std::string path = dir.file("v1.h5");
  Curves c = sample();
  c.random_policy.clear();
  write_curves(path, c);
  test::edit_h5(path, [](hid_t f) {
    test::set_int_attr(f, "schema_version", 1);
    H5Adelete(f, "summary");
  });
  const Curves b = read_curves(path);
  EXPECT_EQ(b.trials, c.trials);
  EXPECT_EQ(b.summary, "");
  EXPECT_TRUE(b.random_policy.empty());
}

struct Broken {
  const char* name;
  std::function<void(hid_t file)> edit;  // on a valid file; null: the file is replaced by text
  const char* message;
};

class CurvesRefusalTest : public testing::TestWithParam<Broken> {};

TEST_P(CurvesRefusalTest, NamesTheFileAndTheRule) {
  test::TempDir dir;
  const std::string path = dir.file("curves.h5");
  write_curves(path, sample());
  if (GetParam().edit) {
    test::edit_h5(path, GetParam().edit);
  } else {
    std::ofstream(path, std::ios::trunc) << "return,goal\n";
  }
  try {
    read_curves(path);
    ADD_FAILURE() << "accepted";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr(path));
    EXPECT_THAT(e.what(), HasSubstr(GetParam().message));
  }
}

INSTANTIATE_TEST_SUITE_P(
    Files, CurvesRefusalTest,
    testing::Values(
        Broken{"text", nullptr, "cannot open the curves as HDF5"},
        Broken{"other_schema", [](hid_t f) { test::set_string_attr(f, "schema", "fsrl.checkpoint"); },
               "not an fsrl curves file"},
        Broken{"future_version", [](hid_t f) { test::set_int_attr(f, "schema_version", 9); },
               "curves version not supported"},
        Broken{"seed_not_a_number", [](hid_t f) {
                 H5Ldelete(f, "seeds", H5P_DEFAULT);
                 const hsize_t n = 2;
                 const hid_t type = H5Tcopy(H5T_C_S1);
                 H5Tset_size(type, 3);
                 const hid_t space = H5Screate_simple(1, &n, nullptr);
                 const hid_t set = H5Dcreate2(f, "seeds", type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
                 H5Dwrite(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, "1\0\0-2\0");
                 H5Dclose(set);
                 H5Sclose(space);
                 H5Tclose(type);
               }, "/seeds: a seed must be a decimal number below 2^64"},
        Broken{"more_trials_than_seeds",
               [](hid_t f) {
                 test::replace_f64(f, "return", std::vector<double>(9, 1.0), {3, 3});
                 test::replace_f64(f, "goal", std::vector<double>(9, 1.0), {3, 3});
               },
               "/return: 3 trials but 2 seeds"},
        Broken{"columns_of_other_shapes",
               [](hid_t f) { test::replace_f64(f, "goal", std::vector<double>(4, 1.0), {2, 2}); },
               "/goal: shape differs from the other columns"},
        Broken{"column_missing", [](hid_t f) { H5Ldelete(f, "goal", H5P_DEFAULT); }, "goal"},
        Broken{"random_level_of_other_length",
               [](hid_t f) { test::replace_f64(f, "random_policy", std::vector<double>(3, 1.0), {3}); },
               "/random_policy: 3 values for 2 columns"},
        Broken{"random_level_without_episodes",
               [](hid_t f) { test::set_int_attr(f, "random_policy_episodes", 0); },
               "random_policy_episodes must be at least 1"},
        Broken{"summary_missing", [](hid_t f) { H5Adelete(f, "summary"); }, "summary"}),
    [](const testing::TestParamInfo<Broken>& p) { return std::string(p.param.name); });

}  // namespace
}  // namespace fsrl::trainer
