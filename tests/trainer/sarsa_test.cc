// Sarsa(lambda) on hand-checkable cases (fsrl/learning/sarsa.h). Lua-free: fsrl_learning_tests.
#include "fsrl/learning/sarsa.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "test_util.h"

namespace fsrl::trainer {
namespace {

// One continuous dimension with 3 cores on [0, 2] and a triangular kernel of width 2 spacings:
// a state on a core activates that core alone with value 1.
using Traces = LearningParams::Traces;

LearningProblem tiny(bool centralized = false, Traces traces = Traces::kReplacing) {
  LearningProblem s;
  s.state = {{"x", "", StateDim::Kind::kContinuous, 0, 2, 3}};
  s.basis = {"triangular", 0.5, 2.0, true};
  s.centralized = centralized;
  s.actions = {{"a", "", {0, 1}, 1.0, {}}, {"b", "", {10, 20, 30}, 0.5, {}}};
  s.learning.alpha = 0.5;
  s.learning.gamma = 0.9;
  s.learning.lambda = 0.5;
  s.learning.trace_cutoff = 0.1;
  s.learning.traces = traces;
  return s;
}

std::shared_ptr<const BasisPlugin> triangular() { return test::build_plugin("triangular"); }

// The same reward for both agents of tiny().
std::array<double, 2> both(double r) { return {r, r}; }

TEST(LearnerTest, DecentralizedLayoutAndCommands) {
  Learner l(tiny(), triangular());
  EXPECT_EQ(l.num_agents(), 2u);
  EXPECT_EQ(l.row_stride(), 16u);  // 2 + 3 actions padded to 16
  EXPECT_EQ(l.weights().size(), 3u * 16u);
  auto step = l.make_step();
  step.actions = {1, 2};
  std::vector<double> cmd(2);
  l.command(step, cmd);
  EXPECT_EQ(cmd, (std::vector<double>{1.0, 15.0}));  // 30 * 0.5 to SI
}

TEST(LearnerTest, CentralizedJointActionsAreTheProduct) {
  Learner l(tiny(true), triangular());
  EXPECT_EQ(l.num_agents(), 1u);
  const Model m = l.model();
  ASSERT_EQ(m.agents[0].num_actions(), 6u);
  EXPECT_EQ(m.agents[0].action_values,
            (std::vector<double>{0, 10, 0, 20, 0, 30, 1, 10, 1, 20, 1, 30}));
}

// Softmax by hand: agent b of tiny() on x = 0 (core 0 alone, value 1) with Q = (0, 1, 2) picks
// its actions with probabilities exp(Q - 2) / (e^-2 + e^-1 + 1) = 0.0900, 0.2447, 0.6652 at
// T = 1; almost always the best at T = 0.01; almost uniformly at T = 1e6.
TEST(LearnerTest, SoftmaxDrawsActionsWithTheBoltzmannProbabilities) {
  LearningProblem p = tiny();
  p.learning.selection = LearningParams::Selection::kSoftmax;
  Learner l(p, triangular());
  for (int a = 0; a < 3; ++a) l.weights()[static_cast<std::size_t>(2 + a)] = static_cast<float>(a);
  auto step = l.make_step();
  const double x[] = {0.0};
  l.evaluate(x, step);
  ASSERT_EQ(std::vector<float>(l.q_values(step, 1).begin(), l.q_values(step, 1).end()),
            (std::vector<float>{0, 1, 2}));
  Rng rng(17);
  double a_first = 0;  // agent a: its two Q-values tie (0), so each half the time
  auto frequencies = [&](double temperature) {
    std::array<double, 3> f{};
    constexpr int kDraws = 200000;
    a_first = 0;
    for (int i = 0; i < kDraws; ++i) {
      l.choose_softmax(step, temperature, rng);
      f[static_cast<std::size_t>(step.actions[1])] += 1.0 / kDraws;
      a_first += step.actions[0] == 0 ? 1.0 / kDraws : 0.0;
    }
    return f;
  };
  const double z = std::exp(-2.0) + std::exp(-1.0) + 1.0;
  const auto at1 = frequencies(1.0);
  EXPECT_NEAR(at1[0], std::exp(-2.0) / z, 0.004);  // 0.0900; 4 standard errors of 200,000 draws
  EXPECT_NEAR(at1[1], std::exp(-1.0) / z, 0.004);  // 0.2447
  EXPECT_NEAR(at1[2], 1.0 / z, 0.004);             // 0.6652
  EXPECT_NEAR(a_first, 0.5, 0.005);
  EXPECT_GT(frequencies(0.01)[2], 0.9999);
  for (const double f : frequencies(1e6)) EXPECT_NEAR(f, 1.0 / 3.0, 0.005);
}

// choose_softmax records the probability of each action it draws: exp((Q(a) - max Q) / T) / sum.
TEST(LearnerTest, SoftmaxRecordsTheProbabilityOfTheActionDrawn) {
  LearningProblem p = tiny();
  p.learning.selection = LearningParams::Selection::kSoftmax;
  Learner l(p, triangular());
  for (int a = 0; a < 3; ++a) l.weights()[static_cast<std::size_t>(2 + a)] = static_cast<float>(a);
  auto step = l.make_step();
  EXPECT_EQ(step.probabilities, (std::vector<double>{1.0, 1.0}));
  l.evaluate(std::vector<double>{0.0}, step);
  Rng rng(5);
  const double z = std::exp(-2.0) + std::exp(-1.0) + 1.0;
  std::array<bool, 3> seen{};
  for (int i = 0; i < 200; ++i) {
    l.choose_softmax(step, 1.0, rng);
    EXPECT_DOUBLE_EQ(step.probabilities[0], 0.5);  // agent a's two Q-values tie
    const auto b = static_cast<std::size_t>(step.actions[1]);
    EXPECT_NEAR(step.probabilities[1], std::exp(static_cast<double>(b) - 2.0) / z, 1e-12);
    seen[b] = true;
  }
  EXPECT_EQ(seen, (std::array<bool, 3>{true, true, true}));
}

// Frequency-adjusted coordination (the dribbling prototype's MAapproach 1, Episode.m at e52059d):
// every agent's step is alpha * clamp(1 - min_k p_k, 1e-3, 1), the p_k those of the actions
// updated; independent learners take alpha whatever the probabilities.
TEST(LearnerTest, FrequencyAdjustedStepsByHand) {
  LearningProblem p = tiny();
  p.learning.selection = LearningParams::Selection::kSoftmax;
  p.learning.coordination = LearningParams::Coordination::kFrequencyAdjusted;
  const auto step_taken = [&](LearningParams::Coordination c, std::vector<double> probabilities) {
    p.learning.coordination = c;
    Learner l(p, triangular());
    auto s = l.make_step();
    l.evaluate(std::vector<double>{0.0}, s);  // core 0 alone, every Q 0
    s.actions = {1, 2};
    s.probabilities = std::move(probabilities);
    l.begin_episode();
    l.update(s, std::array<double, 2>{2.0, -4.0}, nullptr);  // delta_a = 2, delta_b = -4
    EXPECT_FLOAT_EQ(l.weights()[0 * 16 + 2 + 2] / l.weights()[0 * 16 + 1], -2.0f);  // one factor for both
    return static_cast<double>(l.weights()[0 * 16 + 1]) / (0.5 * 2.0);           // the factor of alpha
  };
  using C = LearningParams::Coordination;
  EXPECT_NEAR(step_taken(C::kFrequencyAdjusted, {0.5, 0.2}), 0.8, 1e-6);  // 1 - min(0.5, 0.2)
  EXPECT_NEAR(step_taken(C::kFrequencyAdjusted, {0.9, 0.95}), 0.1, 1e-6);
  EXPECT_NEAR(step_taken(C::kFrequencyAdjusted, {1.0, 0.99999}), 1e-3, 1e-9);  // the floor
  EXPECT_NEAR(step_taken(C::kFrequencyAdjusted, {0.0, 0.0}), 1.0, 1e-6);
  EXPECT_NEAR(step_taken(C::kIndependent, {0.9, 0.95}), 1.0, 1e-6);
  // As a learner draws them: at T = 0.01 agent a's tie keeps p_a = 0.5, so the step is halved.
  p.learning.coordination = C::kFrequencyAdjusted;
  Learner l(p, triangular());
  for (int a = 0; a < 3; ++a) l.weights()[static_cast<std::size_t>(2 + a)] = static_cast<float>(a);
  auto s = l.make_step();
  l.evaluate(std::vector<double>{0.0}, s);
  Rng rng(3);
  l.choose_softmax(s, 0.01, rng);
  ASSERT_EQ(s.actions[1], 2);
  l.begin_episode();
  const float before = l.weights()[static_cast<std::size_t>(s.actions[0])];
  l.update(s, std::array<double, 2>{1.0, 2.0}, nullptr);
  EXPECT_FLOAT_EQ(l.weights()[static_cast<std::size_t>(s.actions[0])] - before, 0.5f * 0.5f * 1.0f);
  // No coordination without softmax's probabilities.
  p.learning.selection = LearningParams::Selection::kEpsilonGreedy;
  EXPECT_THAT([&] { validate(p.learning); },
              testing::ThrowsMessage<Error>(testing::HasSubstr("give selection = \"softmax\"")));
}

// initial_q (the prototypes' Q_INIT): every weight of every agent starts there, the padding
// columns of the fused rows at 0; Q of a state on a core is that value, and the first update
// learns from it.
TEST(LearnerTest, InitialQByHand) {
  LearningProblem p = tiny();
  p.learning.initial_q = -5;
  Learner l(p, triangular());
  for (std::size_t f = 0; f < 3; ++f) {
    for (std::size_t c = 0; c < 16; ++c) EXPECT_EQ(l.weights()[f * 16 + c], c < 5 ? -5.0f : 0.0f) << f << ", " << c;
  }
  auto s = l.make_step();
  l.evaluate(std::vector<double>{1.0}, s);  // core 1 alone
  for (std::size_t k = 0; k < 2; ++k) {
    for (const float q : l.q_values(s, k)) EXPECT_EQ(q, -5.0f);
  }
  s.actions = {0, 1};
  l.begin_episode();
  l.update(s, both(1.0), nullptr);
  // delta = 1 - (-5) = 6: w(core 1, a's action 0) = -5 + 0.5 * 6; b's action 1 likewise
  EXPECT_FLOAT_EQ(l.weights()[1 * 16 + 0], -2.0f);
  EXPECT_FLOAT_EQ(l.weights()[1 * 16 + 2 + 1], -2.0f);
  EXPECT_FLOAT_EQ(l.weights()[1 * 16 + 1], -5.0f);
  EXPECT_EQ(l.model().agents[0].weights, (std::vector<float>{-5, -5, -2, -5, -5, -5}));
  for (const double bad : {std::nan(""), 1e10, -HUGE_VAL}) {
    p.learning.initial_q = bad;
    EXPECT_THAT([&] { validate(p.learning); },
                testing::ThrowsMessage<Error>(testing::HasSubstr("initial_q must be a finite number within +-1e9")));
  }
}

// The authors' schedule (Dribbling2d.m at e52059d): tau_k = tau_0 exp(-k ln(20) decay / episodes),
// T = 1 + tau_k; with tau_0 = 70 and their decay 6 over 2,000 episodes, T = 71 at the start and
// 1 + 70 x 0.05 = 4.5 after a sixth of the episodes.
TEST(LearnerTest, SoftmaxTemperatureFollowsTheSchedule) {
  LearningParams p;
  p.selection = LearningParams::Selection::kSoftmax;
  p.temperature = 70;
  p.decay = std::log(20.0) * 6;
  EXPECT_DOUBLE_EQ(softmax_temperature(p, 0, 2000), 71.0);
  EXPECT_NEAR(softmax_temperature(p, 2000, 12000), 4.5, 1e-12);
  p.exploration = LearningParams::Exploration::kGeometric;
  p.epsilon_factor = 0.5;
  EXPECT_DOUBLE_EQ(softmax_temperature(p, 3, 100), 1.0 + 70.0 / 8.0);
  p.temperature_floor = 0;
  EXPECT_THAT([&] { validate(p); }, testing::ThrowsMessage<Error>(testing::HasSubstr("temperature_floor must be")));
  p.temperature_floor = 1;
  p.temperature = -1;
  EXPECT_THAT([&] { validate(p); }, testing::ThrowsMessage<Error>(testing::HasSubstr("temperature must be")));
}

TEST(LearnerTest, OneUpdateByHand) {
  Learner l(tiny(), triangular());
  auto s = l.make_step(), n = l.make_step();
  l.evaluate(std::vector<double>{0.0}, s);  // core 0 alone
  s.actions = {1, 2};
  l.evaluate(std::vector<double>{1.0}, n);  // core 1 alone
  n.actions = {0, 0};
  l.weights()[1 * 16 + 0] = 4.0f;  // Q_a(core 1, action 0) = 4
  l.evaluate(std::vector<double>{1.0}, n);
  l.begin_episode();
  l.update(s, both(-1.0), &n);
  // agent a: delta = -1 + 0.9 * 4 - 0 = 2.6; w(core 0, action 1) += 0.5 * 2.6 * 1
  EXPECT_FLOAT_EQ(l.weights()[0 * 16 + 1], 1.3f);
  // agent b: delta = -1 + 0.9 * 0 = -1; w(core 0, action 2 of b at offset 2) += -0.5
  EXPECT_FLOAT_EQ(l.weights()[0 * 16 + 2 + 2], -0.5f);
  EXPECT_EQ(l.trace_size(), 2u);
  // A terminal update from n: traces decay by 0.45 (kept above the cut-off 0.1), n's added.
  l.update(n, both(1.0), nullptr);
  EXPECT_EQ(l.trace_size(), 4u);
  // agent a: Q(n, 0) = 4, delta = 1 - 4 = -3: w(core 1, 0) = 4 - 1.5; w(core 0, 1) -= 1.5 * 0.45
  EXPECT_FLOAT_EQ(l.weights()[1 * 16 + 0], 2.5f);
  EXPECT_FLOAT_EQ(l.weights()[0 * 16 + 1], 1.3f - 0.5f * 3.0f * 0.45f);
  // Two more decays (0.45^3 < 0.1) drop the first step's traces.
  l.update(n, both(0.0), nullptr);
  l.update(n, both(0.0), nullptr);
  EXPECT_EQ(l.trace_size(), 2u);
  l.begin_episode();
  EXPECT_EQ(l.trace_size(), 0u);
}

// Two dimensions, x and y, each as tiny()'s x; agent a observes x alone, agent b y alone: a view
// each, with weights of their own (a's block first, then b's).
LearningProblem own_axes() {
  LearningProblem s = tiny();
  s.state.push_back({"y", "", StateDim::Kind::kContinuous, 0, 2, 3});
  s.actions[0].observes = {"x"};
  s.actions[1].observes = {"y"};
  return s;
}

TEST(LearnerTest, AgentsThatObserveTheirOwnAxisByHand) {
  Learner l(own_axes(), triangular());
  ASSERT_EQ(l.num_views(), 2u);
  EXPECT_EQ(l.row_stride(0), 16u);
  EXPECT_EQ(l.row_stride(1), 16u);
  EXPECT_EQ(l.weight_base(1), 3u * 16u);
  EXPECT_EQ(l.weights().size(), 2u * 3u * 16u);
  auto s = l.make_step(), n = l.make_step();
  l.evaluate(std::vector<double>{0.0, 2.0}, s);  // a: x core 0; b: y core 2
  s.actions = {1, 2};
  l.weights()[1 * 16 + 0] = 4.0f;       // Q_a(x core 1, action 0) = 4
  l.weights()[48 + 1 * 16 + 0] = 2.0f;  // Q_b(y core 1, action 0) = 2
  l.evaluate(std::vector<double>{1.0, 1.0}, n);
  n.actions = {0, 0};
  EXPECT_EQ(l.q_values(n, 0)[0], 4.0f);
  EXPECT_EQ(l.q_values(n, 1)[0], 2.0f);
  l.begin_episode();
  const std::array<double, 2> rewards = {-1.0, 0.0};
  l.update(s, rewards, &n);
  // a: delta = -1 + 0.9 * 4 - 0 = 2.6, w_a(x core 0, action 1) = 0.5 * 2.6
  EXPECT_FLOAT_EQ(l.weights()[0 * 16 + 1], 1.3f);
  // b: delta = 0 + 0.9 * 2 - 0 = 1.8, w_b(y core 2, action 2) = 0.5 * 1.8, in b's block
  EXPECT_FLOAT_EQ(l.weights()[48 + 2 * 16 + 2], 0.9f);
  float others = 0;
  for (float w : l.weights()) others += std::abs(w);
  EXPECT_FLOAT_EQ(others, 4.0f + 2.0f + 1.3f + 0.9f);  // nothing else moved
  // The model: each agent over its own dimension (format v2).
  const Model m = l.model();
  EXPECT_EQ(m.schema_version(), 2);
  EXPECT_EQ(m.agents[0].observes, (std::vector<std::size_t>{0}));
  EXPECT_EQ(m.agents[1].observes, (std::vector<std::size_t>{1}));
  ASSERT_EQ(m.agents[0].weights.size(), 3u * 2u);
  ASSERT_EQ(m.agents[1].weights.size(), 3u * 3u);
  EXPECT_FLOAT_EQ(m.agents[0].weights[0 * 2 + 1], 1.3f);
  EXPECT_FLOAT_EQ(m.agents[1].weights[2 * 3 + 2], 0.9f);
  EXPECT_NO_THROW(m.validate());
  // A state the runtime refuses is refused here too, whichever view would meet the flaw.
  EXPECT_THAT([&] { l.evaluate(std::vector<double>{0.0, NAN}, n); },
              testing::ThrowsMessage<Error>(testing::HasSubstr("the runtime refuses the state")));
  EXPECT_THAT([&] { l.evaluate(std::vector<double>{0.0}, n); },
              testing::ThrowsMessage<Error>(testing::HasSubstr("wrong number of values")));
}

TEST(LearnerTest, ObservedDimensionsMustBeTheStatesInItsOrder) {
  LearningProblem unknown = own_axes();
  unknown.actions[0].observes = {"z"};
  EXPECT_THAT([&] { Learner(unknown, triangular()); },
              testing::ThrowsMessage<Error>(testing::HasSubstr(
                  "agent 'a' observes 'z', which is not a state dimension")));
  LearningProblem order = own_axes();
  order.actions[0].observes = {"y", "x"};
  EXPECT_THAT([&] { Learner(order, triangular()); },
              testing::ThrowsMessage<Error>(testing::HasSubstr("agent 'a' observes 'x' out of the state's order")));
  LearningProblem all = own_axes();
  all.actions[0].observes = {"x", "y"};  // everything: the shared view
  all.actions[1].observes = {};
  EXPECT_EQ(Learner(all, triangular()).num_views(), 1u);
}

// 64 one-action agents on the largest subsets of 8 dimensions of 8 cores: their views' padded
// rows would take 2.5 GiB, refused before anything is allocated from them.
TEST(LearnerTest, ViewsThatWouldPadBeyondTheLimitAreRefused) {
  LearningProblem p;
  for (int i = 0; i < 8; ++i) p.state.push_back({"d" + std::to_string(i), "", StateDim::Kind::kContinuous, 0, 1, 8});
  p.basis = {"triangular", 0.5, 2.0, true};
  std::vector<std::vector<std::string>> subsets = {{}};
  for (int drop = 1; drop <= 3; ++drop) {
    std::vector<bool> gone(8, false);
    std::fill(gone.begin(), gone.begin() + drop, true);  // every combination, in lexicographic order
    do {
      std::vector<std::string> seen;
      for (int i = 0; i < 8; ++i) {
        if (!gone[static_cast<std::size_t>(i)]) seen.push_back("d" + std::to_string(i));
      }
      subsets.push_back(seen);
    } while (std::prev_permutation(gone.begin(), gone.end()));
  }
  subsets.resize(64);
  for (std::size_t k = 0; k < 64; ++k) {
    p.actions.push_back({"a" + std::to_string(k), "", {0}, 1.0, subsets[k]});
  }
  EXPECT_THAT([&] { Learner(p, triangular()); },
              testing::ThrowsMessage<Error>(testing::HasSubstr(
                  "the agents' views would take 668467200 weights with each view's rows padded to "
                  "16, more than the limit of 536870912")));
}

TEST(LearnerTest, ReplacingAndAccumulatingTraces) {
  for (const bool accumulating : {false, true}) {
    Learner l(tiny(false, accumulating ? Traces::kAccumulating : Traces::kReplacing), triangular());
    auto s = l.make_step();
    l.evaluate(std::vector<double>{0.0}, s);
    s.actions = {0, 0};
    l.begin_episode();
    l.update(s, both(1.0), &s);  // trace 1
    const float w1 = l.weights()[0];
    l.evaluate(std::vector<double>{0.0}, s);  // the next state's Q with the new weights
    l.update(s, both(1.0), &s);  // trace 0.45 + 1 (accumulating) or max(0.45, 1) = 1 (replacing)
    const float delta = 1.0f + 0.9f * w1 - w1;
    const float e = accumulating ? 1.45f : 1.0f;
    EXPECT_NEAR(l.weights()[0], w1 + 0.5f * delta * e, 1e-6) << accumulating;
  }
}

// True online Sarsa(lambda) (van Seijen et al. 2016, Algorithm 2) by hand: alpha 0.5, gamma 0.9,
// lambda 0.5, a state that activates core 0 alone (x = 1), the same state twice.
TEST(LearnerTest, TrueOnlineByHand) {
  Learner l(tiny(false, Traces::kTrueOnline), triangular());
  auto s = l.make_step();
  l.evaluate(std::vector<double>{0.0}, s);
  s.actions = {0, 0};
  l.begin_episode();
  // Q = 0, Q' = 0, delta = 1; e = 0 + (1 - 0) x = 1; w += 0.5 (1 + 0 - 0) 1 - 0 = 0.5.
  l.update(s, both(1.0), &s);
  EXPECT_FLOAT_EQ(l.weights()[0], 0.5f);
  EXPECT_FLOAT_EQ(l.weights()[2], 0.5f);  // agent b, its action 0: the same reward and features
  l.evaluate(std::vector<double>{0.0}, s);
  // Q = 0.5, Q' = 0.5, Q_old = 0 (the last Q'); delta = 1 + 0.9 * 0.5 - 0.5 = 0.95;
  // e.x = 1: e = 0.45 * 1 + (1 - 0.5 * 0.45 * 1) * 1 = 1.225;
  // w = 0.5 + 0.5 (0.95 + 0.5 - 0) 1.225 - 0.5 (0.5 - 0) 1 = 1.138125.
  l.update(s, both(1.0), &s);
  EXPECT_FLOAT_EQ(l.weights()[0], 1.138125f);
  EXPECT_FLOAT_EQ(l.weights()[2], 1.138125f);
  l.evaluate(std::vector<double>{0.0}, s);
  // A terminal: Q = 1.138125, Q' = 0, Q_old = 0.5; delta = 1 - 1.138125 = -0.138125;
  // e = 0.45 * 1.225 + (1 - 0.225 * 1.225) = 1.275625;
  // w += 0.5 (-0.138125 + 1.138125 - 0.5) 1.275625 - 0.5 (1.138125 - 0.5).
  l.update(s, both(1.0), nullptr);
  const double expected = 1.138125 + 0.5 * 0.5 * 1.275625 - 0.5 * 0.638125;
  EXPECT_NEAR(l.weights()[0], expected, 1e-6);
  // A new episode starts with Q_old = 0 and no traces: the first update is plain Sarsa's.
  l.begin_episode();
  const float w = l.weights()[0];
  l.evaluate(std::vector<double>{0.0}, s);
  l.update(s, both(0.0), nullptr);  // delta = -w; e = 1; w += 0.5 (-w + w - 0) - 0.5 (w - 0)
  EXPECT_NEAR(l.weights()[0], w - 0.5f * w, 1e-6);
}

TEST(LearnerTest, EpsilonGreedy) {
  Learner l(tiny(), triangular());
  auto s = l.make_step();
  l.weights()[0 * 16 + 1] = 1.0f;  // agent a prefers action 1 at core 0
  l.weights()[0 * 16 + 2 + 0] = 2.0f;
  l.weights()[0 * 16 + 2 + 1] = 2.0f;  // agent b: a tie between 0 and 1 goes to 0
  l.evaluate(std::vector<double>{0.0}, s);
  Rng rng(3);
  l.choose(s, 0.0, rng);
  EXPECT_EQ(s.actions, (std::vector<std::int32_t>{1, 0}));
  int explored = 0;
  for (int i = 0; i < 2000; ++i) {
    l.choose(s, 1.0, rng);
    explored += s.actions[1] == 2;
  }
  EXPECT_NEAR(explored / 2000.0, 1.0 / 3, 0.05);  // uniform over b's three actions
}

// One reward per agent: each agent's TD error uses its own.
TEST(LearnerTest, PerAgentRewardsByHand) {
  Learner l(tiny(), triangular());
  auto s = l.make_step();
  l.evaluate(std::vector<double>{0.0}, s);  // core 0 alone
  s.actions = {1, 2};
  l.begin_episode();
  l.update(s, std::array<double, 2>{-1.0, 3.0}, nullptr);
  EXPECT_FLOAT_EQ(l.weights()[0 * 16 + 1], 0.5f * -1.0f);     // agent a: alpha * r_a * 1
  EXPECT_FLOAT_EQ(l.weights()[0 * 16 + 2 + 2], 0.5f * 3.0f);  // agent b: alpha * r_b * 1
  try {
    l.update(s, std::array<double, 1>{1.0}, nullptr);
    ADD_FAILURE() << "one reward for two agents was taken";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "the update got 1 rewards for 2 agents");
  }
}

// Random greedy ties: one of the tied actions, each about as often, never another; a draw only
// where actions tie; greedy() keeps the runtime's lowest-index rule.
TEST(LearnerTest, RandomGreedyTies) {
  LearningProblem p = tiny();
  p.learning.random_greedy_ties = true;
  Learner l(p, triangular());
  auto s = l.make_step();
  l.weights()[0 * 16 + 1] = 1.0f;      // agent a: action 1 alone is best
  l.weights()[0 * 16 + 2 + 1] = 2.0f;  // agent b: actions 1 and 2 tie, 0 is worse
  l.weights()[0 * 16 + 2 + 2] = 2.0f;
  l.evaluate(std::vector<double>{0.0}, s);
  Rng rng(5);
  int picked[3] = {0, 0, 0};
  for (int i = 0; i < 4000; ++i) {
    l.choose(s, 0.0, rng);
    EXPECT_EQ(s.actions[0], 1);
    ++picked[s.actions[1]];
  }
  EXPECT_EQ(picked[0], 0);
  EXPECT_NEAR(picked[1] / 4000.0, 0.5, 0.04);
  EXPECT_EQ(picked[1] + picked[2], 4000);
  l.greedy(s);
  EXPECT_EQ(s.actions, (std::vector<std::int32_t>{1, 1}));
  // Without a tie the option draws exactly what the default does (one coin per agent).
  l.weights()[0 * 16 + 2 + 2] = 3.0f;
  l.evaluate(std::vector<double>{0.0}, s);
  Learner lowest(tiny(), triangular());
  lowest.weights() = l.weights();
  auto t = lowest.make_step();
  lowest.evaluate(std::vector<double>{0.0}, t);
  Rng a(9), b(9);
  for (int i = 0; i < 50; ++i) {
    l.choose(s, 0.3, a);
    lowest.choose(t, 0.3, b);
    ASSERT_EQ(s.actions, t.actions);
  }
  EXPECT_EQ(a.uniform(), b.uniform());
}

// Unnormalised trace features (the prototypes' UpdateSARSA.m): Q from the normalised features,
// the traces and so the step from the kernel values before the division.
TEST(LearnerTest, UnnormalisedTraceFeaturesByHand) {
  LearningProblem p = tiny(false, Traces::kAccumulating);
  p.basis = {"epanechnikov", 0.5, 3.0, true};
  p.learning.trace_features = LearningParams::TraceFeatures::kUnnormalised;
  const auto plugin = test::build_plugin("epanechnikov");
  Learner l(p, plugin);
  BasisSpec raw_basis = p.basis;
  raw_basis.normalised = false;
  FeatureMap raw_map(p.state, raw_basis, plugin);
  SparseFeatures raw = raw_map.make_buffers();
  const std::vector<double> x = {0.3};
  ASSERT_EQ(raw_map.compute(x, raw), DecideStatus::kOk);
  auto s = l.make_step();
  l.evaluate(x, s);
  ASSERT_EQ(s.views[0].features.count, raw.count);
  double sum = 0, raw_sum = 0;
  for (std::size_t j = 0; j < raw.count; ++j) {
    ASSERT_EQ(s.views[0].features.index[j], raw.index[j]);
    sum += s.views[0].features.value[j];
    raw_sum += raw.value[j];
  }
  EXPECT_NEAR(sum, 1.0, 1e-6);          // Q sees the normalised features
  ASSERT_GT(std::abs(raw_sum - 1.0), 0.05);  // a kernel whose values do not sum to 1 here
  s.actions = {0, 0};
  l.begin_episode();
  l.update(s, both(1.0), nullptr);  // Q = 0, delta = 1: w_f += alpha * 1 * raw_f
  for (std::size_t j = 0; j < raw.count; ++j) {
    EXPECT_FLOAT_EQ(l.weights()[raw.index[j] * 16 + 0], 0.5f * raw.value[j]) << j;
  }
  LearningParams& q = p.learning;
  q.traces = Traces::kTrueOnline;
  try {
    Learner bad(p, plugin);
    ADD_FAILURE() << "unnormalised dutch traces were accepted";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("trace_features = \"unnormalised\" does not go with traces = \"true_online\""));
  }
}

TEST(LearnerTest, ExplorationSchedules) {
  LearningParams p;  // the paper's: exp(-15 episode / episodes) from 1
  EXPECT_DOUBLE_EQ(exploration_rate(p, 0, 100), 1.0);
  EXPECT_DOUBLE_EQ(exploration_rate(p, 10, 100), std::exp(-1.5));
  p.epsilon = 0.5;
  EXPECT_DOUBLE_EQ(exploration_rate(p, 10, 100), 0.5 * std::exp(-1.5));
  p.exploration = LearningParams::Exploration::kGeometric;  // the prototypes': 0.06 x 0.99^episode
  p.epsilon = 0.06;
  p.epsilon_factor = 0.99;
  EXPECT_DOUBLE_EQ(exploration_rate(p, 0, 300), 0.06);
  EXPECT_DOUBLE_EQ(exploration_rate(p, 2, 300), 0.06 * 0.99 * 0.99);
  EXPECT_NEAR(exploration_rate(p, 299, 300), 0.06 * std::pow(0.99, 299), 1e-15);
}

TEST(LearnerTest, DivergenceIsAnError) {
  Learner l(tiny(), triangular());
  auto s = l.make_step();
  s.actions = {0, 0};
  l.begin_episode();
  l.weights()[0] = INFINITY;
  l.evaluate(std::vector<double>{0.0}, s);
  EXPECT_THAT([&] { l.update(s, both(0.0), &s); },
              testing::ThrowsMessage<LearningDiverged>(testing::HasSubstr("the TD error of agent 'a' is not finite")));
}

// A weight that stays finite but grows past what a model file holds (kMaxMagnitude, 1e15) is
// divergence too, caught at the update that takes it there, not later when the model is written.
TEST(LearnerTest, AWeightBeyondTheModelFilesLimitIsDivergence) {
  Learner l(tiny(), triangular());
  auto s = l.make_step();
  l.evaluate(std::vector<double>{0.0}, s);  // core 0 alone
  s.actions = {1, 0};
  l.begin_episode();
  // agent a: delta = 1e15 - 0; w(core 0, action 1) += 0.5 * 1e15: within the limit.
  l.update(s, std::array<double, 2>{1e15, 0.0}, nullptr);
  EXPECT_FLOAT_EQ(l.weights()[1], 5e14f);
  l.evaluate(std::vector<double>{0.0}, s);
  // delta = 3e15 - 5e14; w += 0.5 * 2.5e15 (its trace is 1 again): 1.75e15.
  EXPECT_THAT([&] { l.update(s, std::array<double, 2>{3e15, 0.0}, nullptr); },
              testing::ThrowsMessage<LearningDiverged>(
                  testing::HasSubstr("a weight of agent 'a' reached 1.75e+15, beyond the model file's limit of 1e15")));
}

}  // namespace
}  // namespace fsrl::trainer
