// The C API gives the C++ API's decisions and turns every failure into a message or a status.
#include "fsrl/fsrl.h"
#include "fsrl/version.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "fsrl/model_file.h"
#include "fsrl/model_tools/model_builder.h"
#include "fsrl/policy.h"
#include "test_util.h"

namespace fsrl {
namespace {

using ::testing::HasSubstr;

TEST(CApiTest, DecidesLikeTheCppApi) {
  test::TempDir dir;
  write_model_file(dir.file("m.h5"), test::valid_model("cosine"));
  char err[512];
  fsrl_policy* p = fsrl_policy_load(dir.file("m.h5").c_str(), nullptr, err, sizeof err);
  ASSERT_NE(p, nullptr) << err;
  EXPECT_EQ(fsrl_policy_num_dims(p), 4u);
  ASSERT_EQ(fsrl_policy_num_agents(p), 3u);
  EXPECT_EQ(fsrl_policy_num_actions(p, 1), 15u);
  EXPECT_EQ(fsrl_policy_num_outputs(p, 2), 1u);
  EXPECT_EQ(fsrl_policy_action_value(p, 0, 15, 0), 120.0);
  EXPECT_TRUE(std::isnan(fsrl_policy_action_value(p, 0, 16, 0)));
  fsrl_workspace* w = fsrl_workspace_create(p);
  ASSERT_NE(w, nullptr);

  const auto cpp = Policy::load(dir.file("m.h5"));
  Workspace ws(*cpp);
  const double state[] = {321.0, -12.0, 44.0, 1.0};
  int32_t actions[3];
  ASSERT_EQ(fsrl_decide(p, w, state, 4, actions, 3), FSRL_OK);
  ASSERT_EQ(decide(*cpp, state, ws), DecideStatus::kOk);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(actions[k], ws.actions()[static_cast<std::size_t>(k)]);
  size_t n = 0;
  const float* q = fsrl_workspace_q_values(w, p, 2, &n);
  ASSERT_EQ(n, 17u);
  for (std::size_t a = 0; a < n; ++a) EXPECT_EQ(q[a], ws.q_values(*cpp, 2)[a]);

  const double nan_state[] = {NAN, 0, 0, 0};
  EXPECT_EQ(fsrl_decide(p, w, nan_state, 4, actions, 3), FSRL_NON_FINITE_STATE);
  EXPECT_EQ(fsrl_decide(p, w, state, 3, actions, 3), FSRL_WRONG_STATE_SIZE);
  EXPECT_EQ(fsrl_decide(p, w, state, 4, actions, 2), FSRL_INVALID_ARGUMENT);
  EXPECT_EQ(fsrl_decide(p, nullptr, state, 4, actions, 3), FSRL_INVALID_ARGUMENT);
  EXPECT_STREQ(fsrl_status_string(FSRL_NON_FINITE_STATE), "state value is NaN or infinite");
  fsrl_workspace_free(w);
  fsrl_policy_free(p);
}

// Every accessor checks what decide checks: a workspace made for one policy hands out no
// Q-values of a policy of another layout (it would read past its own buffer: 4080 joint
// actions over 48), nor of an agent or a view the policy does not have.
TEST(CApiTest, AccessorsRefuseWhatDecideRefuses) {
  test::TempDir dir;
  write_model_file(dir.file("small.h5"), test::valid_model("cosine"));
  Model joint_model = make_paper_model(Decomposition::kCentralized, "cosine");
  add_golden_examples(joint_model, test::build_plugin("cosine"), 2, 1);
  write_model_file(dir.file("joint.h5"), joint_model);
  char err[512];
  fsrl_policy* small = fsrl_policy_load(dir.file("small.h5").c_str(), nullptr, err, sizeof err);
  ASSERT_NE(small, nullptr) << err;
  fsrl_policy* joint = fsrl_policy_load(dir.file("joint.h5").c_str(), nullptr, err, sizeof err);
  ASSERT_NE(joint, nullptr) << err;
  ASSERT_EQ(fsrl_policy_num_actions(joint, 0), 4080u);
  fsrl_workspace* w = fsrl_workspace_create(small);
  ASSERT_NE(w, nullptr);
  const double state[] = {321.0, -12.0, 44.0, 1.0};
  int32_t actions[3];
  ASSERT_EQ(fsrl_decide(small, w, state, 4, actions, 3), FSRL_OK);
  EXPECT_EQ(fsrl_decide(joint, w, state, 4, actions, 1), FSRL_WORKSPACE_MISMATCH);
  size_t n = 99;
  EXPECT_EQ(fsrl_workspace_q_values(w, joint, 0, &n), nullptr);
  EXPECT_EQ(n, 0u);
  n = 99;
  EXPECT_EQ(fsrl_workspace_q_values(w, small, 3, &n), nullptr);  // no agent 3
  EXPECT_EQ(n, 0u);
  EXPECT_EQ(fsrl_workspace_q_values(nullptr, small, 0, &n), nullptr);
  EXPECT_EQ(fsrl_workspace_q_values(w, nullptr, 0, nullptr), nullptr);  // count may be NULL
  EXPECT_NE(fsrl_workspace_q_values(w, small, 2, &n), nullptr);
  EXPECT_EQ(n, 17u);

  // The C++ accessors, the same rules.
  const auto cpp_small = Policy::load(dir.file("small.h5"));
  const auto cpp_joint = Policy::load(dir.file("joint.h5"));
  Workspace ws(*cpp_small);
  ASSERT_EQ(decide(*cpp_small, state, ws), DecideStatus::kOk);
  EXPECT_TRUE(ws.q_values(*cpp_joint, 0).empty());
  EXPECT_TRUE(ws.q_values(*cpp_small, 3).empty());
  EXPECT_EQ(ws.q_values(*cpp_small, 2).size(), 17u);
  EXPECT_GT(ws.features(0).count, 0u);
  EXPECT_EQ(ws.features(1).count, 0u);  // a v1 model has one view
  EXPECT_EQ(ws.features(1000000).count, 0u);
  fsrl_workspace_free(w);
  fsrl_policy_free(joint);
  fsrl_policy_free(small);
}

// One version everywhere: the project's (CMakeLists.txt), through C and C++.
TEST(CApiTest, TheVersionIsTheProjects) {
  EXPECT_STREQ(fsrl_version(), FSRL_PROJECT_VERSION);
  EXPECT_STREQ(fsrl::version(), FSRL_PROJECT_VERSION);
}

TEST(CApiTest, LoadFailuresReturnNullAndAMessage) {
  char err[512];
  EXPECT_EQ(fsrl_policy_load("/no/such/model.h5", nullptr, err, sizeof err), nullptr);
  EXPECT_THAT(err, HasSubstr("'/no/such/model.h5': cannot open: No such file or directory"));
  EXPECT_EQ(fsrl_policy_load_trusted("/no/such/model.h5", nullptr, err, sizeof err), nullptr);
  EXPECT_THAT(err, HasSubstr("/no/such/model.h5: cannot open model file: no such file"));
  test::TempDir dir;
  write_model_file(dir.file("m.h5"), test::valid_model("cosine"));
  EXPECT_EQ(fsrl_policy_load(dir.file("m.h5").c_str(), "triangular", err, sizeof err), nullptr);
  EXPECT_THAT(err, HasSubstr("explicit kernel override"));
  EXPECT_EQ(fsrl_policy_load(dir.file("m.h5").c_str(), test::test_plugin_path("nan").c_str(), err,
                             sizeof err),
            nullptr);
  EXPECT_THAT(err, HasSubstr("non-finite output"));
  EXPECT_EQ(fsrl_policy_load(nullptr, nullptr, err, sizeof err), nullptr);
  EXPECT_THAT(err, HasSubstr("model_path is NULL"));
}

}  // namespace
}  // namespace fsrl
