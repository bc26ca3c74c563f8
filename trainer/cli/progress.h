#pragma once
// Progress of a training run on the terminal: one bar per trial with episodes per second, ETA,
// epsilon and moving averages (last 100 episodes) of the run's headline metrics. On a terminal
// the lines are redrawn in place; otherwise one line per trial is printed every tenth of its
// episodes. Thread-safe: trials report from their own threads.

#include <chrono>
#include <cstdint>
#include <deque>
#include <mutex>
#include <string>
#include <vector>

namespace fsrl::trainer::cli {

class Progress {
 public:
  /// `columns`: the curve columns; `shown`: which of them to average and show.
  Progress(int trials, std::int64_t episodes, std::vector<std::string> columns,
           std::vector<std::string> shown, bool quiet);
  void episode(int trial, std::int64_t episode, const std::vector<double>& row);
  /// Draws now (the caller's timer) and at the end.
  void draw(bool final = false);

 private:
  struct Trial {
    std::int64_t done = 0, first = -1;
    std::chrono::steady_clock::time_point start;
    std::deque<std::vector<double>> recent;
    double epsilon = 1;
    std::int64_t last_printed_decile = -1;
  };
  std::string line(int t) const;
  std::mutex mutex_;
  std::vector<Trial> trials_;
  std::int64_t episodes_;
  std::vector<std::string> columns_;
  std::vector<int> shown_;
  bool quiet_, tty_;
  int drawn_lines_ = 0;
};

}  // namespace fsrl::trainer::cli
