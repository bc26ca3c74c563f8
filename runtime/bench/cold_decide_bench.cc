// Decisions with cold caches, as on a robot where vision and motion run between two decisions:
// before each decision the bench streams through a buffer twice the last-level cache (at least
// 64 MiB), so the weights, the plugin's code and the workspace have to come back from memory.
// Beside it, the same decisions hot (back to back). Per decision the wall clock of decide()
// alone; prints median, p99 and p99.9 of each, and cold median / hot median. The paper's D-RL
// layout with random weights, as fsrl_bench_table3.
// Where a cold decision waits, two more cold modes (medians in a second table): after the
// eviction, (a) the weight block is read again (the decision's data is warm but for a few small
// structures, its code is cold), or (b) a second policy of the same kernel decides once (the code
// of the runtime, the plugin and libm is warm, this policy's weights and workspace are cold).
// And a smaller eviction: streaming twice the level-2 cache (the core's private caches emptied,
// the last level kept), as where the work between decisions is small or the last level is large.
// Last, the memory's latency (a chase of dependent loads in random order): the least time of
// each dependent miss a cold decision must wait for.
//
// Run: build/bin/fsrl_bench_cold_decide [DECISIONS]   (default 3000 per kernel and mode)
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "fsrl/model_tools/model_builder.h"
#include "fsrl/policy.h"

namespace {

// The size of cpu0's largest cache of `level` (0: any level) from sysfs, 0 if none can be read.
std::size_t cache_bytes(int level) {
  std::size_t best = 0;
  for (int i = 0; i < 8; ++i) {
    const std::string dir = "/sys/devices/system/cpu/cpu0/cache/index" + std::to_string(i);
    int this_level = 0;
    std::ifstream(dir + "/level") >> this_level;
    if (level != 0 && this_level != level) continue;
    std::ifstream in(dir + "/size");
    std::string text;
    if (!(in >> text) || text.empty()) continue;
    std::size_t v = std::strtoull(text.c_str(), nullptr, 10);
    if (text.back() == 'K') v <<= 10;
    if (text.back() == 'M') v <<= 20;
    best = std::max(best, v);
  }
  return best;
}

double quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

}  // namespace

int main(int argc, char** argv) {
  const std::size_t decisions = argc > 1 ? std::max(100ul, std::strtoul(argv[1], nullptr, 10)) : 3000;
  // Where sysfs has no cache information (some virtual machines), 32 MiB are assumed for the
  // last level and the C library's figure (from CPUID) is taken for the second.
  const std::size_t llc_sysfs = cache_bytes(0);
  const std::size_t llc = llc_sysfs > 0 ? llc_sysfs : std::size_t{32} << 20;
  const std::size_t l2_sysfs = cache_bytes(2);
  const long l2_libc = sysconf(_SC_LEVEL2_CACHE_SIZE);
  const std::size_t l2 = l2_sysfs > 0  ? l2_sysfs
                         : l2_libc > 0 ? static_cast<std::size_t>(l2_libc)
                                       : std::size_t{512} << 10;
  std::vector<unsigned char> buffer(std::max<std::size_t>(2 * llc, std::size_t{64} << 20), 1);
  volatile unsigned sink = 0;
  auto evict = [&](std::size_t bytes) {
    unsigned s = 0;
    for (std::size_t i = 0; i < bytes; i += 64) s += buffer[i];
    sink = sink + s;
  };
  std::printf("cold: %zu MiB streamed before each decision (last-level cache %zu KiB%s); %zu decisions per row\n\n",
              buffer.size() >> 20, llc >> 10, llc_sysfs > 0 ? "" : ", not in sysfs: assumed", decisions);
  std::printf("| kernel | hot median | hot p99 | hot p99.9 | cold median | cold p99 | cold p99.9 | cold / hot (median) |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  std::string where;  // the second table's rows
  for (const char* kernel : {"gaussian3sigma", "epanechnikov"}) {
    fsrl::Model m = fsrl::make_paper_model(fsrl::Decomposition::kDecentralized, kernel);
    fsrl::randomise_weights(m, 42, 1.0f);
    fsrl::Policy::Options opt;
    opt.verify_golden = false;
    fsrl::Model other_model = m;
    fsrl::randomise_weights(other_model, 43, 1.0f);
    const auto policy = fsrl::Policy::create(std::move(m), fsrl::BasisPlugin::find(kernel), opt);
    const auto other = fsrl::Policy::create(std::move(other_model), fsrl::BasisPlugin::find(kernel), opt);
    const std::vector<double> states = fsrl::random_states(policy->model(), decisions, 7);
    fsrl::Workspace ws(*policy);
    fsrl::Workspace other_ws(*other);
    const float* weights = policy->view(0).weights();
    const std::size_t weight_floats = policy->view(0).features().num_features() * policy->view(0).row_stride();
    std::vector<double> hot, cold, data_warm, code_warm, l2_cold;
    for (int mode = 0; mode < 5; ++mode) {
      std::vector<double>& out =
          mode == 0 ? hot : mode == 1 ? cold : mode == 2 ? data_warm : mode == 3 ? code_warm : l2_cold;
      for (std::size_t i = 0; i < decisions; ++i) {
        if (mode >= 1) evict(mode == 4 ? 2 * l2 : buffer.size());
        if (mode == 2) {
          float s = 0;
          for (std::size_t k = 0; k < weight_floats; k += 16) s += weights[k];
          sink = sink + static_cast<unsigned>(s != 0);
        }
        if (mode == 3) fsrl::decide(*other, {states.data() + 4 * ((i + 1) % decisions), 4}, other_ws);
        const auto t0 = std::chrono::steady_clock::now();
        const auto status = fsrl::decide(*policy, {states.data() + 4 * i, 4}, ws);
        const auto t1 = std::chrono::steady_clock::now();
        if (status != fsrl::DecideStatus::kOk) {
          std::fprintf(stderr, "decide refused state %zu\n", i);
          return 1;
        }
        out.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
      }
    }
    std::printf("| %s | %.0f ns | %.0f ns | %.0f ns | %.0f ns | %.0f ns | %.0f ns | %.2f |\n", kernel,
                quantile(hot, 0.5), quantile(hot, 0.99), quantile(hot, 0.999), quantile(cold, 0.5),
                quantile(cold, 0.99), quantile(cold, 0.999), quantile(cold, 0.5) / quantile(hot, 0.5));
    char row[256];
    std::snprintf(row, sizeof row, "| %s | %.0f ns | %.0f ns | %.0f ns | %.0f ns | %.0f ns, p99 %.0f ns, p99.9 %.0f ns |\n",
                  kernel, quantile(hot, 0.5), quantile(cold, 0.5), quantile(data_warm, 0.5),
                  quantile(code_warm, 0.5), quantile(l2_cold, 0.5), quantile(l2_cold, 0.99),
                  quantile(l2_cold, 0.999));
    where += row;
  }
  std::printf("\nwhere a cold decision waits (medians; the last column streams %zu KiB, twice the level-2 cache)\n\n",
              (2 * l2) >> 10);
  std::printf("| kernel | hot | cold | cold, weights read again | cold, code warm (another policy decided) | private caches emptied |\n");
  std::printf("|---|---|---|---|---|---|\n%s", where.c_str());
  // The memory's latency: a chase of dependent loads through the buffer's cache lines in a
  // random cyclic order (seed 1), so that neither the caches nor the prefetchers can help.
  // A cold decision cannot finish before the longest chain of its dependent misses: the policy,
  // its view and feature map, the plugin's descriptor and code, then the weight rows the windows
  // pick; each link is at least one such latency.
  {
    const std::size_t lines = buffer.size() / 64;
    std::vector<std::size_t> order(lines);
    for (std::size_t i = 0; i < lines; ++i) order[i] = i;
    std::uint64_t x = 1;
    for (std::size_t i = lines - 1; i > 0; --i) {  // Fisher-Yates with a 64-bit LCG
      x = x * 6364136223846793005ULL + 1442695040888963407ULL;
      std::swap(order[i], order[(x >> 33) % (i + 1)]);
    }
    auto* next = reinterpret_cast<std::size_t*>(buffer.data());
    for (std::size_t i = 0; i < lines; ++i) next[order[i] * 8] = order[(i + 1) % lines] * 8;
    std::vector<double> per_load;
    std::size_t at = 0;
    constexpr int kChain = 1000;
    for (int round = 0; round < 101; ++round) {
      const auto t0 = std::chrono::steady_clock::now();
      for (int k = 0; k < kChain; ++k) at = next[at];
      const auto t1 = std::chrono::steady_clock::now();
      per_load.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / kChain);
    }
    sink = sink + static_cast<unsigned>(at);
    std::printf("\nmemory latency (dependent loads in a random order through %zu MiB, median of 101 chains of %d): %.0f ns\n",
                buffer.size() >> 20, kChain, quantile(per_load, 0.5));
  }
  return 0;
}
