#pragma once
/// @file
/// Learning curves of a training run (HDF5, written atomically): one dataset per column
/// (return, decisions, epsilon, then the environment's metrics) of shape [trials x episodes],
/// plus the trials' seeds, what was trained, and the level of a uniformly random policy per
/// column. docs/trainer.md describes the file (schema version 2; version 1, without the
/// summary and the random level, is still read); the plots (trainer/plot_curves.py) read it.

#include <cstdint>
#include <string>
#include <vector>

namespace fsrl::trainer {

struct Curves {
  std::string scenario, kernel, label;
  std::string summary;  ///< the scenario's summary line (ScenarioSpec::summary), may be empty
  std::vector<std::string> columns;
  /// A uniformly random policy's mean per column over `random_policy_episodes` episodes (NaN
  /// where it has none, e.g. epsilon); empty if not measured.
  std::vector<double> random_policy;
  std::int64_t random_policy_episodes = 0;
  std::vector<std::uint64_t> seeds;
  /// [trial][episode][column]; every trial has the same number of episodes.
  std::vector<std::vector<std::vector<double>>> trials;
  /// The ranking and headline metrics (the environment's, or the scenario's where it declares
  /// them). The headline ones are in curves.h5 as /headline (what plots show), where there are
  /// any; the other two in memory only.
  std::vector<std::string> score_metrics, headline_metrics;
  std::string success_metric;

  /// Index of `column`, or -1.
  int column(const std::string& name) const;
  /// Mean of a column over episodes [first, last) of one trial.
  double trial_mean(std::size_t trial, int column, std::size_t first, std::size_t last) const;
  /// Mean over trials and episodes [first, last) of a column.
  double mean(int column, std::size_t first, std::size_t last) const;
  /// Standard error over trials of the per-trial means over episodes [first, last).
  double standard_error(int column, std::size_t first, std::size_t last) const;
  std::size_t episodes() const { return trials.empty() ? 0 : trials.front().size(); }
};

/// @throws Error naming the path.
void write_curves(const std::string& path, const Curves& curves);
Curves read_curves(const std::string& path);

}  // namespace fsrl::trainer
