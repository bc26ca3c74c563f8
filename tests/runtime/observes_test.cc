// Agents that observe part of the state (model format v2): validation, the file, and decisions
// that agree bit for bit with a v1 model over the agent's own dimensions.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "fsrl/error.h"
#include "fsrl/model_tools/model_builder.h"
#include "fsrl/model_file.h"
#include "fsrl/policy.h"
#include "test_util.h"

namespace fsrl {
namespace {

using ::testing::HasSubstr;

// Agent k of `m` alone, as a v1 model over its observed dimensions.
Model alone(const Model& m, std::size_t k) {
  Model one;
  for (std::size_t i : m.observed(k)) one.state.push_back(m.state[i]);
  one.basis = m.basis;
  one.agents = {m.agents[k]};
  one.agents[0].observes.clear();
  return one;
}

TEST(ObservesTest, EachAgentHasTheFeaturesOfItsOwnDimensions) {
  const Model m = test::own_axis_model();
  EXPECT_EQ(m.schema_version(), 2);
  EXPECT_EQ(m.num_features(0), 9u * 6u);
  EXPECT_EQ(m.num_features(1), 9u * 6u * 2u);
  EXPECT_EQ(m.num_features(2), m.num_features());
  EXPECT_EQ(m.observed(2), (std::vector<std::size_t>{0, 1, 2, 3, 4}));
  EXPECT_EQ(test::valid_model().schema_version(), 1);
}

TEST(ObservesTest, ValidationNamesTheAgentAndWhatIsWrong) {
  struct Case {
    std::vector<std::size_t> observes;
    const char* message;
  };
  const Case cases[] = {
      {{0, 1, 2, 3, 4}, "/agents/0/observes: lists 5 of the 5 dimensions"},
      {{1, 0}, "/agents/0/observes[1]: 'x' is not after 'vx'"},
      {{1, 1}, "/agents/0/observes[1]: 'vx' is not after 'vx'"},
      {{0, 7}, "/agents/0/observes[1]: dimension 7 does not exist (5 dimensions)"},
  };
  for (const Case& c : cases) {
    Model m = test::own_axis_model();
    m.agents[0].observes = c.observes;
    EXPECT_THAT([&] { m.validate(); }, testing::ThrowsMessage<Error>(HasSubstr(c.message)))
        << c.message;
  }
  Model wrong_size = test::own_axis_model();
  wrong_size.agents[0].weights.resize(wrong_size.num_features() * 3);  // as if it saw everything
  EXPECT_THAT([&] { wrong_size.validate(); },
              testing::ThrowsMessage<Error>(
                  HasSubstr("/agents/0/weights: 17496 weights, expected 54 features x 3 actions")));
}

// ------------------------------------------------------------------------------ the file

TEST(ObservesTest, AVersion2FileKeepsWhatEachAgentObserves) {
  test::TempDir dir;
  const Model m = test::own_axis_model();
  write_model_file(dir.file("m.h5"), m);
  const Model r = read_model_file(dir.file("m.h5"));
  ASSERT_EQ(r.agents.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(r.agents[k].observes, m.agents[k].observes) << k;
    EXPECT_EQ(r.agents[k].weights, m.agents[k].weights) << k;  // bit for bit
  }
  std::int64_t version = 0;
  std::vector<std::string> names;
  test::edit_h5(dir.file("m.h5"), [&](hid_t f) {
    const hid_t a = H5Aopen(f, "schema_version", H5P_DEFAULT);
    H5Aread(a, H5T_NATIVE_INT64, &version);
    H5Aclose(a);
    names = test::read_strings(f, "agents/2/observes");
  });
  EXPECT_EQ(version, 2);
  EXPECT_EQ(names, (std::vector<std::string>{"x", "vx", "y", "vy", "phase"}));  // "all" lists all
}

TEST(ObservesTest, AModelWhoseAgentsSeeEverythingStaysVersion1) {
  test::TempDir dir;
  write_model_file(dir.file("m.h5"), test::valid_model());
  std::int64_t version = 0;
  test::edit_h5(dir.file("m.h5"), [&](hid_t f) {
    const hid_t a = H5Aopen(f, "schema_version", H5P_DEFAULT);
    H5Aread(a, H5T_NATIVE_INT64, &version);
    H5Aclose(a);
  });
  EXPECT_EQ(version, 1);
}

struct FileRule {
  const char* name;
  std::function<void(hid_t file)> edit;
  const char* message;
};

class ObservesRejectionTest : public testing::TestWithParam<FileRule> {};

TEST_P(ObservesRejectionTest, ReaderRefusesTheFileNamingTheField) {
  test::TempDir dir;
  const std::string path = dir.file("m.h5");
  write_model_file(path, test::own_axis_model());
  ASSERT_NO_THROW(read_model_file(path));  // the control: unedited, it is valid
  test::edit_h5(path, [&](hid_t f) { GetParam().edit(f); });
  EXPECT_THAT([&] { read_model_file(path); },
              testing::ThrowsMessage<Error>(HasSubstr(GetParam().message)));
}

INSTANTIATE_TEST_SUITE_P(
    Rules, ObservesRejectionTest,
    testing::Values(
        FileRule{"unknown_name",
                 [](hid_t f) { test::replace_strings(f, "agents/0/observes", {"x", "speed"}); },
                 "/agents/0/observes[1]: 'speed' is not a state dimension"},
        FileRule{"out_of_order",
                 [](hid_t f) { test::replace_strings(f, "agents/0/observes", {"vx", "x"}); },
                 "/agents/0/observes[1]: 'x' is out of the state's order or listed twice"},
        FileRule{"twice", [](hid_t f) { test::replace_strings(f, "agents/0/observes", {"x", "x"}); },
                 "/agents/0/observes[1]: 'x' is out of the state's order or listed twice"},
        FileRule{"too_many",
                 [](hid_t f) {
                   test::replace_strings(f, "agents/0/observes", {"x", "vx", "y", "vy", "phase", "x"});
                 },
                 "/agents/0/observes: 6 names, expected 1 to 5"},
        // Weights shaped for the names the file lists: "vx" alone has 6 features, not 54.
        FileRule{"names_and_weights_disagree",
                 [](hid_t f) { test::replace_strings(f, "agents/0/observes", {"vx"}); },
                 "/agents/0/weights: shape (54, 3), expected (6, 3)"},
        FileRule{"missing_in_version_2",
                 [](hid_t f) { H5Ldelete(f, "agents/1/observes", H5P_DEFAULT); },
                 "/agents/1/observes: missing dataset"},
        FileRule{"present_in_version_1",
                 [](hid_t f) { test::set_int_attr(f, "schema_version", 1); },
                 "/agents/0/observes: unexpected dataset"},
        FileRule{"unknown_version", [](hid_t f) { test::set_int_attr(f, "schema_version", 3); },
                 "unknown schema version 3 (this runtime reads versions 1 to 2)"}),
    [](const testing::TestParamInfo<FileRule>& p) { return std::string(p.param.name); });

// ------------------------------------------------------------------------------ decisions

TEST(ObservesTest, EachAgentDecidesAsAModelOfItsOwnDimensionsAlone) {
  const Model m = test::own_axis_model();
  const auto plugin = test::build_plugin("epanechnikov");
  const auto policy = Policy::create(m, plugin);  // verifies the golden examples too
  ASSERT_EQ(policy->num_views(), 3u);
  EXPECT_TRUE(policy->unobserved().empty());
  Workspace ws(*policy);
  const std::vector<double> states = random_states(m, 200, 3);
  for (std::size_t k = 0; k < m.agents.size(); ++k) {
    const Model one = alone(m, k);
    Policy::Options no_golden;
    no_golden.verify_golden = false;
    const auto single = Policy::create(one, plugin, no_golden);
    ASSERT_EQ(single->num_views(), 1u);
    Workspace ws1(*single);
    const std::vector<std::size_t> dims = m.observed(k);
    for (std::size_t r = 0; r < 200; ++r) {
      const double* s = states.data() + r * 5;
      std::vector<double> own;
      for (std::size_t i : dims) own.push_back(s[i]);
      ASSERT_EQ(decide(*policy, {s, 5}, ws), DecideStatus::kOk);
      ASSERT_EQ(decide(*single, own, ws1), DecideStatus::kOk);
      const auto q = ws.q_values(*policy, k);
      for (std::size_t a = 0; a < 3; ++a) ASSERT_EQ(q[a], ws1.q_values()[a]) << k << " " << r;  // bits
      ASSERT_EQ(ws.actions()[k], ws1.actions()[0]);
    }
  }
}

TEST(ObservesTest, AValueNoAgentObservesMustStillBeValid) {
  Model m = test::own_axis_model();
  m.agents = {m.agents[0]};  // "fx" alone: y, vy and the phase are observed by nobody
  add_golden_examples(m, test::build_plugin("epanechnikov"), 4, 5);
  const auto policy = Policy::create(m, test::build_plugin("epanechnikov"));
  EXPECT_EQ(policy->unobserved(), (std::vector<std::size_t>{2, 3, 4}));
  Workspace ws(*policy);
  EXPECT_EQ(decide(*policy, std::vector<double>{-0.5, 0.01, 0.1, 0.0, 1}, ws), DecideStatus::kOk);
  EXPECT_EQ(decide(*policy, std::vector<double>{-0.5, 0.01, NAN, 0.0, 1}, ws), DecideStatus::kNonFiniteState);
  EXPECT_EQ(decide(*policy, std::vector<double>{-0.5, 0.01, 0.1, 0.0, 0.5}, ws), DecideStatus::kBadDiscreteValue);
  EXPECT_EQ(decide(*policy, std::vector<double>{-0.5, 0.01, 0.1, 0.0}, ws), DecideStatus::kWrongStateSize);
  EXPECT_EQ(decide(*policy, std::vector<double>{INFINITY, 0.01, 0.1, 0.0, 1}, ws), DecideStatus::kNonFiniteState);
}

TEST(ObservesTest, AWorkspaceFitsOnlyTheViewsItWasMadeFor) {
  const auto split = Policy::create(test::own_axis_model(), test::build_plugin("epanechnikov"));
  Model merged = test::own_axis_model();
  merged.agents = {merged.agents[2]};  // one agent that sees everything: one view
  add_golden_examples(merged, test::build_plugin("epanechnikov"), 4, 5);
  const auto whole = Policy::create(merged, test::build_plugin("epanechnikov"));
  Workspace ws(*whole);
  EXPECT_FALSE(ws.fits(*split));
  const std::vector<double> s = {-0.5, 0.01, 0.1, 0.0, 1};
  EXPECT_EQ(decide(*split, s, ws), DecideStatus::kWorkspaceMismatch);
  // Another policy of the same layout (its own id) takes the workspace.
  const auto again = Policy::create(test::own_axis_model(), test::build_plugin("epanechnikov"));
  ASSERT_NE(again->id(), split->id());
  Workspace split_ws(*split);
  EXPECT_TRUE(split_ws.fits(*again));
  EXPECT_EQ(decide(*again, s, split_ws), DecideStatus::kOk);
}

// Eight dimensions of 8 cores (2^24 features) and 64 one-action agents on the largest subsets:
// 2^24 + 8 x 2^21 + 28 x 2^18 + 27 x 2^15 weights (within kMaxWeights), but each view's rows
// padded to 16 floats would take 2.5 GiB.
Model many_padded_views() {
  Model m;
  for (int i = 0; i < 8; ++i) m.state.push_back({"d" + std::to_string(i), "", StateDim::Kind::kContinuous, 0, 1, 8});
  m.basis = BasisSpec{"epanechnikov", 0.5, 3.0, true};
  std::vector<std::vector<std::size_t>> sets = {{}};  // everything
  for (std::size_t leave = 0; leave < 8; ++leave) {
    std::vector<std::size_t> s;
    for (std::size_t i = 0; i < 8; ++i) if (i != leave) s.push_back(i);
    sets.push_back(s);
  }
  for (std::size_t a = 0; a < 8 && sets.size() < 64; ++a) {
    for (std::size_t b = a + 1; b < 8 && sets.size() < 64; ++b) {
      std::vector<std::size_t> s;
      for (std::size_t i = 0; i < 8; ++i) if (i != a && i != b) s.push_back(i);
      sets.push_back(s);
    }
  }
  for (std::size_t a = 0; a < 8 && sets.size() < 64; ++a) {
    for (std::size_t b = a + 1; b < 8 && sets.size() < 64; ++b) {
      for (std::size_t c = b + 1; c < 8 && sets.size() < 64; ++c) {
        std::vector<std::size_t> s;
        for (std::size_t i = 0; i < 8; ++i) if (i != a && i != b && i != c) s.push_back(i);
        sets.push_back(s);
      }
    }
  }
  for (std::size_t k = 0; k < sets.size(); ++k) {
    Agent a;
    a.name = "a" + std::to_string(k);
    a.outputs = {a.name};
    a.output_units = {""};
    a.action_values = {0};
    a.observes = sets[k];
    m.agents.push_back(a);
  }
  return m;
}

TEST(ObservesTest, ViewsThatWouldPadBeyondTheLimitAreRefusedBeforeAnyWeight) {
  EXPECT_EQ(fused_weight_floats(test::valid_model()), 4290u * 48u);  // v1: one view
  EXPECT_EQ(fused_weight_floats(test::own_axis_model()), 54u * 16u + 108u * 16u + 5832u * 16u);
  const Model m = many_padded_views();
  ASSERT_EQ(m.agents.size(), 64u);
  const std::uint64_t weights = (1u << 24) + 8u * (1u << 21) + 28u * (1u << 18) + 27u * (1u << 15);
  EXPECT_LE(weights, kMaxWeights);
  EXPECT_EQ(fused_weight_floats(m), 16 * weights);
  EXPECT_THAT([&] { check_fused_weight_floats(m); },
              testing::ThrowsMessage<Error>(HasSubstr(
                  "/agents: the fused weights of the agents' views would take " +
                  std::to_string(16 * weights) + " floats with each view's rows padded to 16, more "
                  "than the limit of 536870912")));
}

TEST(ObservesTest, TheCostBudgetCountsEveryView) {
  Policy::Options small;
  small.max_decision_cost = 100;
  EXPECT_THAT([&] { Policy::create(test::own_axis_model(), test::build_plugin("epanechnikov"), small); },
              testing::ThrowsMessage<Error>(HasSubstr(
                  "a decision would cost 297 multiply-adds (9 active features x 3 actions + 9 "
                  "active features x 3 actions + 81 active features x 3 actions, kernel "
                  "'epanechnikov'), more than the budget of 100")));
}

}  // namespace
}  // namespace fsrl
