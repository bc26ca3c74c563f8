// The C API gives the C++ API's decisions and turns every failure into a message or a status.
#include "fsrl/fsrl.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "fsrl/model_file.h"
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

TEST(CApiTest, LoadFailuresReturnNullAndAMessage) {
  char err[512];
  EXPECT_EQ(fsrl_policy_load("/no/such/model.h5", nullptr, err, sizeof err), nullptr);
  EXPECT_THAT(err, HasSubstr("no such file"));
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
