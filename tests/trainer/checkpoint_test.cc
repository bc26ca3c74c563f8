// Training checkpoints (fsrl/run/checkpoint.h): every field round-trips bit for bit, and a
// file that is missing, not HDF5, another kind of file, another version or inconsistent inside
// is refused with an Error naming the file and what is wrong. (Resuming from one, and being
// killed while writing one, are trial_test.cc's.)
#include "fsrl/run/checkpoint.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>

#include "fsrl/error.h"
#include "fsrl/run/curves.h"
#include "test_util.h"

namespace fsrl::trainer {
namespace {

using ::testing::HasSubstr;

Checkpoint sample() {
  Checkpoint c;
  c.scenario_hash = "sha256:abc";
  c.plugin_hash = "sha256:def";
  c.kernel = "epanechnikov";
  c.seed = UINT64_MAX;  // all 64 bits survive
  c.episodes = 10;
  c.next_episode = 2;
  c.rng_start = "start state";
  c.rng_explore = "explore state";
  c.weights = {0.5f, -0.0f, 1e-30f, 3.25f};
  c.columns = {"return", "decisions"};
  c.curve = {-1.5, 20, NAN, 7};
  c.recent = {0.1, 0.2, 0.3};
  return c;
}

TEST(CheckpointTest, EveryFieldRoundTripsBitForBit) {
  test::TempDir dir;
  const Checkpoint a = sample();
  write_checkpoint(dir.file("c.h5"), a);
  const Checkpoint b = read_checkpoint(dir.file("c.h5"));
  EXPECT_EQ(b.scenario_hash, a.scenario_hash);
  EXPECT_EQ(b.plugin_hash, a.plugin_hash);
  EXPECT_EQ(b.kernel, a.kernel);
  EXPECT_EQ(b.seed, a.seed);
  EXPECT_EQ(b.episodes, a.episodes);
  EXPECT_EQ(b.next_episode, a.next_episode);
  EXPECT_EQ(b.rng_start, a.rng_start);
  EXPECT_EQ(b.rng_explore, a.rng_explore);
  ASSERT_EQ(b.weights.size(), a.weights.size());
  for (std::size_t i = 0; i < a.weights.size(); ++i) {
    EXPECT_EQ(std::signbit(b.weights[i]), std::signbit(a.weights[i]));
    EXPECT_EQ(b.weights[i], a.weights[i]);
  }
  EXPECT_EQ(b.columns, a.columns);
  ASSERT_EQ(b.curve.size(), 4u);
  EXPECT_TRUE(std::isnan(b.curve[2]));
  EXPECT_EQ(b.curve[3], 7);
  EXPECT_EQ(b.recent, a.recent);
}

struct Broken {
  const char* name;
  std::function<void(const std::string& path)> make;
  const char* message;
};

class CheckpointRefusalTest : public testing::TestWithParam<Broken> {};

TEST_P(CheckpointRefusalTest, NamesTheFileAndWhatIsWrong) {
  test::TempDir dir;
  const std::string path = dir.file("c.h5");
  GetParam().make(path);
  try {
    read_checkpoint(path);
    ADD_FAILURE() << "accepted";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr(path));
    EXPECT_THAT(e.what(), HasSubstr(GetParam().message));
  }
}

void edited(const std::string& path, const std::function<void(hid_t)>& edit) {
  write_checkpoint(path, sample());
  test::edit_h5(path, edit);
}

INSTANTIATE_TEST_SUITE_P(
    Files, CheckpointRefusalTest,
    testing::Values(
        Broken{"missing", [](const std::string&) {}, "no checkpoint"},
        Broken{"not_hdf5", [](const std::string& p) { std::ofstream(p) << "episode,return\n1,2\n"; },
               "cannot open the checkpoint as HDF5"},
        Broken{"curves_file",
               [](const std::string& p) {
                 Curves c;
                 c.columns = {"return"};
                 c.seeds = {1};
                 c.trials = {{{1.0}}};
                 write_curves(p, c);
               },
               "not an fsrl checkpoint"},
        Broken{"future_version", [](const std::string& p) {
                 edited(p, [](hid_t f) { test::set_int_attr(f, "schema_version", 2); });
               }, "checkpoint version not supported"},
        Broken{"seed_not_a_number", [](const std::string& p) {
                 edited(p, [](hid_t f) { test::set_string_attr(f, "seed", "12abc"); });
               }, "seed: a seed must be a decimal number below 2^64"},
        Broken{"seed_too_big", [](const std::string& p) {
                 edited(p, [](hid_t f) { test::set_string_attr(f, "seed", "18446744073709551616"); });
               }, "seed: a seed must be a decimal number below 2^64"},
        Broken{"curve_rows_not_the_counter", [](const std::string& p) {
                 edited(p, [](hid_t f) { test::set_int_attr(f, "next_episode", 3); });
               }, "/curve: shape does not match the columns and episode counter"},
        Broken{"curve_of_other_width", [](const std::string& p) {
                 edited(p, [](hid_t f) { test::replace_f64(f, "curve", {1, 2, 3, 4, 5, 6}, {2, 3}); });
               }, "/curve: shape does not match the columns and episode counter"},
        Broken{"weights_of_rank_two", [](const std::string& p) {
                 edited(p, [](hid_t f) { test::replace_f64(f, "weights", {1, 2, 3, 4}, {2, 2}); });
               }, "weights: must be an array of rank 1"},
        Broken{"kernel_missing", [](const std::string& p) {
                 edited(p, [](hid_t f) { H5Adelete(f, "kernel"); });
               }, "kernel"}),
    [](const testing::TestParamInfo<Broken>& p) { return std::string(p.param.name); });

TEST(CheckpointTest, AFailedWriteLeavesThePreviousCheckpoint) {
  test::TempDir dir;
  const std::string path = dir.file("c.h5");
  write_checkpoint(path, sample());
  Checkpoint bad = sample();
  bad.curve = {1, 2, 3};  // not whole rows of the two columns
  EXPECT_THAT([&] { write_checkpoint(path, bad); },
              testing::ThrowsMessage<Error>(HasSubstr("curve: cannot write 3 values as 2")));
  EXPECT_EQ(read_checkpoint(path).columns, sample().columns);
  std::size_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir.path())) {
    (void)entry;
    ++files;
  }
  EXPECT_EQ(files, 1u) << "a temporary file was left behind";
}

}  // namespace
}  // namespace fsrl::trainer
