#pragma once
/// @file
/// Per-episode metrics (the kick: its distance and angle errors, the goal): what an environment
/// reports of the episode so far, for the curves, the tables, the validation that picks a run's
/// model and the oracle's search. An optional part of an environment
/// (Environment::episode_metrics); one that reports none has none of these columns.
/// Thread safety: that of its environment. Not real-time.

#include <span>
#include <string>
#include <vector>

#include "fsrl/learning/environment.h"

namespace fsrl::trainer {

class EpisodeMetrics {
 public:
  virtual ~EpisodeMetrics() = default;
  /// Names of the metrics, and their values for the episode so far, in that order.
  virtual std::vector<std::string> metric_names() const = 0;
  virtual void metrics(std::span<double> out) const = 0;
  /// The metrics that rank trials (the best trial's model becomes a run's model.h5): the sum of
  /// their means over the last tenth of the episodes, lower is better. Empty: the return,
  /// higher is better.
  virtual std::vector<std::string> score_metrics() const { return {}; }
  /// The metrics progress bars and tables show. Empty: the return and the decisions.
  virtual std::vector<std::string> headline_metrics() const { return {}; }
  /// The metric that is 1 for an episode that succeeded (the kick: "goal"), "" if none: the
  /// oracle's search and validation prefer success, then the lowest sum of the score metrics.
  virtual std::string success_metric() const { return {}; }
};

/// The metrics of `env`, or an empty set (no names, no values) if it reports none.
const EpisodeMetrics& metrics_of(const Environment& env);

/// An episode's metrics as one set: the environment's, then the task's (Task::episode_metrics:
/// a Lua scenario's declared ones). Each of the task's score, headline and success metrics
/// replaces the environment's where the task names any. Holds references: both must outlive
/// it.
class JoinedMetrics final : public EpisodeMetrics {
 public:
  /// `task` may be nullptr (the environment's alone). @throws Error if a name is reported twice.
  JoinedMetrics(const EpisodeMetrics& env, const EpisodeMetrics* task);
  std::vector<std::string> metric_names() const override { return names_; }
  void metrics(std::span<double> out) const override;
  std::vector<std::string> score_metrics() const override;
  std::vector<std::string> headline_metrics() const override;
  std::string success_metric() const override;

 private:
  const EpisodeMetrics& env_;
  const EpisodeMetrics* task_;
  std::vector<std::string> names_;
  std::size_t env_count_ = 0;
};

}  // namespace fsrl::trainer
