// Hot-swap under load.
//
// Invariants: while 4 threads decide continuously and another thread publishes at least 1,000
// freshly built policies (models with other weights, other kernels, another layout; every
// plugin loaded anew, so libraries are really unloaded and reloaded), every decision's Q-values
// and actions equal, bit for bit, what the snapshot it ran on gives for that state (oracle:
// answers precomputed with independent policies of the same model and kernel). No decision
// fails, every reader sees several versions, and versions never go backwards within a thread.
// Built under ThreadSanitizer too (label "concurrency").
#include "fsrl/policy_slot.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <map>
#include <set>
#include <thread>

#include "fsrl/error.h"
#include "fsrl/model_tools/model_builder.h"
#include "test_util.h"

namespace fsrl {
namespace {

constexpr std::size_t kStates = 64;

struct Combo {
  Model model;
  std::string kernel;
  std::vector<std::vector<float>> expected_q;   // [state][action]
  std::vector<std::vector<std::int32_t>> expected_actions;
};

Model tagged_model(std::int64_t tag, int rho_cores, const std::string& kernel) {
  Model m = make_paper_model(Decomposition::kDecentralized, kernel);
  m.state[0].count = rho_cores;
  for (Agent& a : m.agents) a.weights.assign(m.num_features() * a.num_actions(), 0.0f);
  randomise_weights(m, static_cast<std::uint64_t>(tag) + 100, 1.0f);
  m.provenance["combo"] = tag;
  add_golden_examples(m, test::build_plugin(kernel), 4, 9);
  return m;
}

std::vector<Combo> make_combos(const std::vector<double>& states) {
  const std::vector<std::pair<std::string, int>> specs = {
      {"epanechnikov", 15}, {"cosine", 15}, {"gaussian3sigma", 9}, {"triangular", 15}};
  std::vector<Combo> combos;
  for (std::size_t c = 0; c < specs.size(); ++c) {
    Combo combo{tagged_model(static_cast<std::int64_t>(c), specs[c].second, specs[c].first),
                specs[c].first, {}, {}};
    const auto oracle = Policy::create(combo.model, test::build_plugin(combo.kernel));
    Workspace ws(*oracle);
    for (std::size_t i = 0; i < kStates; ++i) {
      EXPECT_EQ(decide(*oracle, {states.data() + 4 * i, 4}, ws), DecideStatus::kOk);
      combo.expected_q.emplace_back(ws.q_values().begin(), ws.q_values().end());
      combo.expected_actions.emplace_back(ws.actions().begin(), ws.actions().end());
    }
    combos.push_back(std::move(combo));
  }
  return combos;
}

TEST(PolicySlotTest, EveryDecisionMatchesItsSnapshotWhileSwapping) {
  const auto states = random_states(make_paper_model(Decomposition::kDecentralized, "cosine"),
                                    kStates, 21);
  const auto combos = make_combos(states);
  PolicySlot slot(Policy::create(combos[0].model, test::build_plugin(combos[0].kernel)), 8);

  std::atomic<bool> stop{false};
  std::atomic<long> failures{0}, decisions{0};
  std::vector<std::set<std::uint64_t>> versions_seen(4);
  std::vector<std::thread> readers;
  for (int t = 0; t < 4; ++t) {
    readers.emplace_back([&, t] {
      auto reader = slot.reader();
      std::vector<float> q;
      std::vector<std::int32_t> actions;
      std::int64_t combo = -1;
      std::uint64_t last_version = 0;
      std::size_t i = static_cast<std::size_t>(t);
      while (!stop.load(std::memory_order_relaxed)) {
        const auto st = slot.decide(reader, {states.data() + 4 * i, 4},
                                    [&](const Policy& p, const Workspace& ws, std::uint64_t v) {
                                      combo = std::get<std::int64_t>(p.model().provenance.at("combo"));
                                      q.assign(ws.q_values().begin(), ws.q_values().end());
                                      actions.assign(ws.actions().begin(), ws.actions().end());
                                      if (v < last_version) ++failures;
                                      last_version = v;
                                    });
        const auto& c = combos[static_cast<std::size_t>(combo)];
        if (st != DecideStatus::kOk || q != c.expected_q[i] || actions != c.expected_actions[i]) {
          ++failures;
        }
        versions_seen[static_cast<std::size_t>(t)].insert(last_version);
        ++decisions;
        i = (i + 5) % kStates;
      }
    });
  }
  constexpr int kSwaps = 1200;
  for (int s = 1; s <= kSwaps; ++s) {
    const Combo& c = combos[static_cast<std::size_t>(s) % combos.size()];
    // A fresh plugin load and a fresh policy every time: the retired ones are destroyed.
    const auto v = slot.publish(Policy::create(c.model, test::build_plugin(c.kernel)));
    ASSERT_EQ(v, static_cast<std::uint64_t>(s) + 1);
  }
  stop = true;
  for (auto& th : readers) th.join();
  EXPECT_EQ(failures.load(), 0);
  EXPECT_GT(decisions.load(), 10000);
  for (const auto& seen : versions_seen) EXPECT_GT(seen.size(), 10u);
  EXPECT_EQ(slot.version(), static_cast<std::uint64_t>(kSwaps) + 1);
}

// serve's pattern: a state read by the names of the model that decides it. Two models with the
// same dimensions in another order are swapped thousands of times while a reader reads a named
// state and decides inside one with_current(): every decision is the one its own model gives for
// the state as its own names read it.
TEST(PolicySlotTest, AStateReadByNameIsDecidedByTheModelThatReadIt) {
  const Model a = test::valid_model("cosine", 4), b = test::reordered(a);
  const auto plugin = test::build_plugin("cosine");
  const auto pa = Policy::create(a, plugin), pb = Policy::create(b, plugin);
  const std::vector<std::map<std::string, double>> states = {
      {{"rho", 400}, {"gamma", 10}, {"phi", -20}, {"phaseType", 1}},
      {{"rho", 150}, {"gamma", -30}, {"phi", 40}, {"phaseType", 0}},
      {{"rho", 900}, {"gamma", 5}, {"phi", 0}, {"phaseType", 1}},
      {{"rho", 60}, {"gamma", 60}, {"phi", -60}, {"phaseType", 0}}};
  // The oracle: each model alone, its own reading of each state.
  std::vector<std::int32_t> expected[2];
  int told_apart = 0;
  for (std::size_t i = 0; i < states.size(); ++i) {
    Workspace wa(*pa), wb(*pb);
    ASSERT_EQ(decide(*pa, test::by_names(a, states[i]), wa), DecideStatus::kOk);
    ASSERT_EQ(decide(*pb, test::by_names(b, states[i]), wb), DecideStatus::kOk);
    expected[0].push_back(wa.actions()[0]);
    expected[1].push_back(wb.actions()[0]);
    // A misread (b deciding a's reading) would differ from b's own answer: the test can fail.
    Workspace misread(*pb);
    ASSERT_EQ(decide(*pb, test::by_names(a, states[i]), misread), DecideStatus::kOk);
    told_apart += misread.actions()[0] != wb.actions()[0];
  }
  ASSERT_GT(told_apart, 0);

  PolicySlot slot(pa, 2);
  std::atomic<bool> stop{false};
  std::atomic<long> wrong{0}, decisions{0};
  std::thread reader_thread([&] {
    auto reader = slot.reader();
    std::vector<double> s;
    for (std::size_t i = 0; !stop.load(std::memory_order_relaxed); i = (i + 1) % states.size()) {
      slot.with_current(reader, [&](const Policy& p, Workspace& ws, std::uint64_t version) {
        s = test::by_names(p.model(), states[i]);
        if (decide(p, s, ws) != DecideStatus::kOk) ++wrong;
        const bool is_b = p.model().agents[0].action_values[0] > 500.0;
        if (is_b != (version % 2 == 0)) ++wrong;  // versions alternate: a odd, b even
        if (ws.actions()[0] != expected[is_b ? 1 : 0][i]) ++wrong;
      });
      ++decisions;
    }
  });
  // Up to 4,000 swaps and 20,000 decisions, or 20 s where the machine is slow (i386 under qemu
  // on 2 busy cores managed 2,584 swaps): what is asserted is that every decision was right
  // across enough interleavings, not how fast they came.
  int swaps = 0;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  for (; (swaps < 4000 || decisions.load() < 20000) && std::chrono::steady_clock::now() < until; ++swaps) {
    slot.publish(swaps % 2 == 0 ? pb : pa);
  }
  stop = true;
  reader_thread.join();
  EXPECT_EQ(wrong.load(), 0);
  EXPECT_GE(swaps, 500);
  EXPECT_GE(decisions.load(), 2000);
}

// with_current releases its pin when the callable throws: a publish afterwards does not wait.
TEST(PolicySlotTest, WithCurrentUnpinsWhenItsCallableThrows) {
  const auto policy = Policy::create(test::valid_model("cosine"), test::build_plugin("cosine"));
  PolicySlot slot(policy, 1);
  auto reader = slot.reader();
  EXPECT_THROW(slot.with_current(reader, [](const Policy&, Workspace&, std::uint64_t) -> int { throw Error("x"); }),
               Error);
  EXPECT_EQ(slot.publish(policy), 2u);  // would block forever on a pin left behind
  EXPECT_EQ(slot.with_current(reader, [](const Policy&, Workspace&, std::uint64_t v) { return v; }), 2u);
}

TEST(PolicySlotTest, ReaderSlotsAreLimitedAndReleased) {
  PolicySlot slot(Policy::create(test::valid_model("cosine"), test::build_plugin("cosine")), 2);
  {
    auto a = slot.reader();
    auto b = slot.reader();
    EXPECT_THAT([&] { slot.reader(); },
                testing::ThrowsMessage<Error>(testing::HasSubstr("all 2 reader slots are taken")));
  }
  EXPECT_NO_THROW(slot.reader());
  EXPECT_THROW(slot.publish(nullptr), Error);
  EXPECT_THROW(PolicySlot(nullptr), Error);
}

TEST(PolicySlotTest, ADecisionOnABadStateFailsWithoutCallingBack) {
  PolicySlot slot(Policy::create(test::valid_model("cosine"), test::build_plugin("cosine")));
  auto r = slot.reader();
  const double nan_state[] = {NAN, 0, 0, 0};
  bool called = false;
  EXPECT_EQ(slot.decide(r, nan_state, [&](const Policy&, const Workspace&, std::uint64_t) { called = true; }),
            DecideStatus::kNonFiniteState);
  EXPECT_FALSE(called);
}

}  // namespace
}  // namespace fsrl
