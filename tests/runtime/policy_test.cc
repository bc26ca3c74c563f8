// Policies: golden examples prove a plugin fits its model; kernels need an explicit override;
// decisions on one shared policy from several threads equal single-threaded ones.
#include "fsrl/policy.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <thread>

#include "fsrl/error.h"
#include "fsrl/model_tools/model_builder.h"
#include "fsrl/model_file.h"
#include "test_util.h"

namespace fsrl {
namespace {

using ::testing::HasSubstr;

TEST(PolicyTest, GoldenExamplesAreReproduced) {
  const auto policy = Policy::create(test::valid_model("triangular"), test::build_plugin("triangular"));
  Workspace ws(*policy);
  const GoldenExamples& g = policy->model().golden;
  for (std::size_t r = 0; r < g.count(4); ++r) {
    ASSERT_EQ(decide(*policy, {g.states.data() + 4 * r, 4}, ws), DecideStatus::kOk);
    for (std::size_t k = 0; k < 3; ++k) EXPECT_EQ(ws.actions()[k], g.actions[3 * r + k]);
  }
}

TEST(PolicyTest, TamperedGoldenQValuesAreRefused) {
  Model m = test::valid_model("cosine");
  m.golden.q_values[7] += 0.01;
  EXPECT_THAT([&] { Policy::create(m, test::build_plugin("cosine")); },
              testing::ThrowsMessage<Error>(AllOf(HasSubstr("/golden example 0"),
                                                  HasSubstr("gives Q[7]"),
                                                  HasSubstr("the model expects"))));
}

// Each golden Q-value is bound by the magnitudes that enter it: one huge weight in a feature no
// golden state touches widens nothing (it used to scale every tolerance, so Q-values off by
// 1000 and a plugin lying by a few percent passed).
TEST(PolicyTest, AnUnusedHugeWeightDoesNotWidenTheGoldenCheck) {
  Model m = test::valid_model("cosine");
  const auto honest = Policy::create(m, test::build_plugin("cosine"));
  // A feature row that no golden state activates.
  std::vector<bool> used(honest->view(0).features().num_features(), false);
  Workspace ws(*honest);
  const std::size_t dims = m.state.size();
  for (std::size_t r = 0; r < m.golden.count(dims); ++r) {
    ASSERT_EQ(decide(*honest, {m.golden.states.data() + r * dims, dims}, ws), DecideStatus::kOk);
    for (std::size_t i = 0; i < ws.features().count; ++i) used[ws.features().index[i]] = true;
  }
  std::size_t unused = 0;
  while (used[unused]) ++unused;
  m.agents[0].weights[unused * m.agents[0].num_actions()] = 1e15f;
  EXPECT_NO_THROW(Policy::create(m, test::build_plugin("cosine")));  // the weight enters nothing
  Model off = m;
  off.golden.q_values[0] += 1000;
  EXPECT_THAT([&] { Policy::create(off, test::build_plugin("cosine")); },
              testing::ThrowsMessage<Error>(HasSubstr("gives Q[0]")));
  Model lying = m;  // a few percent, as a plugin that scales its kernel would give
  for (double& q : lying.golden.q_values) q *= 1.03;
  EXPECT_THAT([&] { Policy::create(lying, test::build_plugin("cosine")); },
              testing::ThrowsMessage<Error>(HasSubstr("the model expects")));
}

// A model whose decisions cost more than the budget (active features x actions) is refused
// before its weights are copied: the full-support Gaussian activates all 2,145 features of a
// phase (the discrete phaseType picks one half of the 4,290).
TEST(PolicyTest, ADecisionOverTheCostBudgetIsRefused) {
  Policy::Options small;
  small.max_decision_cost = 100000;
  EXPECT_THAT([&] { Policy::create(test::valid_model("gaussian"), test::build_plugin("gaussian"), small); },
              testing::ThrowsMessage<Error>(HasSubstr(
                  "a decision would cost 102960 multiply-adds (2145 active features x 48 actions, "
                  "kernel 'gaussian'), more than the budget of 100000")));
  EXPECT_NO_THROW(Policy::create(test::valid_model("epanechnikov"), test::build_plugin("epanechnikov"), small));
  EXPECT_NO_THROW(Policy::create(test::valid_model("gaussian"), test::build_plugin("gaussian")));
}

TEST(PolicyTest, APluginThatComputesDifferentlyIsCaughtByTheGoldenExamples) {
  // The "good" test plugin is a triangular kernel under another name: relabel the model's kernel
  // so the names match, and the golden values (made with epanechnikov) expose the difference.
  Model m = test::valid_model("epanechnikov");
  m.basis.kernel = "good";
  EXPECT_THAT([&] { Policy::create(m, BasisPlugin::load(test::test_plugin_path("good"))); },
              testing::ThrowsMessage<Error>(HasSubstr("the model expects")));
}

TEST(PolicyTest, ADifferentKernelNeedsAnExplicitOverride) {
  const Model m = test::valid_model("epanechnikov");
  EXPECT_THAT([&] { Policy::create(m, test::build_plugin("cosine")); },
              testing::ThrowsMessage<Error>(AllOf(
                  HasSubstr("trained with kernel 'epanechnikov'"), HasSubstr("provides 'cosine'"),
                  HasSubstr("explicit kernel override"))));
  Policy::Options opt;
  opt.allow_kernel_mismatch = true;
  const auto policy = Policy::create(m, test::build_plugin("cosine"), opt);
  EXPECT_EQ(policy->plugin().name(), "cosine");
}

TEST(PolicyTest, LoadFindsThePluginOfTheModelsKernel) {
  test::TempDir dir;
  write_model_file(dir.file("m.h5"), test::valid_model("gaussian3sigma"));
  const auto policy = Policy::load(dir.file("m.h5"));
  EXPECT_EQ(policy->plugin().name(), "gaussian3sigma");
  EXPECT_EQ(policy->total_actions(), 48u);
  EXPECT_EQ(policy->view(0).row_stride(), 48u);
  EXPECT_EQ(policy->action_value(0, 15, 0), 120.0);
  EXPECT_EQ(policy->action_value(2, 0, 0), -30.0);
}

TEST(PolicyTest, WorkspaceOfAnotherLayoutIsRefused) {
  const auto drl = Policy::create(test::valid_model("cosine"), test::build_plugin("cosine"));
  Model c = make_paper_model(Decomposition::kCentralized, "cosine");
  Policy::Options opt;
  opt.verify_golden = false;
  const auto crl = Policy::create(c, test::build_plugin("cosine"), opt);
  Workspace ws(*crl);
  const double s[] = {1, 2, 3, 0};
  EXPECT_EQ(decide(*drl, s, ws), DecideStatus::kWorkspaceMismatch);
  EXPECT_EQ(decide(*crl, s, ws), DecideStatus::kOk);
}

TEST(PolicyTest, ConcurrentDecisionsOnOnePolicyEqualSequentialOnes) {
  const auto policy = Policy::create(test::valid_model("epanechnikov"), test::build_plugin("epanechnikov"));
  const auto states = random_states(policy->model(), 500, 17);
  std::vector<std::vector<float>> expected;
  {
    Workspace ws(*policy);
    for (std::size_t r = 0; r < 500; ++r) {
      ASSERT_EQ(decide(*policy, {states.data() + 4 * r, 4}, ws), DecideStatus::kOk);
      expected.emplace_back(ws.q_values().begin(), ws.q_values().end());
    }
  }
  std::vector<int> mismatches(4, 0);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      Workspace ws(*policy);
      for (int rep = 0; rep < 20; ++rep) {
        for (std::size_t r = 0; r < 500; ++r) {
          if (decide(*policy, {states.data() + 4 * r, 4}, ws) != DecideStatus::kOk ||
              !std::equal(expected[r].begin(), expected[r].end(), ws.q_values().begin())) {
            ++mismatches[t];
          }
        }
      }
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_THAT(mismatches, testing::Each(0));
}

}  // namespace
}  // namespace fsrl
