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
