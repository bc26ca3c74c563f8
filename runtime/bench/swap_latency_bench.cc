// Decision latency through a PolicySlot, with and without hot swaps going on, side by side.
//
// One thread decides continuously (random states of the paper's layout, D-RL) and times every
// decision; in the "swapping" rounds another thread publishes a new snapshot every
// --swap-every-us microseconds, alternating between models of two kernels (each publish builds
// per-reader workspaces and retires the previous snapshot). Rounds alternate steady / swapping
// so that machine noise hits both alike; the table shows the median over rounds of each
// percentile.
//
// Run: build/bin/fsrl_bench_swap_latency [--rounds 6] [--decisions 400000] [--swap-every-us 200]
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "fsrl/model_tools/model_builder.h"
#include "fsrl/policy_slot.h"

namespace {

using Clock = std::chrono::steady_clock;

std::shared_ptr<const fsrl::Policy> make_policy(const std::string& kernel, std::uint64_t seed) {
  fsrl::Model m = fsrl::make_paper_model(fsrl::Decomposition::kDecentralized, kernel);
  fsrl::randomise_weights(m, seed, 1.0f);
  fsrl::add_golden_examples(m, fsrl::BasisPlugin::find(kernel), 4, seed);
  return fsrl::Policy::create(std::move(m), fsrl::BasisPlugin::find(kernel));
}

struct Percentiles {
  double p50, p99, p999, max;
};

Percentiles percentiles(std::vector<std::uint32_t>& ns) {
  std::sort(ns.begin(), ns.end());
  auto at = [&](double q) {
    return static_cast<double>(ns[static_cast<std::size_t>(q * static_cast<double>(ns.size() - 1))]);
  };
  return {at(0.5), at(0.99), at(0.999), static_cast<double>(ns.back())};
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  int rounds = 6;
  std::size_t decisions = 400000;
  int swap_every_us = 200;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--rounds")) rounds = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--decisions")) decisions = std::strtoul(argv[i + 1], nullptr, 10);
    else if (!std::strcmp(argv[i], "--swap-every-us")) swap_every_us = std::atoi(argv[i + 1]);
  }
  const std::vector<std::shared_ptr<const fsrl::Policy>> policies = {
      make_policy("gaussian3sigma", 1), make_policy("epanechnikov", 2)};
  fsrl::PolicySlot slot(policies[0], 4);
  const auto states = fsrl::random_states(policies[0]->model(), 4096, 5);

  std::vector<std::vector<double>> steady(4), swapping(4);  // p50, p99, p999, max per round
  long swaps_total = 0;
  std::vector<std::uint32_t> ns(decisions);
  for (int round = 0; round < 2 * rounds; ++round) {
    const bool swap = round % 2 == 1;
    std::atomic<bool> stop{false};
    std::atomic<long> swaps{0};
    std::thread swapper;
    if (swap) {
      swapper = std::thread([&] {
        std::size_t k = 0;
        while (!stop.load(std::memory_order_relaxed)) {
          slot.publish(policies[++k % policies.size()]);
          ++swaps;
          std::this_thread::sleep_for(std::chrono::microseconds(swap_every_us));
        }
      });
    }
    auto reader = slot.reader();
    std::int32_t sink = 0;
    for (std::size_t i = 0; i < decisions; ++i) {
      const auto t0 = Clock::now();
      slot.decide(reader, {states.data() + 4 * (i % 4096), 4},
                  [&](const fsrl::Policy&, const fsrl::Workspace& ws, std::uint64_t) {
                    sink += ws.actions()[0];
                  });
      const auto t1 = Clock::now();
      ns[i] = static_cast<std::uint32_t>(
          std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count());
    }
    stop = true;
    if (swapper.joinable()) swapper.join();
    swaps_total += swaps.load();
    if (sink == -1) std::printf(" ");
    const Percentiles p = percentiles(ns);
    auto& out = swap ? swapping : steady;
    out[0].push_back(p.p50);
    out[1].push_back(p.p99);
    out[2].push_back(p.p999);
    out[3].push_back(p.max);
  }
  std::printf("Decision latency through PolicySlot (ns; median over %d rounds of %zu decisions; "
              "timer overhead included)\n", rounds, decisions);
  std::printf("| | p50 | p99 | p99.9 | max |\n|---|---|---|---|---|\n");
  std::printf("| steady | %.0f | %.0f | %.0f | %.0f |\n", median(steady[0]), median(steady[1]),
              median(steady[2]), median(steady[3]));
  std::printf("| swapping every %d us | %.0f | %.0f | %.0f | %.0f |\n", swap_every_us,
              median(swapping[0]), median(swapping[1]), median(swapping[2]), median(swapping[3]));
  std::printf("| ratio | %.2f | %.2f | %.2f | %.2f |\n", median(swapping[0]) / median(steady[0]),
              median(swapping[1]) / median(steady[1]), median(swapping[2]) / median(steady[2]),
              median(swapping[3]) / median(steady[3]));
  std::printf("swaps published during the swapping rounds: %ld\n", swaps_total);
  return 0;
}
