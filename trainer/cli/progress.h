#pragma once
// Progress of a training run on the terminal: one bar per running trial with episodes per
// second, ETA, epsilon and moving averages (last 100 episodes) of the run's headline metrics,
// and a bar over all trials (trials done, episodes, rate, ETA). On a terminal the running
// trials' lines and the overall bar are redrawn in place, and a trial's final line stays above
// them when it ends; otherwise one line per trial is printed every tenth of its episodes, and
// the overall line whenever a trial ends. Rates show once a second of episodes has been seen
// (rows from other MPI ranks arrive in batches). Thread-safe: trials report from any thread.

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
    bool final_line_shown = false;
  };
  std::string line(int t) const;
  std::string overall() const;
  bool running(const Trial& t) const { return t.first >= 0 && t.done < episodes_; }
  std::mutex mutex_;
  std::vector<Trial> trials_;
  std::int64_t episodes_;
  std::vector<std::string> columns_;
  std::vector<int> shown_;
  bool quiet_, tty_;
  int drawn_lines_ = 0;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

}  // namespace fsrl::trainer::cli
