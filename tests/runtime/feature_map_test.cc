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
#include <cstring>
#include <map>
#include <random>

#include "fsrl/model_tools/model_builder.h"
#include "fsrl/policy.h"
#include "fsrl/q_kernel.h"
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
                                         "triangular", "box"));

// The box plugin is a table: each state activates the core nearest to it, with value 1 (hand
// computed on an 11 x 5 grid of unit spacing, the first dimension varying slowest); half way
// between two cores both are active with 1/2 each; a state outside the range is clamped to it.
TEST(FeatureMapTest, TheBoxKernelIsATableOverTheNearestCentre) {
  const std::vector<StateDim> state = {{"x", "m", StateDim::Kind::kContinuous, 0.0, 10.0, 11},
                                       {"y", "m", StateDim::Kind::kContinuous, -2.0, 2.0, 5}};
  for (const bool normalised : {true, false}) {
    FeatureMap fm(state, BasisSpec{"box", 0.5, 3.0, normalised}, test::build_plugin("box"));
    EXPECT_EQ(fm.num_features(), 55u);
    EXPECT_EQ(fm.max_active(), 4u);  // a window of 2 cores per dimension, one of them 0 but at a midpoint
    auto buf = fm.make_buffers();
    auto active = [&](std::vector<double> s) {
      EXPECT_EQ(fm.compute(s, buf), DecideStatus::kOk);
      std::map<std::uint32_t, float> on;
      for (std::size_t f = 0; f < buf.count; ++f) {
        if (buf.value[f] != 0.0f) on[buf.index[f]] = buf.value[f];
      }
      return on;
    };
    using On = std::map<std::uint32_t, float>;
    EXPECT_EQ(active({3.4, -0.6}), (On{{3 * 5 + 1, 1.0f}}));
    EXPECT_EQ(active({0.0, -2.0}), (On{{0, 1.0f}}));
    EXPECT_EQ(active({9.6, 1.6}), (On{{10 * 5 + 4, 1.0f}}));
    EXPECT_EQ(active({12.0, 5.0}), (On{{10 * 5 + 4, 1.0f}}));  // clamped
    const float half = normalised ? 0.5f : 1.0f;
    EXPECT_EQ(active({3.5, 0.0}), (On{{3 * 5 + 2, half}, {4 * 5 + 2, half}}));
  }
}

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

// The values a decision refuses, as an attacker would send them, and which flaw a state with
// several is refused for: the first in the state's order. Both of the map's paths: the paper's
// layout (three windows of 3, unrolled) and a layout with the discrete dimension first and
// two continuous ones (the generic loops).
TEST(FeatureMapTest, HostileValuesAreRefusedForTheFirstFlawInTheStatesOrder) {
  auto plugin = test::build_plugin("epanechnikov");
  const BasisSpec basis{"epanechnikov", 0.5, 3.0, true};
  Model paper = make_paper_model(Decomposition::kDecentralized, "epanechnikov");
  const FeatureMap unrolled(paper.state, basis, plugin);
  const StateDim phase{"phase", "", StateDim::Kind::kDiscrete, 0, 2, 3};
  const StateDim a{"a", "m", StateDim::Kind::kContinuous, -1, 1, 5};
  const StateDim b{"b", "m", StateDim::Kind::kContinuous, 0, 10, 11};
  const FeatureMap generic({phase, a, b}, basis, plugin);
  auto ub = unrolled.make_buffers();
  auto gb = generic.make_buffers();
  auto paper_with = [](double phase_value) { return std::vector<double>{400, 0, 0, phase_value}; };
  auto generic_with = [](double phase_value) { return std::vector<double>{phase_value, 0, 5}; };
  // Discrete values: accepted where they are one of the values (-0 is 0), else refused.
  for (double v : {0.0, -0.0, 1.0}) {
    EXPECT_EQ(unrolled.compute(paper_with(v), ub), DecideStatus::kOk) << v;
    EXPECT_EQ(generic.compute(generic_with(v), gb), DecideStatus::kOk) << v;
  }
  EXPECT_EQ(generic.compute(generic_with(2.0), gb), DecideStatus::kOk);
  for (double v : {2.0, 0.5, -1e-300, 1e-300, -1.0, 1e19, -1e19, 9.3e18, 1e300, -1e300, 0x1p63}) {
    EXPECT_EQ(unrolled.compute(paper_with(v), ub), DecideStatus::kBadDiscreteValue) << v;
    if (v != 2.0) {
      EXPECT_EQ(generic.compute(generic_with(v), gb), DecideStatus::kBadDiscreteValue) << v;
    }
  }
  for (double v : {NAN, INFINITY, -INFINITY}) {
    EXPECT_EQ(unrolled.compute(paper_with(v), ub), DecideStatus::kNonFiniteState) << v;
    EXPECT_EQ(generic.compute(generic_with(v), gb), DecideStatus::kNonFiniteState) << v;
  }
  // Several flaws: the first one names the status.
  EXPECT_EQ(generic.compute(std::vector<double>{0.5, NAN, 5}, gb), DecideStatus::kBadDiscreteValue);
  EXPECT_EQ(generic.compute(std::vector<double>{NAN, 0, 5}, gb), DecideStatus::kNonFiniteState);
  EXPECT_EQ(generic.compute(std::vector<double>{1e300, 0, INFINITY}, gb), DecideStatus::kBadDiscreteValue);
  EXPECT_EQ(unrolled.compute(std::vector<double>{NAN, 0, 0, 0.5}, ub), DecideStatus::kNonFiniteState);
  EXPECT_EQ(unrolled.compute(std::vector<double>{0, 0, INFINITY, 7}, ub), DecideStatus::kNonFiniteState);
  // Out-of-range continuous values are clamped, not refused, however extreme.
  for (double v : {1e308, -1e308, 4.9e-324, -4.9e-324}) {
    EXPECT_EQ(unrolled.compute(std::vector<double>{v, v, v, 1}, ub), DecideStatus::kOk) << v;
    EXPECT_EQ(generic.compute(std::vector<double>{1, v, v}, gb), DecideStatus::kOk) << v;
  }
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

// The features of `s` as the header documents them, computed here one by one: per continuous
// dimension the window of cores from the lowest k with pos - k < radius (moved down where it
// would run past the last core), the kernel at pos - k through the plugin, the window's sum in
// double; the value of a feature is the float product (1 / product of the sums) x k_1 x k_2 ...
// in the dimensions' order, the first dimension varying slowest.
void expect_documented_features(const std::vector<StateDim>& state, const BasisSpec& basis,
                                std::span<const double> s, const SparseFeatures& got,
                                const std::string& what) {
  const auto plugin = test::build_plugin(basis.kernel);
  const fsrl_basis_shape shape{basis.sigma, basis.width};
  const double radius = plugin->support_radius(shape);
  std::vector<std::uint32_t> index{0};
  std::vector<float> value{1.0f};
  std::vector<std::vector<float>> kernel_values;
  double product_of_sums = 1.0;
  std::size_t stride = 1;
  std::vector<std::size_t> strides(state.size());
  for (std::size_t i = state.size(); i-- > 0;) {
    strides[i] = stride;
    stride *= static_cast<std::size_t>(state[i].count);
  }
  std::uint32_t base = 0;
  for (std::size_t i = 0; i < state.size(); ++i) {
    const StateDim& d = state[i];
    if (d.kind == StateDim::Kind::kDiscrete) {
      base += static_cast<std::uint32_t>(s[i] * static_cast<double>(strides[i]));
      continue;
    }
    const double pos = (std::clamp(s[i], d.min, d.max) - d.min) * (1.0 / d.spacing());
    const int window = std::isfinite(radius) ? std::min(d.count, static_cast<int>(std::ceil(2.0 * radius))) : d.count;
    int k0 = 0;
    if (std::isfinite(radius)) {
      while (!(pos - k0 < radius)) ++k0;
      k0 = std::min(k0, d.count - window);
    }
    double sum = 0.0;
    std::vector<float> k(static_cast<std::size_t>(window));
    for (int t = 0; t < window; ++t) {
      const double x = pos - static_cast<double>(k0 + t);
      double kv = 0.0;
      plugin->evaluate(shape, &x, &kv, 1);
      sum += kv;
      k[static_cast<std::size_t>(t)] = static_cast<float>(kv);
    }
    product_of_sums *= sum;
    std::vector<std::uint32_t> next_index;
    std::vector<float> next_value;
    for (std::size_t f = 0; f < index.size(); ++f) {
      for (int t = 0; t < window; ++t) {
        next_index.push_back(index[f] + static_cast<std::uint32_t>(static_cast<std::size_t>(k0 + t) * strides[i]));
        next_value.push_back(value[f]);
      }
    }
    index = std::move(next_index);
    value = std::move(next_value);
    kernel_values.push_back(std::move(k));
  }
  ASSERT_EQ(got.count, index.size()) << what;
  for (std::size_t f = 0; f < index.size(); ++f) {
    // Decompose f into the window offsets, the last continuous dimension fastest.
    std::vector<std::size_t> t(kernel_values.size());
    std::size_t rest = f;
    for (std::size_t c = kernel_values.size(); c-- > 0;) {
      t[c] = rest % kernel_values[c].size();
      rest /= kernel_values[c].size();
    }
    float v = basis.normalised ? static_cast<float>(1.0 / product_of_sums) : 1.0f;
    for (std::size_t c = 0; c < kernel_values.size(); ++c) v = v * kernel_values[c][t[c]];
    EXPECT_EQ(got.index[f], base + index[f]) << what << " feature " << f;
    EXPECT_EQ(got.value[f], v) << what << " feature " << f;  // the same bits
  }
}

// Calls f(map, state, basis, states, what) for a map of each of `kernels` at widths 3 and 4, normalised or
// not, over each layout that the unrolled form (the paper's, and with the discrete dimension
// first) or the general loop (the others) serves; `states` holds rows of random states and, per
// dimension, its centres, support edges, first core and values outside its range.
template <class F>
void for_each_map(std::initializer_list<const char*> kernels, F f) {
  const Model paper = make_paper_model(Decomposition::kDecentralized, "epanechnikov");
  const StateDim phase = paper.state[3];
  const std::vector<std::pair<std::string, std::vector<StateDim>>> layouts = {
      {"paper", paper.state},
      {"phase first", {phase, paper.state[0], paper.state[1], paper.state[2]}},
      {"four continuous", {paper.state[0], paper.state[1], paper.state[2],
                           StateDim{"v", "", StateDim::Kind::kContinuous, -1.0, 1.0, 6}}},
      {"phase in the middle", {paper.state[0], phase, paper.state[2]}},
      {"one continuous", {phase, paper.state[1]}},
  };
  for (const char* kernel : kernels) {
    for (const double width : {3.0, 4.0}) {
      for (const bool normalised : {true, false}) {
        const BasisSpec basis{kernel, 0.5, width, normalised};
        for (const auto& [name, state] : layouts) {
          Model m;
          m.state = state;
          auto states = random_states(m, 60, 11);
          for (const double at : {0.0, 1.0, 1.5, 2.0, 0.25, -3.0, 1000.0}) {
            for (const StateDim& d : state) {
              states.push_back(d.kind == StateDim::Kind::kDiscrete ? 1.0 : d.min + at * d.spacing());
            }
          }
          f(FeatureMap(state, basis, test::build_plugin(kernel)), state, basis, states,
            name + ", " + kernel + ", width " + std::to_string(width) + (normalised ? ", normalised" : ""));
        }
      }
    }
  }
}

// compute() unrolls the paper's layout (three continuous dimensions with windows of 3) and runs
// a general loop for every other: both give the documented features bit for bit.
TEST(FeatureMapTest, FeaturesAreTheDocumentedProductsOnEveryLayout) {
  for_each_map({"epanechnikov", "gaussian3sigma", "triangular"},
               [](const FeatureMap& fm, const std::vector<StateDim>& state, const BasisSpec& basis,
                  const std::vector<double>& states, const std::string& what) {
    const std::size_t dims = fm.num_dims();
    auto buf = fm.make_buffers();
    for (std::size_t r = 0; r < states.size() / dims; ++r) {
      const std::span<const double> s{states.data() + r * dims, dims};
      ASSERT_EQ(fm.compute(s, buf), DecideStatus::kOk);
      expect_documented_features(state, basis, s, buf, what + ", state " + std::to_string(r));
    }
  });
}

// compute_q() takes the one-pass form for three windows of 3 and a row stride of 16 to 64 and
// compute() + accumulate_q() for everything else: either way its features and Q-values are
// those two calls' bit for bit, and a refused state leaves q as it was.
TEST(FeatureMapTest, ComputeQIsComputeThenAccumulateBitForBit) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> weight(-1.0f, 1.0f);
  for_each_map({"epanechnikov", "gaussian3sigma", "triangular", "gaussian"},
               [&](const FeatureMap& fm, const std::vector<StateDim>&, const BasisSpec&,
                   const std::vector<double>& states, const std::string& map) {
    const std::size_t dims = fm.num_dims();
    auto got = fm.make_buffers();
    auto want = fm.make_buffers();
    for (const std::size_t stride : {16, 32, 48, 64, 80}) {
      // Whole rows of random weights, and a zero weight in every row (a zero feature times a
      // negative weight is -0, which a sum must keep as C would).
      std::vector<float> w(fm.num_features() * stride);
      for (float& x : w) x = weight(rng);
      for (std::size_t r = 0; r < fm.num_features(); ++r) w[r * stride] = 0.0f;
      const std::string what = map + ", stride " + std::to_string(stride);
      std::vector<float> q(stride), q_want(stride);
      for (std::size_t r = 0; r < states.size() / dims; ++r) {
        const std::span<const double> s{states.data() + r * dims, dims};
        ASSERT_EQ(fm.compute_q(s, got, w.data(), stride, q.data()), DecideStatus::kOk) << what;
        ASSERT_EQ(fm.compute(s, want), DecideStatus::kOk) << what;
        accumulate_q(want, w.data(), stride, q_want.data());
        ASSERT_EQ(got.count, want.count) << what;
        for (std::size_t f = 0; f < want.count; ++f) {
          EXPECT_EQ(got.index[f], want.index[f]) << what << " state " << r << " feature " << f;
          EXPECT_EQ(std::memcmp(&got.value[f], &want.value[f], sizeof(float)), 0)
              << what << " state " << r << " feature " << f;
        }
        EXPECT_EQ(std::memcmp(q.data(), q_want.data(), stride * sizeof(float)), 0) << what << " state " << r;
      }
      // Refused: the status compute() gives, q untouched.
      std::vector<double> bad(states.begin(), states.begin() + static_cast<std::ptrdiff_t>(dims));
      bad[dims - 1] = NAN;
      std::fill(q.begin(), q.end(), 7.0f);
      EXPECT_EQ(fm.compute_q(bad, got, w.data(), stride, q.data()), DecideStatus::kNonFiniteState) << what;
      EXPECT_EQ(fm.compute_q(std::span<const double>(bad).first(1), got, w.data(), stride, q.data()),
                DecideStatus::kWrongStateSize) << what;
      EXPECT_THAT(q, testing::Each(7.0f)) << what;
    }
  });
}

}  // namespace
}  // namespace fsrl
