// The runtime's decide() over a file of states (CSV, one state per line), as a robot or a
// Python batch would run them: every state once per round, one Workspace; prints the median over
// rounds of the time per decision as one JSON line. python/bench/decide_bench.py runs it beside the
// Python bindings on the same model and states.
//
// Run: build/bin/fsrl_bench_decide_states MODEL STATES.csv [ROUNDS]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "fsrl/error.h"
#include "fsrl/policy.h"

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s MODEL STATES.csv [ROUNDS]\n", argv[0]);
    return 2;
  }
  const int rounds = argc > 3 ? std::max(1, std::atoi(argv[3])) : 9;
  try {
    const auto policy = fsrl::Policy::load(argv[1]);
    const std::size_t dims = policy->model().state.size();
    std::vector<double> states;
    std::ifstream in(argv[2]);
    for (std::string line; std::getline(in, line);) {
      std::stringstream s(line);
      std::size_t n = 0;
      for (std::string v; std::getline(s, v, ',');) {
        states.push_back(std::stod(v));
        ++n;
      }
      if (n != dims) throw fsrl::Error(std::string(argv[2]) + ": a line of " + std::to_string(n) + " values");
    }
    const std::size_t rows = states.size() / dims;
    if (rows == 0) throw fsrl::Error(std::string(argv[2]) + ": no states");
    fsrl::Workspace ws(*policy);
    std::vector<double> ns;
    std::int64_t checksum = 0;
    for (int r = 0; r < rounds; ++r) {
      const auto t0 = std::chrono::steady_clock::now();
      for (std::size_t i = 0; i < rows; ++i) {
        if (fsrl::decide(*policy, {states.data() + i * dims, dims}, ws) != fsrl::DecideStatus::kOk) {
          throw fsrl::Error("state " + std::to_string(i) + " refused");
        }
        checksum += ws.actions()[0];
      }
      ns.push_back(std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count() /
                   static_cast<double>(rows));
    }
    std::sort(ns.begin(), ns.end());
    std::printf("{\"decisions\": %zu, \"rounds\": %d, \"median_ns\": %.2f, \"checksum\": %lld}\n", rows, rounds,
                ns[ns.size() / 2], static_cast<long long>(checksum));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
