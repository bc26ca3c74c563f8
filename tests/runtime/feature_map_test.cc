// Sparse decisions against a straightforward dense reference.
//
// Invariants: for every kernel and every state (in range, out of range, on centres, on support
// edges), the fused sparse Q-values equal the dense equation-2 computation over all 4290
// features, in double precision, to 1e-5 relative; normalised features sum to 1; a finite
// kernel of width 3 activates at most 27 features.
#include "fsrl/feature_map.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "fsrl/model_builder.h"
#include "fsrl/policy.h"
#include "test_util.h"

namespace fsrl {
namespace {

// Dense reference: every feature, every kernel value through the plugin, no shortcuts.
std::vector<double> dense_q(const Model& m, const BasisPlugin& plugin, std::span<const double> s) {
  const fsrl_basis_shape shape{m.basis.sigma, m.basis.width};
  const std::size_t F = m.num_features();
  std::vector<double> phi(F);
  double total = 0.0;
  for (std::size_t f = 0; f < F; ++f) {
    std::size_t rest = f;
    double value = 1.0;
    for (std::size_t i = m.state.size(); i-- > 0;) {
      const StateDim& d = m.state[i];
      const std::size_t k = rest % static_cast<std::size_t>(d.count);
      rest /= static_cast<std::size_t>(d.count);
      if (d.kind == StateDim::Kind::kDiscrete) {
        value *= (static_cast<double>(k) == s[i]) ? 1.0 : 0.0;
      } else {
        const double clamped = std::clamp(s[i], d.min, d.max);
        const double x = (clamped - (d.min + static_cast<double>(k) * d.spacing())) / d.spacing();
        double kv = 0;
        plugin.evaluate(shape, &x, &kv, 1);
        value *= kv;
      }
    }
    phi[f] = value;
    total += value;
  }
  std::vector<double> q;
  for (const Agent& a : m.agents) {
    for (std::size_t act = 0; act < a.num_actions(); ++act) {
      double sum = 0.0;
      for (std::size_t f = 0; f < F; ++f) sum += phi[f] * a.weights[f * a.num_actions() + act];
      q.push_back(m.basis.normalised ? sum / total : sum);
    }
  }
  return q;
}

std::vector<std::vector<double>> test_states(const Model& m) {
  std::vector<std::vector<double>> states = {
      {0.0, -70.0, -90.0, 0.0},              // corner
      {800.0, 70.0, 90.0, 1.0},              // opposite corner
      {400.0, 0.0, 0.0, 1.0},                // on centres
      {400.0 + 800.0 / 14 * 1.5, 7.0, 7.5, 0.0},  // on a support edge in rho
      {-50.0, 200.0, -1000.0, 1.0},          // out of range: clamped
  };
  const auto r = random_states(m, 40, 123);
  for (std::size_t i = 0; i < r.size(); i += 4) states.push_back({r[i], r[i + 1], r[i + 2], r[i + 3]});
  return states;
}

class SparseDenseTest : public testing::TestWithParam<std::string> {};

TEST_P(SparseDenseTest, SparseQValuesEqualTheDenseReference) {
  const std::string kernel = GetParam();
  for (const bool normalised : {true, false}) {
    Model m = make_paper_model(Decomposition::kDecentralized, kernel);
    m.basis.normalised = normalised;
    randomise_weights(m, 99, 1.0f);
    const auto plugin = test::build_plugin(kernel);
    Policy::Options opt;
    opt.verify_golden = false;
    const auto policy = Policy::create(m, plugin, opt);
    Workspace ws(*policy);
    for (const auto& s : test_states(m)) {
      ASSERT_EQ(decide(*policy, s, ws), DecideStatus::kOk);
      const auto ref = dense_q(m, *plugin, s);
      ASSERT_EQ(ref.size(), ws.q_values().size());
      for (std::size_t a = 0; a < ref.size(); ++a) {
        EXPECT_NEAR(ws.q_values()[a], ref[a], 1e-5 * std::max(1.0, std::abs(ref[a])))
            << kernel << " normalised=" << normalised << " state " << s[0] << "," << s[1] << ","
            << s[2] << "," << s[3] << " q[" << a << "]";
      }
      // Greedy actions are the argmax of the reference (up to float ties).
      for (std::size_t k = 0; k < policy->num_agents(); ++k) {
        const auto q = ws.q_values(*policy, k);
        const double best = ref[policy->q_offset(k) + static_cast<std::size_t>(ws.actions()[k])];
        for (std::size_t a = 0; a < q.size(); ++a) {
          EXPECT_LE(ref[policy->q_offset(k) + a], best + 1e-5);
        }
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Kernels, SparseDenseTest,
                         testing::Values("gaussian", "gaussian3sigma", "epanechnikov", "cosine",
                                         "triangular"));

TEST(FeatureMapTest, FiniteSupportTouchesAtMost27FeaturesThatSumToOne) {
  Model m = make_paper_model(Decomposition::kDecentralized, "cosine");
  FeatureMap fm(m.state, m.basis, test::build_plugin("cosine"));
  EXPECT_EQ(fm.num_features(), 4290u);
  EXPECT_EQ(fm.max_active(), 27u);
  auto buf = fm.make_buffers();
  const auto states = random_states(m, 200, 5);
  for (std::size_t r = 0; r < 200; ++r) {
    ASSERT_EQ(fm.compute({states.data() + 4 * r, 4}, buf), DecideStatus::kOk);
    EXPECT_LE(buf.count, 27u);
    double sum = 0;
    for (std::size_t f = 0; f < buf.count; ++f) {
      sum += buf.value[f];
      EXPECT_LT(buf.index[f], 4290u);
      // phaseType is the last, fastest dimension: its value picks the parity of the index.
      EXPECT_EQ(buf.index[f] % 2, static_cast<std::uint32_t>(states[4 * r + 3]));
    }
    EXPECT_NEAR(sum, 1.0, 1e-6);
  }
}

TEST(FeatureMapTest, FullGaussianTouchesEveryCoreOfThePhase) {
  Model m = make_paper_model(Decomposition::kDecentralized, "gaussian");
  FeatureMap fm(m.state, m.basis, test::build_plugin("gaussian"));
  EXPECT_EQ(fm.max_active(), 15u * 11 * 13);
  auto buf = fm.make_buffers();
  const double s[] = {123.0, 4.0, -5.0, 1.0};
  ASSERT_EQ(fm.compute(s, buf), DecideStatus::kOk);
  EXPECT_EQ(buf.count, 2145u);
}

TEST(FeatureMapTest, BadStatesGiveAStatusNotACrash) {
  Model m = make_paper_model(Decomposition::kDecentralized, "epanechnikov");
  FeatureMap fm(m.state, m.basis, test::build_plugin("epanechnikov"));
  auto buf = fm.make_buffers();
  const double nan_state[] = {NAN, 0, 0, 0};
  const double inf_state[] = {0, INFINITY, 0, 0};
  const double bad_phase[] = {0, 0, 0, 0.5};
  const double big_phase[] = {0, 0, 0, 2};
  const double short_state[] = {0, 0, 0};
  EXPECT_EQ(fm.compute(nan_state, buf), DecideStatus::kNonFiniteState);
  EXPECT_EQ(fm.compute(inf_state, buf), DecideStatus::kNonFiniteState);
  EXPECT_EQ(fm.compute(bad_phase, buf), DecideStatus::kBadDiscreteValue);
  EXPECT_EQ(fm.compute(big_phase, buf), DecideStatus::kBadDiscreteValue);
  EXPECT_EQ(fm.compute(short_state, buf), DecideStatus::kWrongStateSize);
  SparseFeatures too_small;
  const double ok[] = {0, 0, 0, 0};
  EXPECT_EQ(fm.compute(ok, too_small), DecideStatus::kWorkspaceMismatch);
  EXPECT_STREQ(to_string(DecideStatus::kNonFiniteState), "state value is NaN or infinite");
}

TEST(FeatureMapTest, OutOfRangeValuesAreClampedToTheRange) {
  Model m = make_paper_model(Decomposition::kDecentralized, "triangular");
  FeatureMap fm(m.state, m.basis, test::build_plugin("triangular"));
  auto a = fm.make_buffers();
  auto b = fm.make_buffers();
  const double outside[] = {-10.0, 95.0, 300.0, 1.0};
  const double clamped[] = {0.0, 70.0, 90.0, 1.0};
  ASSERT_EQ(fm.compute(outside, a), DecideStatus::kOk);
  ASSERT_EQ(fm.compute(clamped, b), DecideStatus::kOk);
  ASSERT_EQ(a.count, b.count);
  for (std::size_t f = 0; f < a.count; ++f) {
    EXPECT_EQ(a.index[f], b.index[f]);
    EXPECT_EQ(a.value[f], b.value[f]);
  }
}

}  // namespace
}  // namespace fsrl
