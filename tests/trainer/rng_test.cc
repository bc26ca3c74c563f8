// The trainer's random generator (fsrl/learning/rng.h): the same seed gives the same numbers, a
// saved state continues the sequence exactly, bad state text and bad seed text are refused, and
// the draws have the ranges and moments they promise.
#include "fsrl/learning/rng.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <vector>

namespace fsrl::trainer {
namespace {

using ::testing::HasSubstr;

TEST(RngTest, TheSequenceIsTheStandardsMt19937_64) {
  // The C++ standard fixes the 10000th output of a default-seeded mt19937_64.
  Rng rng(5489u);
  std::uint64_t x = 0;
  for (int i = 0; i < 10000; ++i) x = rng.bits();
  EXPECT_EQ(x, 9981545732273789042ULL);
}

TEST(RngTest, ASavedStateContinuesTheSequenceExactly) {
  Rng a(42);
  for (int i = 0; i < 1000; ++i) a.normal();
  const std::string state = a.save();
  std::vector<double> expected;
  for (int i = 0; i < 100; ++i) expected.push_back(a.uniform());
  Rng b(7);
  b.restore(state);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(b.uniform(), expected[static_cast<std::size_t>(i)]) << i;
}

TEST(RngTest, BadStateTextIsRefusedAndChangesNothing) {
  Rng a(1), untouched(1);
  for (const std::string& bad : std::vector<std::string>{"", "not a state", "1 2 3", std::string(100000, '9')}) {
    try {
      a.restore(bad);
      ADD_FAILURE() << "accepted '" << bad.substr(0, 20) << "'";
    } catch (const Error& e) {
      EXPECT_THAT(e.what(), HasSubstr("random generator state is not valid"));
    }
  }
  EXPECT_EQ(a.bits(), untouched.bits());
}

TEST(RngTest, DrawsStayInTheirRanges) {
  Rng rng(3);
  std::set<std::uint64_t> seen;
  double lo = 1, hi = 0, sum = 0, sq = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double u = rng.uniform();
    lo = std::min(lo, u);
    hi = std::max(hi, u);
    const std::uint64_t k = rng.below(7);
    ASSERT_LT(k, 7u);
    seen.insert(k);
    const double z = rng.normal();
    ASSERT_TRUE(std::isfinite(z));
    sum += z;
    sq += z * z;
  }
  EXPECT_GE(lo, 0.0);
  EXPECT_LT(hi, 1.0);
  EXPECT_EQ(seen.size(), 7u);
  EXPECT_EQ(rng.below(1), 0u);
  const double mean = sum / n, var = sq / n - mean * mean;
  EXPECT_NEAR(mean, 0.0, 0.01);  // 4.5 standard errors at n = 200,000; the seed fixes the draw
  EXPECT_NEAR(var, 1.0, 0.015);
  const double v = rng.uniform(-2, -1);
  EXPECT_GE(v, -2);
  EXPECT_LT(v, -1);
}

TEST(RngTest, DerivedSeedsAreDistinctAndFixed) {
  std::set<std::uint64_t> seeds;
  for (std::uint64_t i = 0; i < 1000; ++i) seeds.insert(derive_seed(1, i));
  EXPECT_EQ(seeds.size(), 1000u);
  EXPECT_NE(derive_seed(1, 0), derive_seed(2, 0));
  EXPECT_EQ(derive_seed(1, 0), derive_seed(1, 0));
}

TEST(RngTest, SeedTextIsDecimalAndFitsIn64Bits) {
  EXPECT_EQ(seed_from_text("0", "f"), 0u);
  EXPECT_EQ(seed_from_text("18446744073709551615", "f"), UINT64_MAX);
  for (const char* bad : {"", "-1", "+1", " 1", "1 ", "0x10", "1e3", "18446744073709551616",
                          "000000000000000000001", "12abc"}) {
    try {
      seed_from_text(bad, "run.h5: seed");
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const Error& e) {
      EXPECT_STREQ(e.what(), "run.h5: seed: a seed must be a decimal number below 2^64");
    }
  }
}

}  // namespace
}  // namespace fsrl::trainer
