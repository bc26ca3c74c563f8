// The five kernels have the shapes of the paper's Figure 1 (sigma 0.5, width 3); every broken
// plugin is refused with a message naming the broken rule, and the host keeps running.
#include "fsrl/basis_plugin.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <vector>

#include "fsrl/basis_abi.h"
#include "fsrl/error.h"
#include "test_util.h"

namespace fsrl {
namespace {

using ::testing::HasSubstr;

const fsrl_basis_shape kPaper{0.5, 3.0};

double eval(const BasisPlugin& p, double x, fsrl_basis_shape shape = kPaper) {
  double out = -1;
  EXPECT_EQ(p.evaluate(shape, &x, &out, 1), 0);
  return out;
}

TEST(BasisPluginTest, GaussianHasFullSupport) {
  const auto p = test::build_plugin("gaussian");
  EXPECT_EQ(p->name(), "gaussian");
  EXPECT_TRUE(std::isinf(p->support_radius(kPaper)));
  EXPECT_DOUBLE_EQ(eval(*p, 0.0), 1.0);
  EXPECT_NEAR(eval(*p, 0.5), std::exp(-0.5), 1e-15);  // one sigma
  EXPECT_GT(eval(*p, 4.0), 0.0);                       // never exactly zero
}

TEST(BasisPluginTest, TruncatedGaussianStopsAtThreeSigma) {
  const auto p = test::build_plugin("gaussian3sigma");
  EXPECT_DOUBLE_EQ(p->support_radius(kPaper), 1.5);
  EXPECT_NEAR(eval(*p, 1.0), std::exp(-2.0), 1e-15);
  EXPECT_GT(eval(*p, 1.49), 0.0);
  EXPECT_EQ(eval(*p, 1.5), 0.0);
  EXPECT_EQ(eval(*p, -2.0), 0.0);
}

TEST(BasisPluginTest, FiniteKernelsMatchTheirFormulas) {
  const double r = 1.5;
  for (double x : {0.0, 0.3, -0.75, 1.2, 1.49}) {
    const double u = std::abs(x) / r;
    EXPECT_NEAR(eval(*test::build_plugin("epanechnikov"), x), 1 - u * u, 1e-15) << x;
    EXPECT_NEAR(eval(*test::build_plugin("cosine"), x), std::cos(M_PI / 2 * u), 1e-15) << x;
    EXPECT_NEAR(eval(*test::build_plugin("triangular"), x), 1 - u, 1e-15) << x;
  }
  for (const char* k : {"epanechnikov", "cosine", "triangular"}) {
    const auto p = test::build_plugin(k);
    EXPECT_DOUBLE_EQ(p->support_radius(kPaper), 1.5) << k;
    EXPECT_EQ(eval(*p, 1.5), 0.0) << k;
    EXPECT_EQ(eval(*p, 3.0), 0.0) << k;
  }
}

// The batched loop is vectorised (and has an AVX2 clone on x86-64 with GCC); its lanes must give the bits
// of the same kernel evaluated one value at a time, at every batch size and alignment, for any
// argument: the support's edges, tiny and huge values, infinities and NaN.
TEST(BasisPluginTest, BatchesGiveTheBitsOfOneValueAtATime) {
  std::vector<double> x = {0.0, -0.0, 1.5, -1.5, std::nextafter(1.5, 0.0), std::nextafter(1.5, 2.0),
                           -std::nextafter(1.5, 0.0), 1.0, -1.0, 0.5, 5e-324, -1e-300, 1e308, -1e308,
                           HUGE_VAL, -HUGE_VAL, std::nan("")};
  for (int i = 0; i < 2000; ++i) x.push_back(-2.0 + 4.0 * (i * 0.6180339887498949 - std::floor(i * 0.6180339887498949)));
  for (const char* k : {"gaussian", "gaussian3sigma", "epanechnikov", "cosine", "triangular"}) {
    const auto p = test::build_plugin(k);
    for (const fsrl_basis_shape shape : {kPaper, fsrl_basis_shape{0.3, 2.0}, fsrl_basis_shape{1.0, 4.5}}) {
      std::vector<double> one(x.size());
      for (std::size_t i = 0; i < x.size(); ++i) ASSERT_EQ(p->evaluate(shape, &x[i], &one[i], 1), 0);
      for (std::size_t n = 2; n <= 37; ++n) {
        for (std::size_t start = 0; start + n <= x.size(); start += 97) {
          std::vector<double> batch(n);
          ASSERT_EQ(p->evaluate(shape, x.data() + start, batch.data(), n), 0);
          for (std::size_t i = 0; i < n; ++i) {
            const double want = one[start + i];
            ASSERT_TRUE(std::memcmp(&batch[i], &want, sizeof want) == 0)
                << k << " at x = " << x[start + i] << ", batch of " << n << ": " << batch[i] << " against " << want;
          }
        }
      }
    }
  }
}

TEST(BasisPluginTest, ShapeParametersComeFromTheModel) {
  const auto p = test::build_plugin("epanechnikov");
  EXPECT_DOUBLE_EQ(p->support_radius({0.5, 5.0}), 2.5);
  EXPECT_NEAR(eval(*p, 1.25, {0.5, 5.0}), 0.75, 1e-15);
  EXPECT_NO_THROW(p->validate_shape({0.5, 5.0}));
  // Support narrower than one spacing leaves points between centres uncovered.
  EXPECT_THAT([&] { p->validate_shape({0.5, 0.8}); },
              testing::ThrowsMessage<Error>(HasSubstr("does not cover the space between centres")));
}

TEST(BasisPluginTest, FindsPluginsByNameOnThePluginPath) {
  setenv("FSRL_PLUGIN_PATH", FSRL_TEST_PLUGIN_DIR ":" FSRL_BUILD_PLUGIN_DIR, 1);
  const auto dirs = BasisPlugin::search_path();
  ASSERT_GE(dirs.size(), 3u);
  EXPECT_EQ(dirs[0], FSRL_TEST_PLUGIN_DIR);
  EXPECT_EQ(dirs[1], FSRL_BUILD_PLUGIN_DIR);
  EXPECT_EQ(BasisPlugin::find("cosine")->name(), "cosine");
  unsetenv("FSRL_PLUGIN_PATH");
  // Without the variable, the folder beside the runtime library (build tree here) is searched.
  EXPECT_EQ(BasisPlugin::find("triangular")->name(), "triangular");
  EXPECT_THAT([] { BasisPlugin::find("nosuchkernel"); },
              testing::ThrowsMessage<Error>(AllOf(HasSubstr("libfsrl_basis_nosuchkernel.so"),
                                                  HasSubstr("FSRL_PLUGIN_PATH"))));
  EXPECT_THAT([] { BasisPlugin::find("../evil"); },
              testing::ThrowsMessage<Error>(HasSubstr("not a kernel name")));
}

TEST(BasisPluginTest, ControlPluginBuiltLikeTheBrokenOnesLoads) {
  // The negative tests below differ from this one in exactly one rule each.
  EXPECT_EQ(BasisPlugin::load(test::test_plugin_path("good"))->name(), "good");
}

// A plugin of a later 1.x minor version has fields appended: its struct_size exceeds this host's
// sizeof, and it loads (the host compares with the frozen 1.0 size, FSRL_BASIS_PLUGIN_SIZE_1_0).
TEST(BasisPluginTest, APluginOfALaterMinorVersionLoads) {
  const auto p = BasisPlugin::load(test::test_plugin_path("future_minor"));
  EXPECT_EQ(p->name(), "future_minor");
  EXPECT_EQ(FSRL_BASIS_PLUGIN_SIZE_1_0, sizeof(void*) == 8 ? 40u : 24u);  // LP64, ILP32 (i686)
}

TEST(BasisPluginTest, RefusesMissingFile) {
  EXPECT_THAT([] { BasisPlugin::load("/nonexistent/libx.so"); },
              testing::ThrowsMessage<Error>(HasSubstr("no such file")));
}

TEST(BasisPluginTest, RefusesAFileThatIsNotASharedLibrary) {
  test::TempDir dir;
  std::ofstream(dir.file("libfake.so")) << "this is text, not ELF\n";
  EXPECT_THAT([&] { BasisPlugin::load(dir.file("libfake.so")); },
              testing::ThrowsMessage<Error>(HasSubstr("cannot load shared library")));
}

struct BadCase {
  const char* variant;
  const char* message;
};

class BadPluginTest : public testing::TestWithParam<BadCase> {};

TEST_P(BadPluginTest, IsRefusedWithAClearMessage) {
  const auto& c = GetParam();
  const std::string path = test::test_plugin_path(c.variant);
  EXPECT_THAT([&] { BasisPlugin::load(path); },
              testing::ThrowsMessage<Error>(AllOf(HasSubstr(path), HasSubstr(c.message))));
}

INSTANTIATE_TEST_SUITE_P(
    Rules, BadPluginTest,
    testing::Values(BadCase{"no_entry", "missing entry symbol 'fsrl_basis_plugin_entry'"},
                    BadCase{"null_descriptor", "returned no descriptor"},
                    BadCase{"abi_major", "ABI major version 2, this host needs 1"},
                    // The descriptor less 8 bytes: LP64 40 - 8, ILP32 (i686) 24 - 8.
                    BadCase{"struct_size", sizeof(void*) == 8
                                               ? "struct_size 32 is smaller than the ABI 1.0"
                                               : "struct_size 16 is smaller than the ABI 1.0"},
                    BadCase{"name", "kernel_name must be"},
                    BadCase{"null_evaluate", "evaluate function is missing"},
                    BadCase{"radius_zero", "support radius 0 must be positive"},
                    BadCase{"radius_negative", "support radius -1 must be positive"},
                    BadCase{"radius_absurd", "support radius 1e+09 must be positive and at most 64"},
                    BadCase{"nan", "non-finite output nan"},
                    BadCase{"inf", "non-finite output inf"},
                    BadCase{"centre", "kernel is not 1 at its centre"},
                    BadCase{"outside", "is not 0 outside its support"},
                    BadCase{"asymmetric", "not symmetric"},
                    BadCase{"evaluate_fails", "evaluate() reported failure"}),
    [](const testing::TestParamInfo<BadCase>& p) { return std::string(p.param.variant); });

}  // namespace
}  // namespace fsrl
