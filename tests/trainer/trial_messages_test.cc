// What MPI ranks say to each other (trainer/mpi/trial_messages.h): every message comes back as
// it went, and bytes that are not exactly one message are refused with a reason.
#include "trial_messages.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "fsrl/error.h"

namespace fsrl::trainer::mpi {
namespace {

using ::testing::HasSubstr;

Job sample_job() {
  Job j;
  j.run = 3;
  j.trial = 41;
  j.options.scenario = "/shared/scripts/inwalk_kick.lua";
  j.options.seed = 0xFFFF'FFFF'FFFF'FFF0ull;  // all 64 bits
  j.options.episodes = 1500;
  j.options.kernel = "gaussian3sigma";
  j.options.checkpoint = "/shared/out/checkpoints/trial-42.ckpt.h5";
  j.options.checkpoint_every = 25;
  j.options.models_every = 250;
  j.options.models_prefix = "/shared/out/intermediate/trial-42";
  j.options.progress_csv = "/shared/out/trial-42.progress.csv";
  j.options.overrides = {"learning.alpha=0.2", "", "basis.kernel=cosine"};
  j.options.resume = true;
  j.options.limits.memory_bytes = std::size_t{3} << 30;
  j.options.limits.instructions = 123'456'789;
  j.options.limits.seconds = 0.75;
  return j;
}

TEST(TrialMessagesTest, EveryKindComesBackAsItWent) {
  const Job j = decode_job(encode(sample_job()));
  const Job e = sample_job();
  EXPECT_EQ(j.run, e.run);
  EXPECT_EQ(j.trial, e.trial);
  EXPECT_EQ(j.options.scenario, e.options.scenario);
  EXPECT_EQ(j.options.seed, e.options.seed);
  EXPECT_EQ(j.options.episodes, e.options.episodes);
  EXPECT_EQ(j.options.kernel, e.options.kernel);
  EXPECT_EQ(j.options.checkpoint, e.options.checkpoint);
  EXPECT_EQ(j.options.checkpoint_every, e.options.checkpoint_every);
  EXPECT_EQ(j.options.models_every, e.options.models_every);
  EXPECT_EQ(j.options.models_prefix, e.options.models_prefix);
  EXPECT_EQ(j.options.progress_csv, e.options.progress_csv);
  EXPECT_EQ(j.options.overrides, e.options.overrides);
  EXPECT_TRUE(j.options.resume);
  EXPECT_EQ(j.options.limits.memory_bytes, e.options.limits.memory_bytes);
  EXPECT_EQ(j.options.limits.instructions, e.options.limits.instructions);
  EXPECT_EQ(j.options.limits.seconds, e.options.limits.seconds);
  EXPECT_EQ(j.options.stop, nullptr);  // the receiver supplies flags and callbacks
  EXPECT_FALSE(j.options.on_episode);

  ProgressRows p;
  p.run = 9;
  p.trial = 2;
  p.first_episode = 700;
  p.columns = 3;
  p.rows = {-1.5, 12, 0.25, NAN, 1e300, -0.0};
  const ProgressRows q = decode_progress(encode(p));
  EXPECT_EQ(q.first_episode, 700);
  EXPECT_EQ(q.columns, 3);
  ASSERT_EQ(q.rows.size(), 6u);
  EXPECT_TRUE(std::isnan(q.rows[3]));
  EXPECT_EQ(q.rows[4], 1e300);
  EXPECT_TRUE(std::signbit(q.rows[5]));  // bit for bit

  Done d;
  d.run = 9;
  d.trial = 5;
  d.outcome = Outcome::kScriptError;
  d.message = "bad.lua:12: late failure\nstack traceback: ...";
  d.seconds_total = 3.5;
  d.decisions = 987'654;
  const Done c = decode_done(encode(d));
  EXPECT_EQ(c.outcome, Outcome::kScriptError);
  EXPECT_EQ(c.message, d.message);
  EXPECT_EQ(c.seconds_total, 3.5);
  EXPECT_EQ(c.decisions, 987'654);

  Request r;
  r.threads = 16;
  EXPECT_EQ(decode_request(encode(r)).threads, 16);
  for (Kind k : {Kind::kStop, Kind::kShutdown, Kind::kBye}) EXPECT_EQ(kind_of(encode(k)), k);
}

void expect_refused(const Bytes& bytes, Job (*decode)(std::span<const char>), const std::string& why) {
  try {
    decode(bytes);
    ADD_FAILURE() << "accepted: " << why;
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("malformed message between ranks (" + why)) << e.what();
  }
}

TEST(TrialMessagesTest, BytesThatAreNotOneMessageAreRefused) {
  const Bytes good = encode(sample_job());
  expect_refused({}, decode_job, "empty");
  for (std::size_t n = 1; n < good.size(); ++n) {  // every truncation
    expect_refused(Bytes(good.begin(), good.begin() + static_cast<std::ptrdiff_t>(n)), decode_job,
                   "a truncated message");
  }
  Bytes longer = good;
  longer.push_back(0);
  expect_refused(longer, decode_job, "trailing bytes");
  expect_refused(encode(Kind::kBye), decode_job, "a message of another kind");
  Bytes unknown = good;
  unknown[0] = 42;
  expect_refused(unknown, decode_job, "kind 42");
  // A string length of 2^63 after the run and trial: refused before anything is allocated.
  Bytes bomb = good;
  const std::size_t length_at = 1 + 8 + 4;
  for (std::size_t i = 0; i < 8; ++i) bomb[length_at + i] = i == 7 ? '\x80' : 0;
  expect_refused(bomb, decode_job, "a length of 9223372036854775808");

  ProgressRows p;
  p.columns = 4;
  p.rows = {1, 2, 3};  // not a whole row
  EXPECT_THROW(decode_progress(encode(p)), Error);
  p.columns = 0;
  p.rows = {};
  EXPECT_THROW(decode_progress(encode(p)), Error);
  Bytes done = encode(Done{});
  done[1 + 8 + 4] = 9;  // an outcome that does not exist
  EXPECT_THROW(decode_done(done), Error);
}

}  // namespace
}  // namespace fsrl::trainer::mpi
